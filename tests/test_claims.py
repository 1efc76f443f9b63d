"""The claims table: the verdict rules, and claim rows read from small hand-made
tables (udm.evaluation.verdicts, udm.report.claims, udm.report.claim_sources)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from udm.core.config import validated
from udm.evaluation import verdicts as v
from udm.report.claim_sources import claim_inputs, claim_sources
from udm.report.claims import COLUMNS, claim_rows, verdict_counts

REPO = Path(__file__).resolve().parents[1]

# ---------------------------------------------------------------- verdict rules


@pytest.mark.parametrize(
    ("low", "high", "verdict"),
    [
        (0.01, 0.05, v.HOLDS),
        (-0.01, 0.05, v.LEVEL),
        (0.0, 0.05, v.LEVEL),  # an interval touching zero contains it
        (-0.05, -0.01, v.REVERSED),
        (math.nan, 0.1, v.NOT_COMPARABLE),
    ],
)
def test_interval_verdict(low, high, verdict):
    assert v.interval_verdict(low, high) == verdict


def test_point_verdict_is_level_within_three_decimals_or_the_given_noise():
    assert v.point_verdict(0.0006) == v.HOLDS
    assert v.point_verdict(0.0004) == v.LEVEL
    assert v.point_verdict(-0.0006) == v.REVERSED
    assert v.point_verdict(-0.01, tolerance=0.02) == v.LEVEL  # within seed noise
    assert v.point_verdict(-0.03, tolerance=0.02) == v.REVERSED
    assert v.point_verdict(math.nan) == v.NOT_COMPARABLE


def test_threshold_verdict_counts_equality_as_holding():
    assert v.threshold_verdict(0.65, 0.65) == v.HOLDS
    assert v.threshold_verdict(0.6496, 0.65) == v.HOLDS  # 0.650 to the paper's 3 decimals
    assert v.threshold_verdict(0.64, 0.65) == v.REVERSED


# ---------------------------------------------------------------- sources


def config(**changes) -> dict:
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg.update(changes)
    return validated(cfg)


def test_sources_name_the_run_tables_and_say_why_a_group_is_absent():
    sources = claim_sources(config())
    assert sources["table1"]["run"] and sources["table1"]["dataset"] == "synthetic"
    assert sources["table1"]["tables"]["_paired"] == "results/synthetic/tables/table1_paired.csv"
    assert sources["larger"]["tables"] == {"_paired": "results/synthetic_large/tables/larger_paired.csv"}
    assert not sources["sensitivity"]["run"] and "study sensitivity was not run" in sources["sensitivity"]["reason"]
    inputs = claim_inputs(sources)
    assert inputs["cnn_minimum"] == "results/synthetic_large/tables/larger.csv" and "sensitivity" not in inputs

    sources = claim_sources(config(run_experiments=["table1"], claims={"multilingual": None}))
    assert "experiment low_resource was not run" in sources["low_resource"]["reason"]
    assert sources["multilingual"]["reason"] == "config claims.multilingual is null"


def test_a_claim_group_naming_no_experiment_fails_with_the_key():
    with pytest.raises(ValueError, match=r"claims\.table1: 'tabel1' is not an experiment"):
        claim_sources(config(claims={"table1": "tabel1"}))


# ---------------------------------------------------------------- rows from hand-made tables

SPEC = {
    "languages": ["en"],
    "features": ["kernel"],
    "negatives": ["pvdm"],
    "fractions": [1.0],
    "latent_dims": [12, 50, 100],
    "methods": ["predefined", "lr", "udm"],
}


def source(name, dataset="toy", spec=SPEC) -> dict:
    return {"name": name, "dataset": dataset, "run": True, "reason": None, "tables": {}, "spec": spec}


def absent(reason) -> dict:
    return {"name": None, "dataset": None, "run": False, "reason": reason, "tables": {}, "spec": {}}


def summary(rows) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["method", "latent_dim", "n_concepts", "min_f1", "mean_f1", "max_f1", "micro_f1"])


def paired(rows, fraction=False) -> pd.DataFrame:
    cols = ["reference", "baseline", "n_concepts", "mean_reference", "mean_baseline", "mean_difference"]
    cols += ["ci_low", "ci_high"]
    return pd.DataFrame(rows, columns=(["fraction", *cols] if fraction else cols))


TABLES = {
    "table1": summary(
        [
            ("predefined", None, 20, 0.30, 0.70, 0.95, 0.72),
            ("lr", None, 20, 0.20, 0.60, 0.90, 0.66),
            ("udm-12", 12, 20, 0.25, 0.65, 0.97, 0.70),
            ("udm-50", 50, 20, 0.40, 0.65, 0.90, 0.70),
            ("udm-100", 100, 20, 0.10, 0.62, 0.90, 0.69),
        ]
    ),
    "table1_paired": paired(
        [
            ("udm-50", "predefined", 20, 0.65, 0.70, -0.05, -0.09, -0.01),
            ("udm-50", "lr", 30, 0.61, 0.58, 0.03, -0.01, 0.07),
            ("udm-50", "udm-12", 30, 0.61, 0.60, 0.01, 0.002, 0.02),
        ]
    ),
    "table1_per_category": pd.DataFrame(
        [
            ("predefined", None, 0.8, 5, 0.6, 5, 0.7, 10),
            ("lr", None, 0.7, 5, 0.5, 5, 0.6, 10),
            ("udm-50", 50, 0.7, 5, 0.7, 5, 0.7, 10),
        ],
        columns=["method", "latent_dim", "colour_f1", "colour_n", "shape_f1", "shape_n", "object_f1", "object_n"],
    ),  # fmt: skip
    "larger_paired": paired([("udm-50", "lr", 40, 0.46, 0.39, 0.07, 0.02, 0.12)]),
}


def rows_for(tables=TABLES, **sources) -> pd.DataFrame:
    absent_all = {g: absent(f"{g} not run") for g in ("table1", "cnn_minimum", "low_resource", "multilingual")}
    absent_all |= {"larger": absent("larger not run"), "sensitivity": absent("study not run")}
    df = claim_rows(tables, {**absent_all, **sources})
    assert list(df.columns) == COLUMNS
    return df.set_index("claim_id")


def test_table1_claims_read_the_paired_interval_where_there_is_one():
    df = rows_for(table1=source("t1"))
    lr = df.loc["table1.mean.udm50_above_lr"]
    assert lr["basis"] == "paired" and lr["verdict"] == v.LEVEL  # -0.01..0.07 contains zero
    assert lr["pipeline"] == "udm-50 0.610 vs lr 0.580" and "30 concepts both evaluated" in lr["settings"]
    assert lr["paper"] == "udm-50 0.713 vs lr 0.607" and lr["dataset"] == "toy"
    assert df.loc["table1.mean.udm50_above_predefined", "verdict"] == v.REVERSED
    assert df.loc["table1.mean.udm50_above_udm12", "verdict"] == v.HOLDS  # 0.002..0.02
    # no paired row: the point figures of the headline table
    u100 = df.loc["table1.mean.udm50_above_udm100"]
    assert u100["basis"] == "point" and u100["difference"] == pytest.approx(0.03) and u100["verdict"] == v.HOLDS
    assert df.loc["table1.max.udm50_above_lr", "verdict"] == v.LEVEL  # 0.90 and 0.90
    assert df.loc["table1.min.udm50_above_predefined", "verdict"] == v.HOLDS
    assert df.loc["micro.udm50_above_predefined", "verdict"] == v.REVERSED  # 0.70 < 0.72


def test_category_claims_name_the_claimed_best_method_first():
    df = rows_for(table1=source("t1"))
    colour = df.loc["category.colour.predefined_above_udm50"]
    assert colour["pipeline"] == "predefined 0.800 vs udm-50 0.700" and colour["verdict"] == v.HOLDS
    assert "5 colour concepts" in colour["settings"]
    assert df.loc["category.shape.udm50_above_lr", "verdict"] == v.HOLDS
    assert df.loc["category.object.udm50_above_predefined", "verdict"] == v.LEVEL


def test_a_group_not_run_gives_not_comparable_rows_with_the_reason():
    df = rows_for(
        larger=source("big", spec={**SPEC, "features": ["cnn"], "fractions": [0.1], "methods": ["lr", "udm"]})
    )
    t1 = df[df.index.str.startswith("table1.")]
    assert len(t1) == 10 and (t1["verdict"] == v.NOT_COMPARABLE).all() and (t1["reason"] == "table1 not run").all()
    big = df.loc["larger.udm_above_lr_10"]
    assert big["verdict"] == v.HOLDS and big["ci_low"] == pytest.approx(0.02)
    assert big["settings"].startswith("big; features cnn; negatives pvdm; language en; data 10%")
    assert df.loc["few_labelled.udm50_above_lr", "verdict"] == v.NOT_COMPARABLE


def test_low_resource_and_multilingual_rows_per_setting_and_fraction():
    spec = {**SPEC, "features": ["kernel", "cnn"], "fractions": [0.1, 0.2, 1.0], "latent_dims": [50]}
    low = pd.DataFrame(
        [("kernel", "udm-50", 0.66, 0.7, 31), ("kernel", "lr", 0.5, 0.7, 31), ("cnn", "udm-50", 0.5, 0.8, 31)],
        columns=["features", "method", "10%", "100%", "n_concepts_min"],
    )
    pairs = paired(
        [(0.1, "udm-50", "lr", 40, 0.5, 0.4, 0.1, 0.05, 0.15), (0.2, "udm-50", "lr", 40, 0.5, 0.5, 0.0, -0.1, 0.1)],
        fraction=True,
    )
    pairs.insert(1, "features", "kernel")
    ml_spec = {**SPEC, "languages": ["es", "hi"], "fractions": [0.1, 0.7], "latent_dims": [50]}
    ml = paired([(0.1, "udm-50", "lr", 40, 0.3, 0.4, -0.1, -0.15, -0.05)], fraction=True)
    ml.insert(1, "language", "es")
    tables = {"low_resource": low, "low_resource_paired": pairs, "multilingual_paired": ml}
    df = rows_for(tables, low_resource=source("low", spec=spec), multilingual=source("ml", spec=ml_spec))
    assert df.loc["low.udm_floor_10.kernel.pvdm", "verdict"] == v.HOLDS  # 0.66 >= 0.65
    assert df.loc["low.udm_floor_10.cnn.pvdm", "verdict"] == v.REVERSED
    assert df.loc["low.udm_above_lr_10.kernel.pvdm", "verdict"] == v.HOLDS
    assert df.loc["low.udm_above_lr_20.kernel.pvdm", "verdict"] == v.LEVEL
    es = df.loc["multilingual.es.udm_above_lr_10"]
    assert es["verdict"] == v.REVERSED and es["paper"] == "udm 0.140 vs lr 0.050"
    assert "no hi UDM-LR pair at 70%" in df.loc["multilingual.hi.udm_above_lr_70", "reason"]
    assert len(df.filter(like="multilingual.", axis=0)) == 14


def test_hidden_size_rows_compare_500_with_the_best_other_size_within_seed_noise():
    study = pd.DataFrame(
        [
            ("vae.hidden_units", "100", "kernel", 1.0, 95, 0.61, 0.002),
            ("vae.hidden_units", "500", "kernel", 1.0, 95, 0.60, 0.003),
            ("vae.hidden_units", "100", "cnn", 1.0, 95, 0.70, 0.02),
            ("vae.hidden_units", "500", "cnn", 1.0, 95, 0.72, 0.02),
            ("classifier.C", "0.01", "kernel", 1.0, 95, 0.9, 0.002),
        ],
        columns=["factor", "value", "features", "fraction", "n_concepts", "udm_f1", "udm_seed_sd"],
    )
    df = rows_for({"sensitivity": study}, sensitivity=source("sens"))
    assert df.loc["hidden.500_best.kernel.100", "verdict"] == v.REVERSED  # -0.01 beyond 2 x 0.003
    assert df.loc["hidden.500_best.cnn.100", "verdict"] == v.LEVEL  # +0.02 within 2 x 0.02
    counts = verdict_counts(df.reset_index())
    assert sum(counts.values()) == len(df) and counts[v.REVERSED] == 1
