"""Tables and the paired comparison on a hand-made scores frame."""

import numpy as np
import pandas as pd
import pytest

from udm.evaluation.statistics import paired_comparison
from udm.report.tables import fraction_table, per_category_table, table1, write_csv_md

CATEGORY = {"red": "colour", "cube": "shape", "banana": "object", "the": None}
# (method, latent_dim) -> concept -> [(f1, tp, fp, fn) per fold]
HAND = {
    ("lr", None): {
        "red": [(0.6, 6, 2, 6), (0.8, 8, 2, 2)],
        "cube": [(0.4, 3, 5, 4), (0.2, 2, 6, 8)],
        "banana": [(1.0, 10, 0, 0), (0.9, 9, 1, 1)],
        "the": [(0.1, 1, 9, 9)],  # evaluated in fold 0 only
    },
    ("udm", 50): {
        "red": [(0.9, 9, 1, 1), (0.9, 9, 1, 1)],
        "cube": [(0.4, 4, 6, 6), (0.4, 4, 6, 6)],
        "banana": [(1.0, 10, 0, 0), (1.0, 10, 0, 0)],
        "the": [(0.35, 3, 5, 6)],
    },
    ("udm", 12): {c: [(0.5, 5, 5, 5)] * 2 for c in ("red", "cube", "banana", "the")},
    ("predefined", None): {
        "red": [(0.8, 8, 2, 2), (0.8, 8, 2, 2)],
        "cube": [(0.4, 4, 6, 6), (0.4, 4, 6, 6)],
        "banana": [(0.6, 6, 4, 4), (0.6, 6, 4, 4)],
    },
}
SLICE = dict(language="en", features="classical", negatives="all", fraction=1.0)


def make_scores(hand=HAND, category=CATEGORY, **setting):
    s = {**SLICE, **setting}
    rows = []
    for (method, dim), concepts in hand.items():
        for concept, folds in concepts.items():
            for fold, (f1, tp, fp, fn) in enumerate(folds):
                rows.append(
                    {
                        **s,
                        "latent_dim": dim,
                        "vae_seed": None if dim is None else 0,
                        "fold": fold,
                        "concept": concept,
                        "category": category[concept],
                        "method": method,
                        "n_trials": 10,
                        "n_train_pos": 5,
                        "n_train_neg": 10,
                        "tp": tp,
                        "fp": fp,
                        "fn": fn,
                        "precision": f1,
                        "recall": f1,
                        "f1": f1,
                        "n_train_mentions": 7,
                    }
                )
    df = pd.DataFrame(rows)
    df["latent_dim"] = df["latent_dim"].astype("Int16")
    return df


def all_scores():
    # a second slice with other numbers that must never leak into the first
    noise = {k: {c: [(0.0, 0, 9, 9)] for c in v} for k, v in HAND.items()}
    return pd.concat(
        [make_scores(), make_scores(noise, fraction=0.5), make_scores(noise, language="es")], ignore_index=True
    )


def test_table1_categorised_concepts():
    t = table1(all_scores(), **SLICE, latent_dims=[12, 50], with_category_only=True)
    assert list(t["method"]) == ["predefined", "lr", "udm-12", "udm-50"]
    assert list(t.columns) == [
        "method",
        "latent_dim",
        "n_concepts",
        "min_f1",
        "mean_f1",
        "max_f1",
        "micro_f1",
        "seed_sd",
        "notes",
    ]
    lr = t.set_index("method").loc["lr"]
    assert lr["n_concepts"] == 3
    assert (lr["min_f1"], lr["mean_f1"], lr["max_f1"]) == pytest.approx((0.3, 0.65, 0.95))
    tp, fp, fn = 6 + 8 + 3 + 2 + 10 + 9, 2 + 2 + 5 + 6 + 0 + 1, 6 + 2 + 4 + 8 + 0 + 1
    assert lr["micro_f1"] == pytest.approx(2 * tp / (2 * tp + fp + fn))
    pre = t.set_index("method").loc["predefined"]
    assert pre["mean_f1"] == pytest.approx(0.6) and pre["micro_f1"] == pytest.approx(2 * 36 / (2 * 36 + 24 + 24))
    assert t.set_index("method").loc["udm-50", "latent_dim"] == 50 and pd.isna(lr["latent_dim"])


def test_table1_all_concepts_notes_predefined_coverage():
    t = table1(all_scores(), **SLICE, latent_dims=[50], with_category_only=False).set_index("method")
    assert t.loc["lr", "n_concepts"] == 4
    assert t.loc["lr", "mean_f1"] == pytest.approx((0.7 + 0.3 + 0.95 + 0.1) / 4)
    assert t.loc["lr", "min_f1"] == pytest.approx(0.1)
    assert t.loc["predefined", "n_concepts"] == 3
    assert "3 of 4" in t.loc["predefined", "notes"]


def test_table1_without_any_category_reports_predefined_unavailable():
    scores = make_scores({k: v for k, v in HAND.items() if k[0] != "predefined"}, category=dict.fromkeys(CATEGORY))
    t = table1(scores, **SLICE, latent_dims=[50], with_category_only=False).set_index("method")
    assert list(t.index) == ["predefined", "lr", "udm-50"]
    assert np.isnan(t.loc["predefined", "mean_f1"]) and t.loc["predefined", "n_concepts"] == 0
    assert t.loc["predefined", "notes"].startswith("not available")
    assert t.loc["lr", "n_concepts"] == 4


