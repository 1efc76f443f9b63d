"""One-factor-at-a-time studies: which runs a study plans, what each run
reuses, and the study table's paired rows."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from udm.core.config import validated
from udm.core.plan import Plan
from udm.core.studies import study_rows
from udm.report.study_tables import study_table, verdict

REPO = Path(__file__).resolve().parents[1]
TINY = yaml.safe_load((REPO / ".test" / "config" / "config.yaml").read_text())
STUDY = yaml.safe_load((REPO / ".test" / "config" / "study.yaml").read_text())


def tiny_study_config() -> dict:
    default = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    return validated({**default, **TINY, **STUDY})


def test_default_values_reuse_the_dataset_and_others_become_variants():
    rows, overrides = study_rows(tiny_study_config())
    by_label = {r.label: r for r in rows}
    assert by_label["classifier.C=1"].default and by_label["classifier.C=1"].method_run == "tiny"
    c = by_label["classifier.C=0.1"]
    assert c.method_run == c.lr_run == "tiny/variants/C_0.1"  # C changes LR too
    h = by_label["vae.hidden_units=32"]
    assert h.method_run == "tiny/variants/hidden_units_32" and h.lr_run == "tiny"  # LR reads no VAE setting
    assert by_label["latent_dim=4"].method_run == "tiny" and by_label["latent_dim=4"].latent_dim == 4
    assert overrides["tiny/variants/min_mentions_2"] == {"labels": {"min_mentions": 2}}
    assert len([r for r in overrides if "predefined" not in r]) == 5


def test_variant_runs_read_only_what_they_change():
    plan = Plan(tiny_study_config())
    assert plan.datasets() == ["tiny"]
    assert "tiny/variants/C_0.1" in plan.runs()
    # a classifier setting: the dataset's labels and VAEs
    assert plan.labels_run("tiny/variants/C_0.1") == "tiny" and plan.vae_run("tiny/variants/C_0.1") == "tiny"
    assert plan.section("tiny/variants/C_0.1", "classifier")["C"] == 0.1
    # a VAE setting: its own VAEs, UDM only
    run = "tiny/variants/hidden_units_32"
    assert plan.vae_run(run) == run and plan.labels_run(run) == "tiny"
    assert {s["language"]: s["methods"] for s in plan.settings(run, "kernel", "p50")} == {"en": ["udm"]}
    # the label rule: its own labels, both methods
    run = "tiny/variants/min_mentions_2"
    assert plan.labels_run(run) == run and plan.vae_run(run) == "tiny"
    assert plan.settings(run, "kernel", "p50")[0]["methods"] == ["lr", "udm"]
    # pretraining on the labelled images: one set of VAEs per fraction
    assert plan.vae_subset("tiny/variants/pretrain_on_labelled", "p50") == "p50"
    assert plan.vae_subset("tiny", "p50") == "all"
    # the dataset plans the latent sizes the study needs at the study's fractions
    assert {L for (_, _, L) in plan.vae_jobs("tiny")} >= {4, 8}


def dry_run_stats(workdir: Path, study_config: str) -> dict[str, str]:
    """Jobs per rule that `snakemake -n` plans for the tiny config and a study."""
    cmd = [
        sys.executable, "-m", "snakemake", "-n", "--cores", "2", "--snakefile", str(REPO / "Snakefile"),
        "--directory", str(workdir), "--configfile", str(REPO / ".test" / "config" / "config.yaml"),
        str(REPO / ".test" / "config" / study_config),
    ]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return dict(line.split() for line in out.split("Job stats:")[1].splitlines()[3:] if len(line.split()) == 2)


def test_study_dry_run_plans_each_variant_once(tmp_path):
    stats = dry_run_stats(tmp_path, "study.yaml")
    # the dataset + 3 VAE variants (hidden units, embedding reads the dataset's VAEs, pretrain_on)
    assert stats["pretrain_vae"] == "3"
    assert stats["select_negatives"] == "2"  # the dataset's and the label rule's
    # the dataset, 5 variants and 4 predefined-baseline runs (3 single groups, mean RGB)
    assert stats["train_classifiers"] == "10" and stats["evaluate_predictions"] == "10"
    assert stats["make_study_tables"] == "1" and stats["plot_study"] == "1"


def scores_frame(method, latent, f1_by_concept, seeds=(None,)):
    rows = []
    for seed in seeds:
        for concept, f1 in f1_by_concept.items():
            for fold in range(2):
                rows.append(
                    {"language": "en", "features": "kernel", "negatives": "pvdm", "fraction": 1.0,
                     "method": method, "latent_dim": latent, "vae_seed": seed, "fold": fold,
                     "concept": concept, "category": None, "f1": f1 + (0.02 * seed if seed else 0),
                     "tp": 1, "fp": 0, "fn": 0}
                )  # fmt: skip
    df = pd.DataFrame(rows)
    df["latent_dim"] = df["latent_dim"].astype("Int16")
    df["vae_seed"] = df["vae_seed"].astype("Int16")
    return df


def test_study_table_pairs_udm_and_lr_over_shared_concepts():
    concepts = {f"w{i}": 0.5 + 0.02 * i for i in range(12)}
    base = pd.concat(
        [
            scores_frame("lr", None, concepts),
            scores_frame("udm", 8, {c: f + 0.1 for c, f in concepts.items()}, (0, 1, 2)),
        ]
    )
    variant = scores_frame("udm", 8, {c: f - 0.1 for c, f in concepts.items()}, (0, 1, 2))
    rows = [
        {"factor": "vae.hidden_units", "value_label": "500", "label": "a", "default": True,
         "method_run": "d", "lr_run": "d", "latent_dim": 8},
        {"factor": "vae.hidden_units", "value_label": "32", "label": "b", "default": False,
         "method_run": "d/variants/x", "lr_run": "d", "latent_dim": 8},
    ]  # fmt: skip
    study = {"language": "en", "features": ["kernel"], "negatives": "pvdm", "fractions": [1.0]}
    table = study_table({"d": base, "d/variants/x": variant}, rows, study, seed=1)
    assert list(table["n_concepts"]) == [12, 12]
    # UDM seeds are 0, +0.02, +0.04 above: mean +0.02 over the seeds
    assert np.allclose(table["difference"], [0.12, -0.08])
    assert np.allclose(table["udm_seed_sd"], 0.02)
    assert [verdict(r) for _, r in table.iterrows()] == ["ahead", "behind"]


def test_predefined_runs_remap_every_category_and_cut_the_colour_group():
    from udm.core.studies import predefined_runs
    from udm.models.training.views import group_view

    runs = predefined_runs(tiny_study_config(), "tiny_study")
    groups = {entry["group"]: entry["overrides"]["classifier"]["category_groups"] for entry in runs.values()}
    assert groups["color"] == {"colour": "color", "shape": "color", "object": "color"}
    assert groups["mean_rgb"]["colour"] == "color[0:3]" and groups["mean_rgb"]["shape"] == "shape"
    columns = {"color": [f"color__{i}" for i in range(10)], "shape": ["shape__0"]}
    assert group_view(columns, "color[0:3]") == ["color__0", "color__1", "color__2"]
    assert group_view(columns, "shape") == ["shape__0"] and group_view(columns, "object") == []


CROSSED = yaml.safe_load((REPO / ".test" / "config" / "crossed_study.yaml").read_text())


def tiny_crossed_config(**study_changes) -> dict:
    default = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    studies = {name: {**spec, **study_changes} for name, spec in CROSSED["studies"].items()}
    return validated({**default, **TINY, **CROSSED, "studies": studies})


def test_crossed_study_has_a_row_per_combination_and_runs_only_udm_in_its_variants():
    config = tiny_crossed_config()
    rows, overrides = study_rows(config)
    assert len(rows) == 2 * 2 * 2 and sum(r.default for r in rows) == 1
    by_settings = {tuple(v for _, v in r.settings): r for r in rows}
    # both changed settings in one run; a single change shares the one-factor variant's name
    both = by_settings[(True, 0.1, 4)]
    assert both.method_run == "tiny/variants/standardize_embedding_true+C_0.1" and both.latent_dim == 4
    assert overrides[both.method_run] == {"classifier": {"standardize_embedding": True, "C": 0.1}}
    assert by_settings[(False, 0.1, 8)].method_run == "tiny/variants/C_0.1"
    # the latent size needs no variant, and LR always keeps the dataset's settings
    assert by_settings[(False, 1.0, 4)].method_run == "tiny" and all(r.lr_run == "tiny" for r in rows)
    plan = Plan(config)
    settings = plan.settings("tiny/variants/C_0.1", "kernel", "p50")
    assert [s["methods"] for s in settings] == [["udm"]]  # C changes LR too, but no row reads the variant's LR
    assert {L for (_, _, L) in plan.vae_jobs("tiny")} >= {4, 8}


def test_crossed_study_refuses_a_setting_that_changes_lr():
    import pytest

    from udm.core.errors import InputError

    factors = [{"key": "labels.min_mentions", "values": [1, 2]}, {"key": "classifier.C", "values": [0.1, 1.0]}]
    with pytest.raises(InputError, match=r"studies\.tiny_crossed\.factors.*labels\.min_mentions.*UDM's side only"):
        study_rows(tiny_crossed_config(factors=factors))


def test_crossed_study_table_has_a_column_per_factor_and_win_tie_loss_counts():
    concepts = {f"w{i}": 0.5 + 0.02 * i for i in range(6)}
    lr = scores_frame("lr", None, concepts)
    udm = scores_frame("udm", 8, {c: f + (0.1 if i < 4 else 0.0) for i, (c, f) in enumerate(concepts.items())})
    rows = [
        {"factor": "a x b", "value_label": "1, x", "label": "", "default": True, "method_run": "d", "lr_run": "d",
         "latent_dim": 8, "settings": [["classifier.C", "1"], ["latent_dim", "8"]]},
    ]  # fmt: skip
    study = {"language": "en", "features": ["kernel"], "negatives": "pvdm", "fractions": [1.0], "design": "crossed",
             "factors": [{"key": "classifier.C"}, {"key": "latent_dim"}]}  # fmt: skip
    table = study_table({"d": pd.concat([lr, udm])}, rows, study, seed=1)
    assert list(table.columns[:3]) == ["classifier.C", "latent_dim", "default"]
    assert table.loc[0, "classifier.C"] == "1" and table.loc[0, "latent_dim"] == "8"
    assert (table.loc[0, "wins"], table.loc[0, "ties"], table.loc[0, "losses"]) == (4, 2, 0)


def test_crossed_study_dry_run_plans_its_variants_and_heat_map(tmp_path):
    stats = dry_run_stats(tmp_path, "crossed_study.yaml")
    # the dataset and 3 variants (standardized; C 0.1; both), sharing the dataset's VAEs
    assert stats["train_classifiers"] == "4" and stats["pretrain_vae"] == "1"
    assert stats["plot_study_heatmap"] == "1" and "plot_study" not in stats


RESEARCH = yaml.safe_load((REPO / ".test" / "config" / "research_code_study.yaml").read_text())


def tiny_research_config(**study_changes) -> dict:
    default = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    studies = {name: {**spec, **study_changes} for name, spec in RESEARCH["studies"].items()}
    return validated({**default, **TINY, **RESEARCH, "studies": studies})


def test_a_set_of_settings_is_one_row_with_one_variant_run_for_both_methods():
    rows, overrides = study_rows(tiny_research_config())
    by_factor = {r.factor: r for r in rows if not r.default}
    both = by_factor["research code"]
    run = "tiny/variants/C_100000+standardize_features_false+class_weight_tile"
    assert both.method_run == both.lr_run == run  # the settings reach LR: LR from the variant too
    assert both.value == "C=100000, standardize_features=false, class_weight=tile"
    assert overrides[run] == {"classifier": {"C": 100000.0, "standardize_features": False, "class_weight": "tile"}}
    # each alone shares the one-factor variants' names; C=1 is the default row
    assert by_factor["classifier.class_weight"].lr_run == "tiny/variants/class_weight_tile"
    assert [r.label for r in rows if r.default] == ["classifier.C=1"]
    plan = Plan(tiny_research_config())
    assert plan.section(run, "classifier")["standardize_features"] is False
    assert plan.settings(run, "kernel", "p50")[0]["methods"] == ["lr", "udm"]


def test_a_set_of_default_values_is_the_default_row_and_sets_are_not_crossed():
    import pytest

    from udm.core.errors import InputError

    same = [{"set": {"classifier.C": 1.0, "classifier.class_weight": "balanced"}, "name": "pipeline"}]
    rows, overrides = study_rows(tiny_research_config(factors=same))
    assert [(r.factor, r.default, r.method_run) for r in rows] == [("pipeline", True, "tiny")] and not overrides
    with pytest.raises(InputError, match=r"studies\.tiny_research_code\.factors.*crossed"):
        study_rows(tiny_research_config(design="crossed"))


def test_a_set_factor_is_validated_naming_the_key():
    import pytest

    bad = [{"set": {"latent_dim": 4}}]
    with pytest.raises(Exception, match="latent_dim"):
        tiny_research_config(factors=bad)


def test_research_code_study_dry_run_plans_its_variants(tmp_path):
    """config/studies/research_code.yaml over the default config: 4 variant
    runs (all three settings, each alone) for kernel and cnn, Spanish in the
    kernel jobs, two tables and plots."""
    cmd = [
        sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--snakefile", str(REPO / "Snakefile"),
        "--directory", str(tmp_path), "--configfile", str(REPO / "config" / "studies" / "research_code.yaml"),
    ]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    stats = dict(line.split() for line in out.split("Job stats:")[1].splitlines()[3:] if len(line.split()) == 2)
    # the default experiments' 4 (3 feature sets of synthetic, 1 of synthetic_large) + 4 variants x 2 feature sets
    assert stats["train_classifiers"] == "12" and stats["pretrain_vae"] == "4"  # the variants read the dataset's VAEs
    assert stats["make_study_tables"] == "2" and stats["plot_study"] == "2"
    assert "results/synthetic/variants/C_100000+standardize_features_false+class_weight_tile/" in out


def test_research_code_study_tiny_dry_run(tmp_path):
    stats = dry_run_stats(tmp_path, "research_code_study.yaml")
    # the dataset's kernel job and the 4 variants' (the set; C; unscaled features; tile)
    assert stats["train_classifiers"] == "5" and stats["evaluate_predictions"] == "5"
