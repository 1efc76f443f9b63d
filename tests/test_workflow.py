"""End-to-end runs of the real Snakemake workflow on tiny configs, in temporary
directories: the artifacts and tables it produces, selective reruns, a real-data
layout (GLS descriptions + external feature table) and bad input."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SNAKEFILE = REPO / "Snakefile"

# the tiny config the tests run, which a user can run too (catalog convention)
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"
TINY = yaml.safe_load(TINY_CONFIG.read_text())


def snakemake(
    workdir: Path, *args: str, configfile: Path | None = None, check: bool = True
) -> subprocess.CompletedProcess:
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--cores",
        "2",
        "--snakefile",
        str(SNAKEFILE),
        "--directory",
        str(workdir),
    ]
    if configfile is not None:
        cmd += ["--configfile", str(configfile)]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}")
    return result


def planned_jobs(result: subprocess.CompletedProcess) -> dict[str, int]:
    """Job counts per rule from the 'Job stats' table of a dry run."""
    text = result.stdout + result.stderr
    if "Nothing to be done" in text:
        return {}
    stats = text.split("Job stats:")[1]
    jobs = {}
    for line in stats.splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not m:
            break
        if m.group(1) != "total":
            jobs[m.group(1)] = int(m.group(2))
    return jobs


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("tiny")
    snakemake(workdir, configfile=TINY_CONFIG)
    return workdir, TINY_CONFIG


def test_default_config_dry_run_plans_every_stage():
    result = snakemake(REPO, "-n", "--forceall")
    jobs = planned_jobs(result)
    for rule in [
        "prepare_dataset",
        "tokenize_descriptions",
        "select_negatives",
        "extract_features",
        "pretrain_vae",
        "train_classifiers",
        "evaluate_predictions",
        "make_tables",
        "plot_figure",
        "plot_contact_sheet",
    ]:
        assert jobs.get(rule, 0) >= 1, (rule, jobs)
    # table1 + low_resource + multilingual + larger share the kernel VAE at full data
    assert jobs["prepare_dataset"] == 2
    # the calibration's own cross-validation: per language (3 + 1), per final feature set (3 + 1)
    assert jobs["select_calibration_negatives"] == jobs["cross_validate_final_models"] == 4, jobs


def test_fold_jobs_split_the_vae_and_classifier_stages_a_job_per_fold(tmp_path):
    """config/examples/cluster.yaml: a VAE and a classifier job per (feature set,
    fold), each classifier job reading its own fold's VAEs, and local merges
    writing the one-job tables (test_slurm.py compares their tables to a one-job
    run's, byte for byte)."""
    n_folds = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["cv"]["n_folds"]
    (tmp_path / "grouped").mkdir()
    (tmp_path / "folds").mkdir()
    grouped = planned_jobs(snakemake(tmp_path / "grouped", "-n", configfile=TINY_CONFIG))
    assert grouped["pretrain_vae"] == grouped["train_classifiers"] == 1, grouped
    assert "merge_vae_folds" not in grouped and "merge_classifier_folds" not in grouped
    result = snakemake(
        tmp_path / "folds", "-n", "--configfile", str(TINY_CONFIG), str(REPO / "config" / "examples" / "cluster.yaml")
    )
    jobs = planned_jobs(result)
    assert jobs["pretrain_vae"] == jobs["train_classifiers"] == n_folds, jobs
    assert jobs["merge_classifier_folds"] == 1 and jobs["merge_vae_folds"] == 1, jobs
    blocks = (result.stdout + result.stderr).split("\nrule ")[1:]
    for fold in range(n_folds):
        job = next(b for b in blocks if b.startswith("train_classifiers:") and f"fold={fold}" in b)
        assert f"embeddings/fold{fold}/kernel" in job and "embeddings/kernel" not in job.split("output:")[0], job


def classifier_threads(result: subprocess.CompletedProcess) -> set[int]:
    """The threads of every train_classifiers job of a dry run (no line: 1)."""
    blocks = (result.stdout + result.stderr).split("\nrule ")[1:]
    jobs = [b for b in blocks if b.startswith("train_classifiers:")]
    return {int(m.group(1)) if (m := re.search(r"\n\s+threads: (\d+)", b)) else 1 for b in jobs}


def test_classifier_jobs_get_the_cores_no_other_classifier_job_needs(tmp_path):
    """Four jobs on 2 cores: one thread each (they pack better). A lone job
    (one feature set, as a real dataset's) gets both."""
    assert classifier_threads(snakemake(REPO, "-n", "--forceall")) == {1}
    assert classifier_threads(snakemake(tmp_path, "-n", configfile=TINY_CONFIG)) == {2}


def test_tiny_run_produces_every_artifact(tiny_run):
    workdir, _ = tiny_run
    r = workdir / "results" / "tiny"
    for rel in [
        "dataset/instances.parquet",
        "dataset/images.parquet",
        "dataset/descriptions.parquet",
        "dataset/folds.parquet",
        "dataset/concept_categories.parquet",
        "dataset/contact_sheet.png",
        "tokens/en.parquet",
        "labels/en.parquet",
        "negatives/en.parquet",
        "features/kernel.parquet",
        "embeddings/kernel/all/latent4.parquet",
        "embeddings/kernel/all/latent8_loss.parquet",
        "predictions/kernel.parquet",
        "metrics/scores.parquet",
        "metrics/trials.parquet",
        "figures/tiny_table_vae_loss.png",
        "figures/tiny_table_probability_matrix.pdf",
        "figures/tiny_low_low_resource_curves.png",
        # the final models' calibration on held-out folds (a table and figure of the default target)
        "models/final/kernel/cv_predictions.parquet",
        "models/final/kernel/calibration.parquet",
        "tables/calibration.csv",
        "tables/calibration.md",
        "figures/calibration.png",
    ]:
        assert (r / rel).exists(), rel
    scores = pd.read_parquet(r / "metrics" / "scores.parquet")
    for col in [
        "language",
        "features",
        "negatives",
        "fraction",
        "latent_dim",
        "fold",
        "concept",
        "category",
        "method",
        "n_trials",
        "precision",
        "recall",
        "f1",
    ]:
        assert col in scores.columns
    assert set(scores["method"]) == {"predefined", "lr", "udm"}
    assert scores["f1"].between(0, 1).all()
    assert scores.loc[scores["method"] != "udm", "latent_dim"].isna().all()
    trials = pd.read_parquet(r / "metrics" / "trials.parquet")
    assert trials["n_pos"].between(1, 4).all() and trials["n_neg"].between(1, 6).all()
    # no temp files left behind by the atomic writers
    assert not list(r.rglob("*.tmp"))


def test_job_logs_a_person_can_follow(tiny_run):
    """The dataset log and summary.json say what was read; the long jobs log
    their progress: VAE loss every few epochs, classifier jobs per fraction."""
    import json
    import os

    workdir, _ = tiny_run
    logs = workdir / "logs" / "tiny"
    dataset_log = (logs / "prepare_dataset.log").read_text()
    assert "synthetic dataset: 24 instances of 6 classes" in dataset_log
    assert re.search(r"descriptions en: \d+ kept", dataset_log)
    summary = json.loads((workdir / "results" / "tiny" / "dataset" / "summary.json").read_text())
    assert summary["n_instances"] == 24 and summary["descriptions"]["en"]["n"] > 0
    vae_log = (logs / "pretrain_vae" / "kernel.log").read_text()
    epochs = TINY["vae"]["epochs"]
    assert re.search(rf"VAE 1 of \d+ \(fold 0, latent 4, seed 0, \d+ images\): epoch {epochs}/{epochs}, loss", vae_log)
    assert len(re.findall(r"VAE 1 of .*: epoch", vae_log)) >= 5  # every few epochs, not only the last
    classifier_log = (logs / "train_classifiers" / "kernel.log").read_text()
    for pct, i in (("p100", 1), ("p50", 2)):
        assert f"{pct} ({i} of 2 training fractions): en, all negatives: lr, udm-8" in classifier_log
    # the artifacts have the permissions of the umask the run had (not mkstemp's 0600)
    mask = os.umask(0o022)
    os.umask(mask)
    for path in (workdir / "results" / "tiny" / "dataset").glob("*.parquet"):
        assert path.stat().st_mode & 0o777 == 0o666 & ~mask, path


def test_tiny_table1_rows_columns_and_ranges(tiny_run):
    workdir, _ = tiny_run
    table = pd.read_csv(workdir / "results" / "tiny" / "tables" / "tiny_table.csv")
    assert list(table["method"]) == ["predefined", "lr", "udm-4", "udm-8"]
    for col in ["min_f1", "mean_f1", "max_f1", "micro_f1"]:
        assert table[col].between(0, 1).all(), col
    assert (table["min_f1"] <= table["mean_f1"]).all() and (table["mean_f1"] <= table["max_f1"]).all()
    everything = pd.read_csv(workdir / "results" / "tiny" / "tables" / "tiny_table_all_concepts.csv")
    assert everything.set_index("method").loc["lr", "n_concepts"] >= table.set_index("method").loc["lr", "n_concepts"]
    low = pd.read_csv(workdir / "results" / "tiny" / "tables" / "tiny_low.csv")
    assert {"50%", "100%"} <= set(low.columns)


def test_noop_rerun_plans_nothing(tiny_run):
    workdir, config = tiny_run
    assert planned_jobs(snakemake(workdir, "-n", configfile=config)) == {}


def test_changing_a_vae_setting_reruns_only_vae_and_downstream(tiny_run, tmp_path):
    workdir, _ = tiny_run
    changed = dict(TINY, vae={"epochs": 21})
    config = tmp_path / "changed.yaml"
    config.write_text(yaml.safe_dump(changed))
    jobs = planned_jobs(snakemake(workdir, "-n", configfile=config))
    assert set(jobs) == {
        "pretrain_vae",
        "train_classifiers",
        "evaluate_predictions",
        "make_tables",
        "plot_figure",
        "tabulate_claims",  # the claims table reads the tables
        # not the calibration: its own cross-validation reads no VAE here (the
        # tiny experiments pretrain none of the final models' latent size)
        "all",
    }
    assert jobs["pretrain_vae"] == 1  # one job trains every VAE of the kernel feature set


def test_forcerun_a_figure_rule_replots_only_figures(tiny_run):
    workdir, config = tiny_run
    jobs = planned_jobs(snakemake(workdir, "-n", "--forcerun", "plot_figure", configfile=config))
    assert set(jobs) == {"plot_figure", "all"}


def test_until_a_stage_stops_there(tiny_run):
    workdir, config = tiny_run
    jobs = planned_jobs(snakemake(workdir, "-n", "--forceall", "--until", "select_negatives", configfile=config))
    assert set(jobs) == {"prepare_dataset", "tokenize_descriptions", "select_negatives"}


def test_dataset_is_byte_identical_for_the_same_seed(tiny_run, tmp_path):
    workdir, config = tiny_run
    snakemake(tmp_path, "dataset", configfile=config)
    for name in ["instances", "images", "descriptions", "folds", "concept_categories"]:
        a = (workdir / "results" / "tiny" / "dataset" / f"{name}.parquet").read_bytes()
        b = (tmp_path / "results" / "tiny" / "dataset" / f"{name}.parquet").read_bytes()
        assert a == b, name


def write_real_layout(source: Path, target: Path) -> dict:
    """A GLS description file and an external feature CSV in the layout of the
    300-object UW subset, made from the tiny synthetic run's own outputs."""
    target.mkdir(parents=True, exist_ok=True)
    d = source / "results" / "tiny"
    instances = pd.read_parquet(d / "dataset" / "instances.parquet")
    descriptions = pd.read_parquet(d / "dataset" / "descriptions.parquet")
    cls = dict(zip(instances["instance_id"], instances["class"]))
    lines = [f"{cls[i]}/{i},{t}" for i, t in zip(descriptions["instance_id"], descriptions["text"])]
    (target / "descriptions.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    features = pd.read_parquet(d / "features" / "kernel.parquet")
    values = features.drop(columns=["image_id", "instance_id"]).to_numpy()
    table = pd.DataFrame(values, columns=[f"feature_{i}" for i in range(values.shape[1])])
    table.insert(0, "image_name", features["image_id"])
    table.to_csv(target / "features.csv", index=False)
    return {
        "seed": 3,
        "datasets": {
            "real": {
                "source": "files",
                "languages": ["en"],
                "descriptions": {"en": {"path": str(target / "descriptions.txt"), "format": "gls"}},
                "features": {
                    "path": str(target / "features.csv"),
                    "id_column": "image_name",
                    "instance_regex": r"^(?P<instance>.+)_\d+_\d+$",
                    "groups": {"external": r"^feature_\d+$"},
                },
            }
        },
        "vae": {"epochs": 10},
        "negatives": {"pvdm": {"epochs": 5}},
        "experiments": {
            "real_table": {
                "dataset": "real",
                "languages": ["en"],
                "features": ["external"],
                "negatives": ["pvdm"],
                "fractions": [1.0],
                "latent_dims": [8],
                "methods": ["predefined", "lr", "udm"],
            }
        },
        "run_experiments": ["real_table"],
    }


@pytest.mark.slow  # a second whole workflow run (the published layouts' tests run real layouts too)
def test_real_layout_runs_to_table1_and_reports_predefined_not_available(tiny_run, tmp_path):
    workdir, _ = tiny_run
    config = write_real_layout(workdir, tmp_path / "data")
    path = tmp_path / "real.yaml"
    path.write_text(yaml.safe_dump(config))
    snakemake(tmp_path, configfile=path)
    table = pd.read_csv(tmp_path / "results" / "real" / "tables" / "real_table_all_concepts.csv")
    rows = table.set_index("method")
    assert {"predefined", "lr", "udm-8"} <= set(rows.index)
    assert np.isnan(rows.loc["predefined", "mean_f1"])  # no categories: not available, not dropped
    assert "not available" in str(rows.loc["predefined", "notes"])
    assert 0 <= rows.loc["udm-8", "mean_f1"] <= 1


def test_bad_description_line_stops_before_any_other_job(tiny_run, tmp_path):
    workdir, _ = tiny_run
    config = write_real_layout(workdir, tmp_path / "data")
    gls = Path(config["datasets"]["real"]["descriptions"]["en"]["path"])
    lines = gls.read_text(encoding="utf-8").splitlines()
    lines[4] = "cube/cube_1 no comma on this line"
    gls.write_text("\n".join(lines) + "\n", encoding="utf-8")
    path = tmp_path / "real.yaml"
    path.write_text(yaml.safe_dump(config))
    result = snakemake(tmp_path, configfile=path, check=False)
    assert result.returncode != 0
    text = result.stdout + result.stderr
    assert f"{gls}:5" in text, text[-3000:]
    dataset_dir = tmp_path / "results" / "real" / "dataset"
    assert not list(dataset_dir.glob("*.parquet")), "nothing half-written may look finished"


def test_slurm_profile_dry_run_plans_the_same_jobs():
    local = planned_jobs(snakemake(REPO, "-n", "--forceall"))
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "-n",
        "--forceall",
        "--executor",
        "slurm",
        "--workflow-profile",
        str(REPO / "profiles" / "slurm"),
        "--directory",
        str(REPO),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    assert result.returncode == 0, result.stderr[-3000:]
    assert planned_jobs(result) == local


def test_batched_solver_agrees_with_scikit_learn_on_pipeline_data(tiny_run):
    """The batched Newton solver and scikit-learn, on the tiny run's real
    artifacts (features, embeddings, labels, negatives) for every method."""
    from test_classify import train_and_predict

    from udm.core.artifacts import embedding_file, frame_of, read_feature_tables, read_table
    from udm.core.config import defaults
    from udm.data.subsets import at_fraction, training_images
    from udm.features.combine import combine_feature_tables
    from udm.text.tokenize import normalize_categories

    workdir, _ = tiny_run
    d = workdir / "results" / "tiny"
    features, groups = combine_feature_tables(read_feature_tables([d / "features" / "kernel.parquet"]))
    images = read_table(d / "dataset" / "images.parquet", "images")
    folds = read_table(d / "dataset" / "folds.parquet", "folds")
    embeddings = {L: read_table(embedding_file(d / "embeddings" / "kernel", "all", L), "embeddings") for L in (4, 8)}
    categories = normalize_categories(
        read_table(d / "dataset" / "concept_categories.parquet", "concept_categories"), stem=False
    )
    out = {}
    for solver in ("batched", "sklearn"):
        pred, _ = train_and_predict(
            features=features,
            groups=groups,
            embeddings=embeddings,
            images=images,
            folds=folds,
            labels={"en": at_fraction(read_table(d / "labels" / "en.parquet", "labels"), 1.0)},
            negatives={"en": at_fraction(read_table(d / "negatives" / "en.parquet", "negatives"), 1.0)},
            categories=categories,
            train_image_ids={k: training_images(images, folds, k, 1.0, 3) for k in range(4)},
            settings=[
                {"language": "en", "negatives": "pvdm", "methods": ["lr", "predefined", "udm"], "latent_dims": [4, 8]}
            ],
            params={**defaults("classifier"), "solver": solver},
            feature_set="kernel",
            fraction=1.0,
        )
        out[solver] = frame_of(pred)
    keys = ["fold", "concept", "method", "latent_dim", "vae_seed", "image_id"]
    a = out["batched"].sort_values(keys).reset_index(drop=True)
    b = out["sklearn"].sort_values(keys).reset_index(drop=True)
    assert a[keys].astype(str).equals(b[keys].astype(str))
    assert set(a["method"]) == {"lr", "predefined", "udm"}
    pa, pb = a["probability"].to_numpy(float), b["probability"].to_numpy(float)
    assert np.abs(pa - pb).max() < 1e-4
    differ = (pa > 0.5) != (pb > 0.5)
    assert (np.abs(pa[differ] - 0.5) < 1e-4).all()


def test_tiny_run_tabulates_the_papers_claims_from_its_tables(tiny_run):
    """results/claims.csv reads the tiny experiments that config `claims` names
    (.test/config/config.yaml): Table 1's interval is the paired table's."""
    workdir, _ = tiny_run
    claims = pd.read_csv(workdir / "results" / "claims.csv").set_index("claim_id")
    assert (workdir / "results" / "claims.md").exists() and (workdir / "results" / "claims.html").exists()
    paired = pd.read_csv(workdir / "results" / "tiny" / "tables" / "tiny_table_paired.csv")
    pair = paired[(paired["reference"] == "udm-4") & (paired["baseline"] == "lr")].iloc[0]
    mean = claims.loc["table1.mean.udm50_above_lr"]
    assert mean["basis"] == "paired" and mean["settings"].startswith("tiny_table; ")
    assert (mean["ci_low"], mean["ci_high"]) == pytest.approx((pair["ci_low"], pair["ci_high"]), abs=1e-4)
    expected = "holds" if pair["ci_low"] > 0 else "reversed" if pair["ci_high"] < 0 else "level"
    assert mean["verdict"] == expected
    # what the tiny run does not have: a reason, never a figure
    assert claims.loc["table1.mean.udm50_above_udm12", "reason"] == "udm-12 is not in tiny_table's table"
    assert claims.loc["multilingual.es.udm_above_lr_10", "reason"] == "config claims.multilingual is null"
    assert claims.loc["low.udm_above_lr_10", "verdict"] == "not comparable"  # tiny_low has no 10%
    assert set(claims["verdict"]) <= {"holds", "level", "reversed", "not comparable"}


@pytest.fixture(scope="module")
def tiny_report(tiny_run):
    workdir, config = tiny_run
    snakemake(workdir, "report", configfile=config)
    return workdir / "results" / "report.html"


def test_report_target_writes_html_with_every_table_and_figure(tiny_report):
    html = tiny_report.read_text(errors="ignore")
    for name in [
        "tiny_table.html",
        "tiny_table_paired.html",
        "tiny_table_vae_loss.png",
        "tiny_low_low_resource_curves.png",
        "contact_sheet.png",
        "calibration.png",  # the final models' reliability curves
        "What the pipeline does",  # the workflow description page (workflow/report/workflow.rst)
        "F1 per concept by category",  # files named by what they are
        "platform.html",  # the numeric platform of the run (rule record_platform)
        "claims.html",  # the paper's claims against the run (rule tabulate_claims)
        "The numeric platform that computed dataset",  # its caption (workflow/report/platform.rst)
    ]:
        assert name in html, name


# Debian's chromium; CI installs it with
#   apt-get update && apt-get install -y --no-install-recommends chromium
CHROMIUM = shutil.which("chromium")
BROWSER_FLAGS = [
    "--no-sandbox",  # as root
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.mark.slow  # a headless browser clicking through every table and figure
@pytest.mark.skipif(
    CHROMIUM is None,
    reason="chromium is not installed (apt-get install -y --no-install-recommends chromium): "
    "the HTML report is not checked in a real browser",
)
def test_report_opens_in_a_browser_with_every_table_and_figure(tiny_report, tmp_path):
    """The report in headless Chromium: it opens on the workflow description,
    and every table (as a page with its title and rows) and every figure (as a
    decoded image) of the tiny config is listed, named by what it is, and opens."""
    pytest.importorskip("playwright", reason="playwright (requirements-test.txt) drives the browser")
    from playwright.sync_api import expect, sync_playwright

    from udm.core.vocab import FIGURE_TITLES, TABLE_KINDS

    # what each table's title says (udm.report.experiment_tables), so a page left
    # over from the previous click cannot pass for the next table
    titles = {
        "": "concepts with a category",
        "_each_fraction": "each fraction's own concepts",
        "_all_concepts": "all concepts",
        "_per_category": "mean F1 per category",
        "_paired": "UDM against each baseline",
    }

    experiments = {name: TINY["experiments"][name] for name in TINY["run_experiments"]}
    errors: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"),  # a fresh profile
            executable_path=CHROMIUM,
            headless=True,
            args=BROWSER_FLAGS,
            viewport={"width": 1400, "height": 900},
        )
        page = browser.new_page()
        page.on("pageerror", lambda exc: errors.append(str(exc)))

        def open_list(category: str, subcategory: str | None = None):
            """Through the menu, as a reader would: Results > category > subcategory."""
            results = page.get_by_role("link", name="Results", exact=True)
            if results.count():  # the breadcrumbs of a list shown before
                results.click()
            page.get_by_role("link", name=category, exact=True).click()
            if subcategory is not None:
                page.get_by_role("link", name=subcategory, exact=True).click()

        def show(label: str):
            """Click the view button of the result row labelled `label`."""
            row = page.locator("tr", has=page.get_by_text(label, exact=True))
            assert row.count() == 1, f"{label!r}: {row.count()} rows in {page.locator('tr').all_inner_texts()}"
            row.locator("td").last.locator("a").first.click()

        def shown_image_size() -> tuple[int, int]:
            image = page.locator("img[src^='data:image/png']").last
            image.wait_for()
            page.wait_for_function("i => i.complete && i.naturalWidth > 0", arg=image.element_handle())
            return image.evaluate("i => [i.naturalWidth, i.naturalHeight]")

        page.goto(tiny_report.as_uri())
        body = page.inner_text("body")
        assert "What the pipeline does" in body and "How to read the tables" in body

        open_list("Dataset")
        show("contact sheet: one RGB and depth view of every object")
        assert min(shown_image_size()) > 100

        for experiment, spec in experiments.items():
            open_list("Tables", experiment)
            for suffix, label in TABLE_KINDS.items():
                show(label)
                table = page.frame_locator("iframe").first
                expect(table.locator("h1")).to_contain_text(f"{experiment}: ")
                expect(table.locator("h1")).to_contain_text(titles[suffix])
                assert table.locator("tbody tr").count() >= 1, (experiment, label)
            open_list("Figures", experiment)
            for figure in spec["figures"]:
                show(FIGURE_TITLES[figure])
                width, height = shown_image_size()
                assert width > 300 and height > 200, (experiment, figure)
        browser.close()
    assert not errors, errors


def test_negatives_target_alone_on_a_tiny_config(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    snakemake(tmp_path, "negatives", configfile=config)
    r = tmp_path / "results" / "tiny"
    labels = pd.read_parquet(r / "labels" / "en.parquet")
    negatives = pd.read_parquet(r / "negatives" / "en.parquet")
    assert set(negatives["strategy"]) == {"all", "pvdm"}
    assert sorted(labels["fraction"].round(2).unique()) == [0.5, 1.0]
    # a selected negative is never a positive of the same fold, fraction and concept
    pos = labels[(labels["split"] == "train") & (labels["label"] == 1)]
    clash = negatives[negatives["selected"]].merge(pos, on=["fraction", "fold", "concept", "instance_id"])
    assert clash.empty
    assert not (r / "embeddings").exists()  # nothing beyond the requested stage ran
