"""CI's table comparison (.ci/compare_results.py) on the committed tables: exact on
one numeric platform; across platforms it lets VAE noise through and still
fails on a real regression."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("compare_results", ROOT / ".ci" / "compare_results.py")
compare_results = importlib.util.module_from_spec(spec)
sys.modules["compare_results"] = compare_results  # dataclasses look their module up
spec.loader.exec_module(compare_results)

SETTINGS = compare_results.Settings(
    n_seeds=3,
    n_trials=10,
    n_folds=4,
    experiment_features={"table1": ["kernel"], "low_resource": ["kernel", "cnn", "kernel+cnn"], "larger": ["cnn"]},
)


def platform(model: str, extensions: list[str]) -> dict:
    return {
        "cpu": {"model": model, "vendor": "x", "vector_extensions": extensions},
        "libraries": {"torch": "2.13.0+cpu"},
        "numerics": {"portable": False, "environment": {}},
        "code_paths": {"torch_cpu_capability": "AVX512" if "avx512f" in extensions else "AVX2"},
        "threads": {},
    }


AVX512 = platform("Intel Xeon", ["avx", "fma", "avx2", "avx512f"])
AVX2 = platform("AMD EPYC", ["avx", "fma", "avx2"])


@pytest.fixture
def runs(tmp_path):
    """Two copies of the committed synthetic tables (table1 and low_resource)."""
    dirs = []
    for name in ("committed", "regenerated"):
        tables = tmp_path / name / "synthetic" / "tables"
        tables.mkdir(parents=True)
        for stem in ("table1", "table1_paired", "table1_per_category", "low_resource", "low_resource_paired"):
            shutil.copy(ROOT / "results" / "synthetic" / "tables" / f"{stem}.csv", tables)
        dirs.append(tmp_path / name)
    return dirs


def set_platforms(runs, old: dict, new: dict) -> None:
    for run, record in zip(runs, (old, new)):
        (run / "synthetic" / "tables" / "platform.json").write_text(json.dumps(record))


def edit(run: Path, stem: str, row: dict, column: str, change) -> float:
    """Change one cell of a table (the row picked by its key columns); returns the old value."""
    path = run / "synthetic" / "tables" / f"{stem}.csv"
    df = pd.read_csv(path)
    mask = pd.Series(True, index=df.index)
    for k, v in row.items():
        mask &= df[k].astype(str) == str(v)
    assert mask.sum() == 1, (stem, row)
    old = float(df.loc[mask, column].iloc[0])
    df.loc[mask, column] = change(old)
    df.to_csv(path, index=False)
    return old


def problems(runs, noise: dict | None = None) -> list[str]:
    """The comparison's findings, with the given measured noise (none: the fixed rules)."""
    return compare_results.compare(*runs, settings=SETTINGS, noise=noise or {})[0]


def cell_tolerance(run: Path, stem: str, row: dict, flips: float) -> float:
    """`flips` changed test trials of the row's concepts, as a mean F1."""
    df = pd.read_csv(run / "synthetic" / "tables" / f"{stem}.csv")
    mask = pd.Series(True, index=df.index)
    for k, v in row.items():
        mask &= df[k].astype(str) == str(v)
    n = float(df.loc[mask, [c for c in ("n_concepts", "n_concepts_min") if c in df][0]].iloc[0])
    return flips / (SETTINGS.n_trials * SETTINGS.n_folds * n)


def test_identical_tables_pass_on_either_platform_relation(runs):
    set_platforms(runs, AVX2, AVX2)
    assert problems(runs) == []
    set_platforms(runs, AVX512, AVX2)
    assert problems(runs) == []


def test_within_seed_noise_passes_across_platforms_but_not_on_one(runs):
    # the cross-machine changes: UDM-50 mean 0.6383 -> 0.6435, UDM-12 min, a p-value by 0.30
    edit(runs[1], "table1", {"method": "udm-50"}, "mean_f1", lambda v: v + 0.0052)
    edit(runs[1], "table1", {"method": "udm-12"}, "min_f1", lambda v: v - 0.0192)
    edit(runs[1], "table1_paired", {"reference": "udm-50", "baseline": "lr"}, "p_value", lambda v: min(1.0, v + 0.3))
    edit(runs[1], "low_resource", {"features": "cnn", "negatives": "all", "method": "lr"}, "20%", lambda v: v - 0.0007)
    set_platforms(runs, AVX512, AVX2)
    assert problems(runs) == []
    set_platforms(runs, AVX2, AVX2)
    found = problems(runs)
    assert len(found) == 4 and all("synthetic/tables/table1" in p or "low_resource" in p for p in found)


