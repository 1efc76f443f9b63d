"""The Gaussian VAE and the per-job pretraining driver, on small data made here."""

from __future__ import annotations

from functools import partial

import numpy as np
import pandas as pd
import pytest
import torch

from udm.core.artifacts import read_table, write_table
from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.core.workers import unit_map
from udm.models.embedding.pretraining import load_fold_vae, pretrain_fold_vaes, save_vae_states
from udm.models.embedding.vae import VAE, FusedAdam, batch_order, embed, fit_vae, init_vae, train_epoch, vae_loss
from udm.models.standardize import Standardizer

FAST = dict(hidden_units=32, epochs=8, batch_size=16, learning_rate=3e-3, weight_decay=0.0)


def clustered(n_rows: int = 60, n_features: int = 40, seed: int = 0) -> np.ndarray:
    """Rows from a few clusters in a low-rank subspace, plus noise: something to learn."""
    r = np.random.default_rng(seed)
    centres = r.normal(size=(4, 5))
    mixing = r.normal(size=(5, n_features))
    X = centres[r.integers(0, 4, n_rows)] @ mixing + 0.3 * r.normal(size=(n_rows, n_features))
    return Standardizer().fit_transform(X)


def feature_table(n_instances: int = 8, views: int = 5, n_features: int = 40, seed: int = 0) -> pd.DataFrame:
    """A feature table like the pipeline's: image_id, instance_id, group-prefixed floats."""
    X = clustered(n_instances * views, n_features, seed)
    instances = [f"obj_{i}" for i in range(n_instances) for _ in range(views)]
    image_ids = [f"obj_{i}_1_{v}" for i in range(n_instances) for v in range(views)]
    table = pd.DataFrame({"image_id": image_ids, "instance_id": instances})
    half = n_features // 2
    for j in range(n_features):
        name = f"color__{j}" if j < half else f"shape__{j - half}"
        table[name] = X[:, j].astype(np.float32)
    return table


