"""Methods behind one interface (udm.models.methods.interface): the built-ins and plug-ins
on the classifier driver's small hand-built frames, the saved models, seeded
reproducibility, and the errors of bad declarations and bad plug-ins."""

import hashlib
import importlib
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_classify import make_inputs, predict
from threadpoolctl import threadpool_limits

from udm.core.config import validated
from udm.core.errors import InputError
from udm.core.plan import Plan
from udm.models.methods import interface as mth
from udm.models.training.saved import FEATURES_INPUT, score

REPO = Path(__file__).resolve().parents[1]
PLUGIN = "examples.plugins.nearest_centroid"
TINY = {
    "seed": 1,
    "datasets": {"tiny": {"source": "synthetic", "languages": ["en"]}},
    "experiments": {
        "t": {
            "dataset": "tiny",
            "languages": ["en"],
            "features": ["kernel"],
            "negatives": ["pvdm"],
            "fractions": [1.0],
            "methods": ["lr"],
        }
    },
    "run_experiments": ["t"],
}


@pytest.fixture(autouse=True)
def one_thread():
    with threadpool_limits(1):
        yield


@pytest.fixture
def in_repo(monkeypatch):
    """Plug-ins import from the working directory, as in a workflow run there."""
    monkeypatch.chdir(REPO)
    yield


def run_with(methods: dict, names: list[str], **extra):
    """train_and_predict of one setting with the paper's methods and `names`."""
    args = make_inputs()
    args["settings"] = [
        {"language": "en", "negatives": "pvdm", "methods": ["lr", "predefined", *names], "latent_dims": [2]}
    ]
    return predict(**args, methods={**mth.from_job_params(None), **methods}, return_models=True, seed=7, **extra)


def write_plugin(tmp_path: Path, name: str, body: str) -> str:
    """A plug-in module `name` under tmp_path (the working directory), imported fresh."""
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(body))
    sys.modules.pop(name, None)
    importlib.invalidate_caches()
    return name


def test_the_paper_methods_declare_their_inputs_and_fit_on_the_batched_solver():
    methods = mth.resolve({})
    assert {m: methods[m].input for m in ("predefined", "lr", "udm")} == {
        "predefined": "group",
        "lr": "features",
        "udm": "embedding",
    }
    assert all(methods[m].logistic and methods[m].many for m in ("predefined", "lr", "udm"))
    # svm and mlp fit one concept at a time, each on its own rows' kernel / span
    assert not methods["svm"].logistic and not methods["svm"].many and methods["svm"].input == "features"
    assert not methods["mlp"].logistic and not methods["mlp"].many and methods["mlp"].input == "features"


@pytest.mark.parametrize("name", ["centroid", "svm", "mlp"])
def test_a_method_is_scored_on_the_same_test_images_and_its_saved_models_reproduce_them(in_repo, name):
    declared = {"centroid": {"module": PLUGIN, "params": {"temperature": 0.2}}}
    method = mth.resolve(declared, [name])
    pred, summary, classifiers, standardization = run_with(method, [name])
    keys = ["fold", "concept", "image_id"]
    lr = pred[pred["method"] == "lr"][keys].reset_index(drop=True)
    mine = pred[pred["method"] == name]
    assert len(mine) > 0 and mine["latent_dim"].isna().all()
    pd.testing.assert_frame_equal(mine[keys].reset_index(drop=True), lr)
    # the saved models (state bytes), loaded by the method, give the same probabilities
    saved = classifiers[classifiers["method"] == name].reset_index(drop=True)
    assert saved["state"].notna().all() and saved["coef"].map(len).eq(0).all()
    features = make_inputs()["features"]
    names = [c for c in features.columns if "__" in c]
    inputs = {(FEATURES_INPUT, None, None): (names, features[names].to_numpy())}
    P = score(saved, standardization, inputs, methods=method)
    at = pd.Index(features["image_id"])
    for row, probs in zip(saved.itertuples(), P):
        got = mine[(mine["fold"] == row.fold) & (mine["concept"] == row.concept)]
        np.testing.assert_allclose(probs[at.get_indexer(got["image_id"])], got["probability"], atol=1e-6)


def test_svm_and_mlp_are_seeded_and_the_same_on_any_number_of_threads():
    builtins = mth.resolve({}, ["svm", "mlp"])
    one = run_with(builtins, ["svm", "mlp"])[0]
    two = run_with(builtins, ["svm", "mlp"], threads=2)[0]
    pd.testing.assert_frame_equal(one, two)
    for m in ("svm", "mlp"):
        p = one.loc[one["method"] == m, "probability"]
        assert len(p) and p.between(0, 1).all() and p.nunique() > 10