def test_missing_record_means_cross_platform_rules(runs):
    edit(runs[1], "table1", {"method": "udm-50"}, "mean_f1", lambda v: v + 0.0052)
    assert problems(runs) == []


def test_udm_mean_beyond_its_seed_noise_fails(runs):
    set_platforms(runs, AVX512, AVX2)
    # the row's tolerance is floored by the table's pooled seed spread: at most its largest
    sd = pd.read_csv(runs[0] / "synthetic" / "tables" / "table1.csv")["seed_sd"].max()
    tolerance = compare_results.Z_SEED * (2 / 3) ** 0.5 * sd
    edit(runs[1], "table1", {"method": "udm-50"}, "mean_f1", lambda v: v + 1.5 * tolerance)
    found = problems(runs)
    assert len(found) == 1 and "mean_f1" in found[0] and "table1.csv" in found[0]


def test_changed_kernel_lr_row_fails(runs):
    set_platforms(runs, AVX512, AVX2)
    edit(
        runs[1], "low_resource", {"features": "kernel", "negatives": "pvdm", "method": "lr"}, "40%", lambda v: v + 0.01
    )
    found = problems(runs)
    assert len(found) == 1 and "'40%'" in found[0]


def test_changed_predefined_row_fails(runs):
    set_platforms(runs, AVX512, AVX2)
    edit(runs[1], "table1_per_category", {"method": "predefined"}, "shape_f1", lambda v: v - 0.01)
    assert len(problems(runs)) == 1


def test_missing_concept_fails(runs):
    set_platforms(runs, AVX512, AVX2)
    edit(runs[1], "table1", {"method": "udm-50"}, "n_concepts", lambda v: v - 1)
    found = problems(runs)
    assert len(found) == 1 and "n_concepts" in found[0]


def test_missing_row_or_table_fails(runs):
    set_platforms(runs, AVX512, AVX2)
    path = runs[1] / "synthetic" / "tables" / "low_resource.csv"
    pd.read_csv(path).iloc[:-1].to_csv(path, index=False)
    (runs[1] / "synthetic" / "tables" / "table1_paired.csv").unlink()
    found = problems(runs)
    assert any("low_resource.csv: shape/columns changed" in p for p in found)
    assert any("table1_paired.csv: not regenerated" in p for p in found)


def test_cnn_lr_row_gets_prediction_flips_not_vae_noise(runs):
    set_platforms(runs, AVX512, AVX2)
    row = {"features": "cnn", "negatives": "pvdm", "method": "lr"}
    # 8 changed trials of the row's concepts x 40 trials; a VAE row of this table allows far more
    tolerance = cell_tolerance(runs[0], "low_resource", row, compare_results.FLIPS_CNN)
    edit(runs[1], "low_resource", row, "30%", lambda v: v + 0.8 * tolerance)
    assert problems(runs) == []
    edit(runs[1], "low_resource", row, "30%", lambda v: v + 0.7 * tolerance)
    found = problems(runs)
    assert len(found) == 1 and "'30%'" in found[0]


def test_udm_win_counts_are_reported_across_platforms_and_exact_on_one(runs):
    # a VAE draw moves near-ties across zero: UDM-50's wins against LR are noise across machines
    edit(runs[1], "table1_paired", {"reference": "udm-50", "baseline": "lr"}, "wins", lambda v: v + 2)
    edit(runs[1], "table1_paired", {"reference": "udm-50", "baseline": "lr"}, "losses", lambda v: v - 2)
    set_platforms(runs, AVX512, AVX2)
    assert problems(runs) == []
    set_platforms(runs, AVX2, AVX2)
    assert len(problems(runs)) == 2


# --- per-stage decisions from the records' numeric fingerprints ---

FINGERPRINTS = {"stages": {s: f"digest-{s}" for s in compare_results.STAGES}, "parts": {}}


def fingerprinted(record: dict, *differing: str) -> dict:
    stages = {s: (f"other-{s}" if s in differing else v) for s, v in FINGERPRINTS["stages"].items()}
    return {**record, "fingerprints": {"stages": stages, "parts": {}}}


def test_equal_fingerprints_mean_exact_whatever_the_cpu_names(runs):
    set_platforms(runs, fingerprinted(AVX512), fingerprinted(AVX2))
    edit(runs[1], "low_resource", {"features": "cnn", "negatives": "pvdm", "method": "lr"}, "30%", lambda v: v + 1e-4)
    found = problems(runs)
    assert len(found) == 1 and "'30%'" in found[0]