def two_folds(table: pd.DataFrame) -> dict[int, np.ndarray]:
    """Fold 0 tests the first half of the instances, fold 1 the second half."""
    instances = sorted(table["instance_id"].unique())
    half = set(instances[: len(instances) // 2])
    first = table["instance_id"].isin(half)
    return {0: np.sort(table.loc[~first, "image_id"].to_numpy()), 1: np.sort(table.loc[first, "image_id"].to_numpy())}


# --- the model and the loss ---------------------------------------------------------------


def test_vae_shapes_and_loss_value():
    torch.manual_seed(0)
    model = VAE(7, 3, hidden_units=11)
    x = torch.randn(5, 7)
    recon, mu, logvar = model(x)
    assert recon.shape == (5, 7) and mu.shape == (5, 3) and logvar.shape == (5, 3)
    # hand-computed: mu = 0, logvar = 0 -> KL 0; recon error 0.5 * sum of squares, batch mean
    zeros = torch.zeros(2, 3)
    x2 = torch.tensor([[1.0, 2.0, 0.0], [0.0, 0.0, 2.0]])
    assert vae_loss(torch.zeros(2, 3), x2, zeros, zeros).item() == pytest.approx((2.5 + 2.0) / 2)
    # KL of N(1, e^1) against N(0, 1) in one dimension: 0.5 * (e + 1 - 1 - 1)
    kl = vae_loss(torch.zeros(1, 1), torch.zeros(1, 1), torch.ones(1, 1), torch.ones(1, 1)).item()
    assert kl == pytest.approx(0.5 * (np.e - 1), rel=1e-6)


def test_loss_falls():
    _, losses = fit_vae(clustered(), latent_dim=4, seed=1, **{**FAST, "epochs": 15})
    assert len(losses) == 15
    assert losses[-1] < 0.6 * losses[0]


def test_epoch_loss_is_the_mean_loss_of_the_first_step():
    # one full batch, one epoch: the recorded loss is the loss of the initial model
    # on the shuffled rows with the generator's noise
    X = clustered(20, 6)
    _, losses = fit_vae(X, latent_dim=2, seed=4, **{**FAST, "epochs": 1, "batch_size": 20})
    model = init_vae(6, 2, FAST["hidden_units"], 4)
    gen = torch.Generator().manual_seed(4)
    xb = torch.from_numpy(X)[torch.randperm(20, generator=gen)]
    with torch.no_grad():
        recon, mu, logvar = model(xb, gen)
        expected = vae_loss(recon, xb, mu, logvar).item()
    assert losses[0] == pytest.approx(expected, rel=1e-6)


def test_embedding_is_deterministic_per_seed():
    X = clustered()
    m1, l1 = fit_vae(X, latent_dim=4, seed=5, **FAST)
    m2, l2 = fit_vae(X, latent_dim=4, seed=5, **FAST)
    m3, _ = fit_vae(X, latent_dim=4, seed=6, **FAST)
    assert l1 == l2
    np.testing.assert_array_equal(embed(m1, X), embed(m2, X))
    assert not np.allclose(embed(m1, X), embed(m3, X))
    # prediction is deterministic: no sample is drawn
    np.testing.assert_array_equal(embed(m1, X), embed(m1, X))


def _trained_weights(make_optimizer, X: np.ndarray, epochs: int = 4) -> list[torch.Tensor]:
    """Weights after `epochs` of fit_vae's loop with the given optimizer."""
    model = init_vae(X.shape[1], 3, 32, seed=7)
    generator = torch.Generator().manual_seed(7)
    optimizer = make_optimizer(model.parameters())
    for _ in range(epochs):
        train_epoch(model, optimizer, torch.from_numpy(X), 16, generator)
    return [p.detach().clone() for p in model.parameters()]


@pytest.mark.parametrize("weight_decay", [0.0, 0.01])
def test_fused_adam_trains_exactly_as_torch_adam(weight_decay):
    """FusedAdam skips torch.optim.Adam's bookkeeping; the weights must not move a bit."""
    X = clustered()
    ours = _trained_weights(partial(FusedAdam, lr=3e-3, weight_decay=weight_decay), X)
    torch_adam = partial(torch.optim.Adam, lr=3e-3, weight_decay=weight_decay, fused=True)
    theirs = _trained_weights(torch_adam, X)
    assert all(torch.equal(a, b) for a, b in zip(ours, theirs))
    # and the loop did train: the weights left their initial values
    initial = [p.detach() for p in init_vae(X.shape[1], 3, 32, seed=7).parameters()]
    assert not all(torch.equal(a, b) for a, b in zip(ours, initial))


def test_fused_adam_refuses_a_step_without_gradients():
    model = init_vae(6, 2, 8, seed=0)
    with pytest.raises(RuntimeError, match="no gradient"):
        FusedAdam(model.parameters(), lr=1e-3).step()


def test_batches_cover_every_row_once_per_epoch():
    batches = batch_order(50, 16, torch.Generator().manual_seed(0))
    assert [len(b) for b in batches] == [16, 16, 16, 2]
    assert sorted(torch.cat(batches).tolist()) == list(range(50))


def test_embed_gives_mu_and_positive_sigma():
    X = clustered()
    model, _ = fit_vae(X, latent_dim=3, seed=2, **FAST)
    Z = embed(model, X)
    assert Z.shape == (60, 6) and Z.dtype == np.float32
    assert (Z[:, 3:] > 0).all()
    with torch.no_grad():
        mu, _ = model.encode(torch.from_numpy(X))
    np.testing.assert_allclose(Z[:, :3], mu.numpy(), rtol=0, atol=0)


@pytest.mark.parametrize(
    "bad, name",
    [
        ({"latent_dim": 0}, "latent_dim"),
        ({"latent_dim": -3}, "latent_dim"),
        ({"learning_rate": -1e-3}, "learning_rate"),
        ({"learning_rate": 0.0}, "learning_rate"),
        ({"epochs": 0}, "epochs"),
        ({"batch_size": 0}, "batch_size"),
        ({"hidden_units": 0}, "hidden_units"),
        ({"weight_decay": -1.0}, "weight_decay"),
    ],
)
def test_bad_parameters_raise_naming_them(bad, name):
    kwargs = {"latent_dim": 2, "seed": 0, **FAST, **bad}
    with pytest.raises(ValueError, match=name):
        fit_vae(clustered(20, 6), **kwargs)


def test_non_finite_training_rows_are_rejected():
    X = clustered(20, 6)
    X[7, 2] = np.nan
    with pytest.raises(ValueError, match="row 7"):
        fit_vae(X, latent_dim=2, seed=0, **FAST)


# --- the per-job driver -------------------------------------------------------------------


def test_driver_outputs_follow_the_artifact_schemas(tmp_path):
    table = feature_table()
    folds = two_folds(table)
    embeddings, losses, states = pretrain_fold_vaes(table, folds, latent_dims=[2, 3], params=FAST, seed=11)
    assert sorted(embeddings) == [2, 3]
    Z = embeddings[3]
    assert list(Z.columns[:5]) == ["fold", "latent_dim", "vae_seed", "image_id", "train"]
    assert [c for c in Z.columns if c.startswith("mu__")] == ["mu__0", "mu__1", "mu__2"]
    assert [c for c in Z.columns if c.startswith("sigma__")] == ["sigma__0", "sigma__1", "sigma__2"]
    assert Z["fold"].dtype == np.int16 and Z["latent_dim"].dtype == np.int16 and Z["train"].dtype == bool
    assert all(Z[c].dtype == np.float32 for c in Z.columns[5:])
    assert len(Z) == 2 * len(table)  # every image embedded in every fold
    for fold, ids in folds.items():
        rows = Z[Z["fold"] == fold]
        assert set(rows.loc[rows["train"], "image_id"]) == set(ids)
    assert (Z[[c for c in Z.columns if c.startswith("sigma__")]].to_numpy() > 0).all()
    assert set(states) == {(0, 2, 0), (0, 3, 0), (1, 2, 0), (1, 3, 0)}
    assert len(losses) == 4 * FAST["epochs"] and losses["epoch"].min() == 1
    write_table(Z, tmp_path / "z.parquet", "embeddings")
    write_table(losses, tmp_path / "loss.parquet", "vae_loss")
    back = read_table(tmp_path / "z.parquet", "embeddings")
    pd.testing.assert_frame_equal(
        back, Z.sort_values(["fold", "latent_dim", "image_id"]).reset_index(drop=True), check_dtype=False
    )


def test_saved_state_rebuilds_the_embedding(tmp_path):
    table = feature_table()
    embeddings, _, states = pretrain_fold_vaes(table, two_folds(table), latent_dims=[2], params=FAST, seed=3)
    save_vae_states(states, tmp_path / "vae.pt")
    model, scaler = load_fold_vae(torch.load(tmp_path / "vae.pt")[(1, 2, 0)])
    X = table.sort_values("image_id")[[c for c in table.columns if "__" in c]].to_numpy()
    Z = embed(model, scaler.transform(X))
    rows = embeddings[2][embeddings[2]["fold"] == 1]
    np.testing.assert_array_equal(Z, rows[["mu__0", "mu__1", "sigma__0", "sigma__1"]].to_numpy())


def test_saved_states_are_the_same_bytes_every_time(tmp_path):
    """Reruns give identical files: the archive records no temporary file name."""
    table = feature_table()
    _, _, states = pretrain_fold_vaes(table, two_folds(table), latent_dims=[2], params=FAST, seed=3)
    save_vae_states(states, tmp_path / "a.pt")
    save_vae_states(states, tmp_path / "b.pt")
    assert (tmp_path / "a.pt").read_bytes() == (tmp_path / "b.pt").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.pt", "b.pt"]  # no temporary file left


def test_driver_uses_the_documented_seed():
    table = feature_table()
    folds = two_folds(table)
    _, _, states = pretrain_fold_vaes(table, folds, latent_dims=[2], params=FAST, seed=9)
    assert states[(1, 2, 0)]["seed"] == derive_seed(9, "vae", 1, 2)


def test_no_leakage_from_the_test_fold():
    table = feature_table()
    folds = two_folds(table)
    changed = table.copy()
    test_rows = ~changed["image_id"].isin(folds[0])
    feature_columns = [c for c in changed.columns if "__" in c]
    noise = np.random.default_rng(7).normal(5.0, 3.0, size=(int(test_rows.sum()), len(feature_columns)))
    changed.loc[test_rows, feature_columns] = noise.astype(np.float32)
    changed = changed.sample(frac=1.0, random_state=3)  # row order must not matter either
    emb_a, loss_a, states_a = pretrain_fold_vaes(table, {0: folds[0]}, latent_dims=[2], params=FAST, seed=1)
    emb_b, loss_b, states_b = pretrain_fold_vaes(changed, {0: folds[0]}, latent_dims=[2], params=FAST, seed=1)
    a, b = states_a[(0, 2, 0)], states_b[(0, 2, 0)]
    assert torch.equal(a["mean"], b["mean"]) and torch.equal(a["scale"], b["scale"])
    assert a["model"].keys() == b["model"].keys()
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
    pd.testing.assert_frame_equal(loss_a, loss_b)
    za, zb = emb_a[2], emb_b[2]
    pd.testing.assert_frame_equal(za[za["train"]].reset_index(drop=True), zb[zb["train"]].reset_index(drop=True))
    # the test rows did change, so the comparison above is not vacuous
    assert not np.allclose(za.loc[~za["train"], "mu__0"].to_numpy(), zb.loc[~zb["train"], "mu__0"].to_numpy())


def test_constant_and_zero_columns_give_no_nan():
    table = feature_table()
    table["color__0"] = np.float32(0.0)
    table["shape__3"] = np.float32(4.2)
    embeddings, losses, states = pretrain_fold_vaes(table, two_folds(table), latent_dims=[2], params=FAST, seed=0)
    Z = embeddings[2]
    assert np.isfinite(Z.iloc[:, 5:].to_numpy()).all()
    assert np.isfinite(losses["loss"]).all()
    for state in states.values():
        assert all(torch.isfinite(v).all() for v in state["model"].values())
        assert torch.isfinite(state["scale"]).all()


def test_driver_rejects_bad_input():
    table = feature_table()
    folds = two_folds(table)
    with pytest.raises(ValueError, match="latent_dim"):
        pretrain_fold_vaes(table, folds, latent_dims=[0], params=FAST, seed=0)
    with pytest.raises(ValueError, match="learning_rate"):
        pretrain_fold_vaes(table, folds, latent_dims=[2], params={**FAST, "learning_rate": -1.0}, seed=0)
    with pytest.raises(InputError, match="expected exactly"):
        pretrain_fold_vaes(table, folds, latent_dims=[2], params={**FAST, "epoch": 3}, seed=0)
    with pytest.raises(InputError, match="not in the feature table"):
        pretrain_fold_vaes(table, {0: np.array(["nope_1_1"])}, latent_dims=[2], params=FAST, seed=0)
    broken = table.copy()
    broken.loc[3, "shape__1"] = np.inf
    with pytest.raises(InputError, match="obj_0_1_3"):
        pretrain_fold_vaes(broken, folds, latent_dims=[2], params=FAST, seed=0, source="x.parquet")


def test_several_seeds_give_independent_vaes_on_the_same_images():
    table = feature_table()
    folds = two_folds(table)
    one, _, _ = pretrain_fold_vaes(table, folds, latent_dims=[2], params=FAST, seed=4)
    three, losses, states = pretrain_fold_vaes(table, folds, latent_dims=[2], params=FAST, seed=4, n_seeds=3)
    Z = three[2]
    assert sorted(Z["vae_seed"].unique()) == [0, 1, 2] and sorted(losses["vae_seed"].unique()) == [0, 1, 2]
    assert len(states) == 2 * 3
    # seed 0 is the single-seed run; the others differ from it
    first = Z[Z["vae_seed"] == 0].drop(columns="vae_seed").reset_index(drop=True)
    assert np.allclose(first.filter(like="mu__"), one[2].drop(columns="vae_seed").filter(like="mu__"))
    other = Z[Z["vae_seed"] == 1].filter(like="mu__").to_numpy()
    assert not np.allclose(first.filter(like="mu__").to_numpy(), other)
    for k in range(3):  # every seed is trained on the same training images
        part = Z[Z["vae_seed"] == k]
        assert part["train"].sum() == Z[Z["vae_seed"] == 0]["train"].sum()


def test_training_reports_the_loss_every_few_epochs(caplog):
    """A long pretraining job shows progress in its log: which VAE of how many,
    and its loss at the first and last epoch and every few in between."""
    table = feature_table()
    folds = two_folds(table)
    with caplog.at_level("INFO", logger="udm.models.embedding.vae"):
        pretrain_fold_vaes(table, folds, latent_dims=[2], params={**FAST, "epochs": 10}, seed=3)
    lines = [r.getMessage() for r in caplog.records]
    first = [m for m in lines if m.startswith("VAE 1 of 2 (fold 0, latent 2, seed 0, ")]
    assert [m.split(": epoch ")[1].split(",")[0] for m in first] == ["1/10", "2/10", "4/10", "6/10", "8/10", "10/10"]
    assert all("loss" in m and "per image" in m for m in first)
    assert any(m.startswith("VAE 2 of 2 (fold 1, latent 2, seed 0, ") for m in lines)


def test_vaes_in_worker_processes_are_the_vaes_trained_here():
    """Two workers, each VAE on one thread as here: the same embeddings, losses
    and saved tensors, bit for bit and in the same order."""
    table = feature_table()
    folds = two_folds(table)
    run = partial(pretrain_fold_vaes, table, folds, latent_dims=[2, 3], params=FAST, seed=11, n_seeds=2)
    here = run()
    with unit_map(2) as map_units:
        pooled = run(map_units=map_units)
    for latent in (2, 3):
        assert here[0][latent].equals(pooled[0][latent]) and (here[0][latent].dtypes == pooled[0][latent].dtypes).all()
    assert here[1].equals(pooled[1])
    assert list(here[2]) == list(pooled[2])
    for key, state in here[2].items():
        other = pooled[2][key]
        assert state.keys() == other.keys() and list(state["model"]) == list(other["model"])
        for name, tensor in state["model"].items():
            assert tensor.dtype == other["model"][name].dtype and torch.equal(tensor, other["model"][name]), name
        assert torch.equal(state["mean"], other["mean"]) and torch.equal(state["scale"], other["scale"])
        assert {k: v for k, v in state.items() if k not in ("model", "mean", "scale")} == {
            k: v for k, v in other.items() if k not in ("model", "mean", "scale")
        }