def test_per_category_table():
    t = per_category_table(all_scores(), **SLICE, latent_dims=[50]).set_index("method")
    assert t.loc["lr", "colour_f1"] == pytest.approx(0.7)
    assert t.loc["lr", "shape_f1"] == pytest.approx(0.3)
    assert t.loc["predefined", "object_f1"] == pytest.approx(0.6)
    assert (t[["colour_n", "shape_n", "object_n"]] == 1).all().all()


def test_fraction_table_rows_and_percent_columns():
    scores = pd.concat(
        [make_scores(), make_scores(fraction=0.1), make_scores(language="es", fraction=0.1)], ignore_index=True
    )
    t = fraction_table(
        scores,
        rows=["language", "method", "latent_dim"],
        features="classical",
        negatives="all",
        latent_dim=[50, None],
        method=["lr", "udm"],
    )
    assert list(t.columns) == [
        "language",
        "method",
        "latent_dim",
        "10%",
        "100%",
        "n_concepts_min",
        "n_concepts_max",
        "seed_sd_max",
    ]
    assert list(zip(t["language"], t["method"])) == [("en", "lr"), ("en", "udm-50"), ("es", "lr"), ("es", "udm-50")]
    en_lr = t.iloc[0]
    assert en_lr["10%"] == pytest.approx((0.7 + 0.3 + 0.95 + 0.1) / 4) and en_lr["100%"] == en_lr["10%"]
    assert np.isnan(t.iloc[2]["100%"])  # Spanish was only run at 10%
    assert en_lr["n_concepts_max"] == 4


def test_paired_comparison_hand_example():
    r = paired_comparison(
        all_scores(), reference=("udm", 50), baselines=[("lr", None), ("predefined", None)], seed=7, **SLICE
    ).set_index("baseline")
    lr = r.loc["lr"]
    # differences 0.2, 0.1, 0.05, 0.25: all positive, n = 4 -> exact two-sided p = 2 / 2**4
    assert lr["n_concepts"] == 4
    assert lr["mean_difference"] == pytest.approx(0.15)
    assert lr["p_value"] == pytest.approx(0.125)
    assert 0.05 <= lr["ci_low"] <= 0.15 <= lr["ci_high"] <= 0.25 and lr["ci_low"] < lr["ci_high"]
    pre = r.loc["predefined"]
    # 0.1, 0.0, 0.4 over the 3 shared concepts; the zero is dropped -> n = 2, p = 0.5
    assert pre["n_concepts"] == 3 and pre["mean_difference"] == pytest.approx(0.5 / 3)
    assert pre["p_value"] == pytest.approx(0.5)
    again = paired_comparison(all_scores(), baselines=[("lr", None)], seed=7, **SLICE)
    assert again.iloc[0]["ci_low"] == lr["ci_low"]


def test_paired_comparison_all_zero_differences():
    hand = {("udm", 50): HAND[("udm", 50)], ("lr", None): HAND[("udm", 50)]}
    r = paired_comparison(make_scores(hand), baselines=[("lr", None)], seed=1, **SLICE).iloc[0]
    assert r["mean_difference"] == 0 and r["p_value"] == 1.0 and r["ci_low"] == r["ci_high"] == 0


def test_write_csv_md(tmp_path):
    t = table1(all_scores(), **SLICE, latent_dims=[50], with_category_only=True)
    csv, md = tmp_path / "table1.csv", tmp_path / "table1.md"
    write_csv_md(t, csv, md, "Table 1", ["F1 over 10 trials", "n = 3 concepts"])
    lines = csv.read_text().splitlines()
    assert lines[0] == "method,latent_dim,n_concepts,min_f1,mean_f1,max_f1,micro_f1,seed_sd,notes"
    assert lines[2].startswith("lr,,3,0.3000,0.6500,0.9500,0.6726,")
    text = md.read_text()
    assert text.startswith("# Table 1\n\n| method | latent_dim |")
    assert "| udm-50 | 50 | 3 |" in text and "- n = 3 concepts" in text
    first = csv.read_bytes(), md.read_bytes()
    write_csv_md(t, csv, md, "Table 1", ["F1 over 10 trials", "n = 3 concepts"])
    assert (csv.read_bytes(), md.read_bytes()) == first


def test_fraction_table_per_category_rows():
    scores = pd.concat([make_scores(), make_scores(fraction=0.1)], ignore_index=True)
    t = fraction_table(scores, rows=["category", "method", "latent_dim"], with_category_only=True, method="lr")
    assert list(t["category"]) == ["colour", "object", "shape"]  # "the" has no category
    assert t.set_index("category").loc["shape", "10%"] == pytest.approx(0.3)
    assert (t["method"] == "lr").all() and (t["n_concepts_max"] == 1).all()


def test_tables_are_also_written_as_an_html_page_for_the_report(tmp_path):
    """A browser cannot show a CSV inline: the report shows this page instead."""
    from udm.report.tables import write_csv_md

    df = pd.DataFrame({"method": ["lr", "udm-50 <b>"], "mean_f1": [0.51234, float("nan")]})
    out = {ext: tmp_path / f"t.{ext}" for ext in ("csv", "md", "html")}
    write_csv_md(df, out["csv"], out["md"], "t1: main & more", notes=["a note"], html_path=out["html"])
    page = out["html"].read_text()
    assert "<h1>t1: main &amp; more</h1>" in page and "<li>a note</li>" in page
    assert '<td class="num">0.5123</td>' in page and '<td class="num">n/a</td>' in page
    assert "udm-50 &lt;b&gt;" in page  # escaped
    assert out["csv"].read_text().splitlines()[1] == "lr,0.5123"