def test_a_differing_cnn_fingerprint_loosens_the_cnn_rows_only(runs, capsys):
    set_platforms(runs, fingerprinted(AVX2), fingerprinted(AVX2, "cnn"))
    cnn_row = {"features": "cnn", "negatives": "pvdm", "method": "lr"}
    edit(runs[1], "low_resource", cnn_row, "30%", lambda v: v + 1e-4)
    assert problems(runs) == []
    assert "stages whose numeric fingerprints differ: cnn" in capsys.readouterr().out
    # the kernel rows stay exact: neither the CNN nor its preprocessing feeds them
    edit(
        runs[1], "low_resource", {"features": "kernel", "negatives": "pvdm", "method": "lr"}, "30%", lambda v: v + 1e-4
    )
    found = problems(runs)
    assert len(found) == 1 and "'30%'" in found[0]
    verdicts = compare_results.compare(*runs, settings=SETTINGS, noise={})[1]
    low = next(v for v in verdicts if v.table.endswith("low_resource.csv"))
    assert low.rule == "cross-platform where cnn differ, exact elsewhere"


def test_a_differing_vae_fingerprint_loosens_udm_cells_only(runs):
    set_platforms(runs, fingerprinted(AVX2), fingerprinted(AVX2, "vae"))
    edit(runs[1], "table1", {"method": "udm-50"}, "mean_f1", lambda v: v + 0.001)
    assert problems(runs) == []
    edit(runs[1], "table1", {"method": "lr"}, "mean_f1", lambda v: v + 1e-4)
    assert len(problems(runs)) == 1


@pytest.mark.parametrize("method", ["lr", "svm", "mlp"])
def test_measured_noise_sets_each_methods_tolerance_and_a_regression_still_fails(runs, method):
    """A method that amplifies a platform's last bits (measured spread 6 trials)
    gets Z_NOISE times that; twice as much fails, and so does a real regression."""
    set_platforms(runs, fingerprinted(AVX2), fingerprinted(AVX2, "cnn"))
    row = {"features": "cnn", "negatives": "pvdm", "method": method}
    noise = {f"low_resource|{method}|cnn|": 6.0}
    tolerance = cell_tolerance(runs[0], "low_resource", row, compare_results.Z_NOISE * 6.0)
    edit(runs[1], "low_resource", row, "10%", lambda v: v + 0.9 * tolerance)
    assert problems(runs, noise) == []
    edit(runs[1], "low_resource", row, "10%", lambda v: v + 1.1 * tolerance)
    assert len(problems(runs, noise)) == 1
    edit(runs[1], "low_resource", row, "10%", lambda v: v - 2 * tolerance + 0.03)  # a regression of 0.03
    assert len(problems(runs, noise)) == 1


def test_measured_noise_of_one_setting_does_not_loosen_another(runs):
    """The noise of a method at one study setting (LR at C = 1e5) is its own."""
    set_platforms(runs, fingerprinted(AVX2), fingerprinted(AVX2, "cnn"))
    row = {"features": "cnn", "negatives": "pvdm", "method": "lr"}
    noise = {"low_resource|lr|cnn|classifier.C=100000.0": 50.0}
    tolerance = cell_tolerance(runs[0], "low_resource", row, compare_results.FLIPS_CNN)
    edit(runs[1], "low_resource", row, "10%", lambda v: v + 1.5 * tolerance)
    assert len(problems(runs, noise)) == 1


def test_feeding_stages_follow_features_and_methods():
    row = pd.Series({"features": "kernel+cnn", "method": "mlp"})
    assert compare_results.feeding_stages(row, "10%", []) == {"render", "pvdm", "kernel", "preprocess", "cnn", "mlp"}
    row = pd.Series({"method": "udm-50"})
    assert compare_results.feeding_stages(row, "mean_f1", ["kernel"]) == {"render", "pvdm", "kernel", "vae", "solver"}
    # a plug-in may use anything
    assert compare_results.feeding_stages(pd.Series({"method": "mine"}), "mean_f1", ["kernel"]) == set(
        compare_results.STAGES
    )


def test_the_committed_noise_measurement_covers_every_method_of_the_committed_tables():
    noise = compare_results.read_noise()
    if not noise:
        pytest.skip("no .ci/platform_noise.json committed")
    methods = {g.split("|")[1] for g in noise}
    assert {"lr", "udm", "svm", "mlp", "predefined"} <= {m for ms in methods for m in ms.split("+")}
    assert all(v > 0 for v in noise.values())