def blobs(n_train: int, n_test: int, d: int, n_concepts: int, seed: int = 0):
    """A fold of well-separated concepts: each concept's positives are shifted
    along its own direction; more columns than rows (svm's and mlp's regime)."""
    g = np.random.default_rng(seed)
    n = n_train + n_test
    labels = g.random((n_concepts, n)) < 0.4
    labels[:, :2] = [True, False]  # every concept has both classes in training
    X = g.normal(size=(n, d)) + 10.0 * (labels.T.astype(float) @ g.normal(size=(n_concepts, d))) / np.sqrt(d)
    train = np.zeros(n, bool)
    train[:n_train] = True
    kept = g.random((n_concepts, n_train)) < 0.8  # each concept its own training rows
    kept[:, :2] = True
    pos, neg = labels[:, :n_train] & kept, ~labels[:, :n_train] & kept
    return X[train], X[~train], pos, neg, labels[:, ~train]


def fold_probs(method, Xtr, Xte, pos, neg, concepts):
    rows = [("en", "pvdm", c) for c in concepts]
    return mth.fit_predict(method, Xtr, Xte, pos, neg, rows=rows, fold=1, seed=5, classifier={})[0]


@pytest.mark.parametrize("name", ["svm", "mlp"])
def test_a_concepts_svm_or_mlp_does_not_change_with_the_other_concepts_of_its_fold(name):
    method = mth.resolve({}, [name])[name]
    Xtr, Xte, pos, neg, _ = blobs(80, 30, 200, 5)
    alone = fold_probs(method, Xtr, Xte, pos[[2]], neg[[2]], ["c2"])
    # the same concept, now third of five (the others before and after it)
    together = fold_probs(method, Xtr, Xte, pos, neg, [f"c{k}" for k in range(5)])
    np.testing.assert_array_equal(together[2], alone[0])
    # its seed is its own (from its name, not its place): under another name the same data differ
    renamed = fold_probs(method, Xtr, Xte, pos[[2]], neg[[2]], ["other"])
    assert not np.array_equal(renamed, alone)


# a batched plug-in with a random part per concept, so its seeds show in its models
BATCHED = """
import numpy as np
INPUT = "features"
def fit_many(X, Y, W, *, {seed}, spread=0.5):
    seeds = {seeds}
    models = []
    for y, w, s in zip(Y, W, seeds):
        shift = X[w & (y == 1)].mean(0) - X[w & (y == 0)].mean(0)
        models.append(shift + spread * np.random.default_rng(int(s)).normal(size=X.shape[1]))
    return models
def predict_proba(model, X):
    return 1 / (1 + np.exp(-np.clip(X @ model / len(model), -30, 30)))
"""


def test_a_batched_plugin_gets_each_concept_its_own_seed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = write_plugin(tmp_path, "batched_seeds", BATCHED.format(seed="seeds", seeds="seeds"))
    method = mth.resolve({"b": {"module": name, "params": {"spread": 0.5}}}, ["b"])["b"]
    assert method.many
    Xtr, Xte, pos, neg, _ = blobs(80, 30, 20, 5)
    alone = fold_probs(method, Xtr, Xte, pos[[2]], neg[[2]], ["c2"])
    together = fold_probs(method, Xtr, Xte, pos, neg, [f"c{k}" for k in range(5)])
    np.testing.assert_array_equal(together[2], alone[0])
    assert not np.array_equal(fold_probs(method, Xtr, Xte, pos[[2]], neg[[2]], ["other"]), alone)


def test_a_batched_plugin_of_the_one_seed_interface_still_runs_with_its_first_concepts_seed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = write_plugin(tmp_path, "batched_one_seed", BATCHED.format(seed="seed", seeds="[seed] * len(Y)"))
    method = mth.resolve({"b": {"module": name}}, ["b"])["b"]
    Xtr, Xte, pos, neg, _ = blobs(80, 30, 20, 5)
    together = fold_probs(method, Xtr, Xte, pos, neg, [f"c{k}" for k in range(5)])
    first = fold_probs(method, Xtr, Xte, pos[[0]], neg[[0]], ["c0"])
    np.testing.assert_array_equal(together[0], first[0])  # the call's seed is its first concept's
    later = fold_probs(method, Xtr, Xte, pos[[2]], neg[[2]], ["c2"])
    assert not np.array_equal(together[2], later[0])  # which is why `seeds` replaced it


def test_a_batched_plugins_unknown_parameter_names_the_key_and_its_parameters(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = write_plugin(tmp_path, "batched_params", BATCHED.format(seed="seeds", seeds="seeds"))
    with pytest.raises(InputError, match=r"methods\.b\.params.*its parameters: spread\)"):
        mth.resolve({"b": {"module": name, "params": {"width": 2}}}, ["b"])


@pytest.mark.parametrize("name", ["svm", "mlp"])
def test_svm_and_mlp_give_confident_right_probabilities_on_separable_concepts(name):
    method = mth.resolve({}, [name])[name]
    Xtr, Xte, pos, neg, truth = blobs(80, 40, 300, 3, seed=1)
    probs = fold_probs(method, Xtr, Xte, pos, neg, ["a", "b", "c"])
    assert probs.shape == truth.shape and ((probs >= 0) & (probs <= 1)).all()
    assert ((probs > 0.5) == truth).mean() >= 0.95
    assert probs[truth].mean() > 0.8 and probs[~truth].mean() < 0.2


def test_the_mlp_trained_in_the_rows_span_is_a_stationary_point_on_all_columns():
    """mlp trains on the coordinates of its rows' span (udm/models/methods/mlp.py): its
    first-layer weights lie in that span, and the objective's gradient over all
    d columns vanishes there, as on the span (L-BFGS's tolerance)."""
    from udm.models.methods import mlp

    Xtr, _, pos, neg, _ = blobs(60, 0, 250, 1, seed=2)
    keep = pos[0] | neg[0]
    X, y = Xtr[keep], pos[0][keep].astype(float)
    model = mlp.fit(X, y.astype(np.int64), seed=3, class_weight=None, max_iter=2000)
    W1 = model["W1"].astype(np.float64)  # saved in float32
    assert W1.shape == (250, 32)
    Q = np.linalg.qr(X.T)[0]
    assert np.abs(W1 - Q @ (Q.T @ W1)).max() < 1e-6 * np.abs(W1).max()  # float32 rounding, no more
    A = X @ W1 + model["b1"]
    z = np.maximum(A, 0) @ model["w2"] + model["b2"]
    dz = (1 / (1 + np.exp(-z)) - y) / len(y)
    grad_W1 = X.T @ (np.outer(dz, model["w2"]) * (A > 0)) + 0.01 / len(y) * W1
    assert np.abs(grad_W1).max() < 1e-3


def test_the_paper_methods_do_not_change_beside_other_methods(in_repo):
    centroid = mth.resolve({"centroid": {"module": PLUGIN}}, ["centroid"])
    alone = run_with({}, [])[0]
    beside = run_with({**centroid, **mth.resolve({}, ["svm"])}, ["svm", "centroid"])[0]
    paper = beside[beside["method"].isin(["lr", "predefined"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(paper, alone.reset_index(drop=True))


@pytest.mark.parametrize(
    "body, problem",
    [
        (
            """
            INPUT = "features"
            def fit(X, y, *, seed):
                raise RuntimeError("boom")
            def predict_proba(model, X):
                return X[:, 0]
            """,
            "fit raised RuntimeError: boom",
        ),
        (
            """
            import numpy as np
            INPUT = "features"
            def fit(X, y, *, seed):
                return None
            def predict_proba(model, X):
                p = np.full(len(X), 0.5)
                p[-1] = np.nan
                return p
            """,
            "probability nan",
        ),
        (
            """
            import numpy as np
            INPUT = "features"
            def fit(X, y, *, seed):
                return None
            def predict_proba(model, X):
                return np.linspace(0, 1.5, len(X))
            """,
            "is not in [0, 1]",
        ),
        (
            """
            import numpy as np
            INPUT = "features"
            def fit(X, y, *, seed):
                return None
            def predict_proba(model, X):
                return np.full(len(X) - 1, 0.5)
            """,
            "expected (",
        ),
    ],
    ids=["raises", "nan", "above_one", "wrong_rows"],
)
def test_a_bad_plugin_stops_the_job_naming_the_method_concept_and_fold(tmp_path, monkeypatch, body, problem):
    monkeypatch.chdir(tmp_path)
    # a module name per case: a rewritten file of the same name could import from a stale cache
    name = write_plugin(tmp_path, f"bad_{abs(hash(body))}", body)
    bad = mth.resolve({"bad": {"module": name}}, ["bad"])
    with pytest.raises(mth.MethodError) as err:
        run_with(bad, ["bad"])
    message = str(err.value)
    assert message.startswith("method 'bad', concept '") and ", fold " in message and problem in message


def plan_error(methods: dict, experiment_methods: list[str]) -> str:
    config = validated({**TINY, "methods": methods})
    config["experiments"]["t"]["methods"] = experiment_methods
    with pytest.raises(InputError) as err:
        Plan(config, mth.method_inputs(config["methods"]))
    return str(err.value)


def test_bad_declarations_fail_at_parse_time_naming_the_config_key(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "config key 'methods.mine.module'" in plan_error({"mine": {"module": "no_such.module"}}, ["mine"])
    write_plugin(tmp_path, "no_fit", "INPUT = 'features'\ndef predict_proba(model, X):\n    return X[:, 0]\n")
    message = plan_error({"mine": {"module": "no_fit"}}, ["mine"])
    assert "config key 'methods.mine.module'" in message and "no function 'fit'" in message
    write_plugin(tmp_path, "no_input", "def fit(X, y, *, seed):\n    pass\ndef predict_proba(m, X):\n    pass\n")
    assert "must set INPUT" in plan_error({"mine": {"module": "no_input"}}, ["mine"])
    write_plugin(
        tmp_path,
        "good",
        "INPUT = 'features'\ndef fit(X, y, *, seed, k=1):\n    pass\ndef predict_proba(m, X):\n    pass\n",
    )
    message = plan_error({"mine": {"module": "good", "params": {"kk": 2}}}, ["mine"])
    assert "config key 'methods.mine.params'" in message and "'kk'" in message and "its parameters: k" in message
    assert "config key 'experiments.t.methods'" in plan_error({}, ["lr", "nope"])


def test_a_plugins_own_check_of_its_parameters_names_the_config_key(in_repo):
    message = plan_error({"c": {"module": PLUGIN, "params": {"temperature": -1}}}, ["c"])
    assert "config key 'methods.c.params'" in message and "temperature must be > 0" in message


def test_a_plugins_source_is_in_its_jobs_params_and_only_theirs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_plugin(
        tmp_path, "mine", "INPUT = 'features'\ndef fit(X, y, *, seed):\n    pass\ndef predict_proba(m, X):\n    pass\n"
    )
    config = validated({**TINY, "methods": {"mine": {"module": "mine"}}})
    config["datasets"]["other"] = {"source": "synthetic", "languages": ["en"]}
    config["experiments"]["o"] = {**config["experiments"]["t"], "dataset": "other"}
    config["experiments"]["t"]["methods"] = ["lr", "mine"]
    config["run_experiments"] = ["t", "o"]
    before = job_methods(config)
    assert before["other"] == {}
    entry = before["tiny"]["mine"]
    (tmp_path / "mine.py").write_text((tmp_path / "mine.py").read_text() + "# edited\n")
    sys.modules.pop("mine", None)
    after = job_methods(config)
    assert after["tiny"]["mine"]["source"] != entry["source"] and after["other"] == {}


def test_a_plugins_digest_covers_the_users_modules_it_imports_and_nothing_else(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = {
        "mypkg/__init__.py": "",
        # a relative import at the top, an absolute one inside a function (run only when fitting)
        "mypkg/method.py": "import numpy as np\nfrom udm.core.seeds import derive_seed\nfrom . import helper\n"
        "INPUT = 'features'\ndef fit(X, y, *, seed):\n    from mypkg.lazy import centre\n    return centre(X)\n"
        "def predict_proba(m, X):\n    return np.full(len(X), helper.HALF)\n",
        "mypkg/helper.py": "import util\nHALF = 0.5\n",
        "mypkg/lazy.py": "def centre(X):\n    return X.mean(axis=0)\n",
        "mypkg/unrelated.py": "X = 1\n",
        "util.py": "import json\n",  # outside the package, under the working directory: the user's too
        "other.py": "Y = 2\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(exist_ok=True)
        (tmp_path / rel).write_text(text)
    for name in ("mypkg", "mypkg.method", "mypkg.helper", "mypkg.lazy", "util"):
        sys.modules.pop(name, None)
    importlib.invalidate_caches()

    def digest() -> str:
        return mth.resolve({"mine": {"module": "mypkg.method"}}, ["mine"])["mine"].source

    from udm.models.methods.plugin_source import local_sources

    module = mth.resolve({"mine": {"module": "mypkg.method"}}, ["mine"])["mine"].module
    # numpy (installed), json (standard library), udm (the rules' code digests) do not count
    assert sorted(local_sources(module.__name__, Path(module.__file__))) == [
        "mypkg",
        "mypkg.helper",
        "mypkg.lazy",
        "mypkg.method",
        "util",
    ]
    before = digest()
    assert digest() == before  # deterministic
    for rel in ("mypkg/unrelated.py", "other.py"):
        (tmp_path / rel).write_text(files[rel] + "Z = 3\n")
        assert digest() == before, rel
    for rel in ("mypkg/helper.py", "mypkg/lazy.py", "util.py", "mypkg/__init__.py", "mypkg/method.py"):
        (tmp_path / rel).write_text(files[rel] + "# edited\n")
        assert digest() != before, rel
        (tmp_path / rel).write_text(files[rel])
        assert digest() == before, rel


def test_a_plugin_that_imports_nothing_of_the_users_keeps_its_files_digest(in_repo):
    import hashlib

    centroid = mth.resolve({"c": {"module": PLUGIN}}, ["c"])["c"]
    assert centroid.source == hashlib.sha256(Path(centroid.module.__file__).read_bytes()).hexdigest()


def job_methods(config: dict) -> dict:
    """Each dataset's classifier job's method params, as workflow/rules/common.smk builds them."""
    methods = mth.resolve(config["methods"])
    plan = Plan(config, {name: m.input for name, m in methods.items()})
    return {d: mth.job_params({m: methods[m] for m in plan.classifier_methods(d, "kernel")}) for d in ("tiny", "other")}


def test_a_plugin_on_the_embedding_has_a_classifier_per_latent_size_and_vae_seed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    body = (REPO / "examples" / "plugins" / "nearest_centroid.py").read_text()
    name = write_plugin(tmp_path, "centroid_z", body.replace('INPUT = "features"', 'INPUT = "embedding"'))
    mine = mth.resolve({"cz": {"module": name}}, ["cz"])
    args = make_inputs()
    args["settings"] = [{"language": "en", "negatives": "pvdm", "methods": ["udm", "cz"], "latent_dims": [2, 3]}]
    pred, _, classifiers, _ = predict(**args, methods={**mth.from_job_params(None), **mine}, return_models=True)
    keys = ["fold", "concept", "latent_dim", "vae_seed", "image_id"]
    udm = pred[pred["method"] == "udm"][keys].reset_index(drop=True)
    pd.testing.assert_frame_equal(pred[pred["method"] == "cz"][keys].reset_index(drop=True), udm)
    saved = classifiers[classifiers["method"] == "cz"]
    assert set(saved["latent_dim"]) == {2, 3} and saved["vae_seed"].notna().all() and saved["state"].notna().all()


def test_a_plugin_on_the_embedding_gets_its_vaes_planned_without_udm(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_plugin(
        tmp_path, "on_z", "INPUT = 'embedding'\ndef fit(X, y, *, seed):\n    pass\ndef predict_proba(m, X):\n    pass\n"
    )
    config = validated({**TINY, "methods": {"z": {"module": "on_z"}}})
    config["experiments"]["t"].update(methods=["lr", "z"], latent_dims=[8])
    plan = Plan(config, mth.method_inputs(config["methods"]))
    assert plan.vae_jobs("tiny") == [("kernel", "all", 8)]
    assert plan.settings("tiny", "kernel", "p100")[0]["latent_dims"] == [8]
    config["experiments"]["t"]["latent_dims"] = []
    with pytest.raises(InputError, match="experiments.t.latent_dims"):
        Plan(config, mth.method_inputs(config["methods"]))


def test_a_builtin_methods_file_is_its_source_so_editing_it_reruns_its_jobs(tmp_path):
    svm, mlp = (mth.resolve({}, [name])[name] for name in ("svm", "mlp"))
    assert svm.source and mlp.source and svm.source != mlp.source
    assert svm.source == hashlib.sha256(Path(svm.module.__file__).read_bytes()).hexdigest()
    assert mth.job_params({"svm": svm})["svm"]["source"] == svm.source


def test_a_method_can_leave_its_fold_models_out_of_the_saved_classifiers(tmp_path, monkeypatch):
    # mlp's module says so (its models are big); config overrides a module either way
    assert mth.resolve({}, ["mlp"])["mlp"].save_fold_models is False
    assert mth.resolve({"mlp": {"save_fold_models": True}}, ["mlp"])["mlp"].save_fold_models is True
    assert mth.resolve({}, ["svm"])["svm"].save_fold_models is True
    assert mth.resolve({"svm": {"save_fold_models": False}}, ["svm"])["svm"].save_fold_models is False
    # the choice travels to the job, and only when off (other jobs' params stay as they were)
    params = mth.job_params(mth.resolve({}, ["svm", "mlp"]))
    assert params["mlp"]["save_fold_models"] is False and "save_fold_models" not in params["svm"]
    assert mth.from_job_params(params)["mlp"].save_fold_models is False
    assert mth.from_job_params(params)["svm"].save_fold_models is True
