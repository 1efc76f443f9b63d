"""Measure how well each `predict.rank_by` ranking names new objects (asserts nothing).

    python perf/predict_ranking.py [--images 100] [--features cnn kernel] [--keep DIR] [--forcerun RULE ...]
                                   [--configfile EXTRA.yaml ...]

In a working directory (fresh, or --keep DIR holding a run of the default
config: its results are reused): the default config's `synthetic` dataset and
its final models (English), the calibration of those models, then `--images`
new RGB-D views of the same classes drawn with another synthetic seed (new
objects only: no image or object is shared with training), and one `predict`
run per feature set. From its probabilities (raw, calibrated, base rate) it
prints, per ranking and method, for the true colour, shape and object word of
every new image: the top-5 rate among all words and within its category, the
mean rank, the frequency-only ranking's top-5 rates, and the retrieval
precision (the share of a true word's 10 best-ranked new images that it
names); then the same with the common words left out; what the features could
tell with clean labels (the true word as the class of a multinomial LR: the
reference without the annotators' noise); then the calibration table
(held-out folds).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import pandas as pd
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow" / "scripts"))
sys.path.insert(0, str(REPO / "perf"))
DEFAULT = str(REPO / "config" / "config.yaml")
LAYOUT = {
    "root": "new_objects",
    "rgb_pattern": "{class}/{instance}/{image}_rgb.png",
    "depth_pattern": "{class}/{instance}/{image}_depth.png",
}


# the printed columns: top-5 among all words, within the category, the
# category's best word (the CSV's top_<category>), mean rank, retrieval
VALUES = {
    "top_k": "top5",
    "top_k_within": "top5cat",
    "top_1_within": "top1cat",
    "mean_rank": "rank",
    "retrieval_precision": "P@10",
}


def quality_table(probabilities: pd.DataFrame, summary: pd.DataFrame, truth: pd.DataFrame, leave_out=None):
    from udm.evaluation.ranking import ranking_quality
    from udm.models.deploy.word_ranking import RANKINGS

    rows = [
        r for rank_by in RANKINGS for r in ranking_quality(probabilities, summary, truth, rank_by, leave_out=leave_out)
    ]
    return pd.DataFrame(rows)


def described_table(probabilities, summary, mentions, min_mentions, leave_out=None) -> pd.DataFrame:
    from udm.evaluation.ranking import described_precision
    from udm.models.deploy.word_ranking import RANKINGS

    rows = [
        r
        for rank_by in RANKINGS
        for r in described_precision(
            probabilities, summary, mentions, rank_by, min_mentions=min_mentions, leave_out=leave_out
        )
    ]
    return pd.DataFrame(rows).set_index(["method", "rank_by"])


def print_described(table: pd.DataFrame) -> None:
    print("  top 5 words the object's own descriptions use (precision), a described colour among them (colour_hit):")
    with pd.option_context("display.width", 250, "display.float_format", "{:.2f}".format):
        print(table[["precision", "colour_hit"]].to_string())
    print(f"  frequency-only ranking, precision: {table['frequency_precision'].iloc[0]:.2f}")


def print_table(table: pd.DataFrame) -> None:
    wide = table.pivot_table(
        index=["method", "rank_by"],
        columns="category",
        values=list(VALUES),
    )
    wide.columns = [f"{VALUES[v]} {c}" for v, c in wide.columns]
    order = [f"{VALUES[v]} {c}" for v in VALUES for c in ("colour", "object", "shape")]
    wide = wide[[c for c in order if c in wide.columns]]
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.float_format", "{:.2f}".format):
        print(wide.to_string())
    freq = table.drop_duplicates("category").set_index("category")
    n = table.drop_duplicates("category").set_index("category")["n_images"].to_dict()
    print(
        "  frequency-only ranking, top 5 of all words: "
        + ", ".join(f"{c} {freq.loc[c, 'frequency_top_k']:.2f}" for c in freq.index)
        + "; within the category: "
        + ", ".join(f"{c} {freq.loc[c, 'frequency_top_k_within']:.2f}" for c in freq.index)
        + f" (images with a classifier for the true word: {n}); retrieval P@10 ceiling: "
        + ", ".join(f"{c} {freq.loc[c, 'retrieval_ceiling']:.2f}" for c in freq.index)
    )


GOALS = {"precision_at_5": 0.9, "top_object": 0.95, "top_colour": 0.85, "top_shape": 0.85}


def said_table(workdir: Path, probabilities: pd.DataFrame, summary: pd.DataFrame, mentions, truth) -> pd.DataFrame:
    """`udm.evaluation.predict_quality` of every method and ranking, and of the
    two references: what the new objects' own descriptions said."""
    from udm.evaluation.predict_quality import image_scores, reference_rankings, summarise
    from udm.models.deploy.word_ranking import RANKINGS, ranking_score
    from udm.text.deploy_labels import description_counts

    r = workdir / "results" / "synthetic"
    categories = probabilities[["concept", "category"]].drop_duplicates("concept")
    rows = []
    for method, p in probabilities.groupby("method"):
        for rank_by in RANKINGS:
            ranked = p.assign(score=ranking_score(p["probability"], p["calibrated"], p["base_rate"], rank_by))
            rows.append({"ranking": f"{method} {rank_by}", **summarise(image_scores(ranked, mentions, categories))})
    classes = pd.read_parquet(r / "dataset" / "instances.parquet")[["instance_id", "class"]].astype(str)
    train_truth = pd.read_parquet(r / "dataset" / "ground_truth.parquet")
    train_truth = train_truth[train_truth["language"] == "en"]
    tokens = pd.read_parquet(r / "tokens" / "en.parquet")
    references = reference_rankings(
        probabilities[["image_id", "instance_id"]],
        summary,
        pd.read_parquet(r / "tokens" / "en_mentions.parquet"),
        classes[classes["instance_id"].isin(set(train_truth["instance_id"]))],
        description_counts(tokens),
        truth[truth["language"] == "en"][["instance_id", "object"]].rename(columns={"object": "class"}),
    )
    for name, ranked in references.items():
        rows.append({"ranking": name, **summarise(image_scores(ranked, mentions, categories))})
    return pd.DataFrame(rows).set_index("ranking")


def print_titled(title: str, table: pd.DataFrame) -> None:
    print(title)
    with pd.option_context("display.width", 250, "display.float_format", "{:.3f}".format):
        print(table.to_string())


def print_said(table: pd.DataFrame) -> None:
    print_titled(
        "  what people said of each new object (precision@5: top 5 words its descriptions use; nDCG@10 by their"
        " counts; top_<category>: the category's best word is the one its descriptions use most):",
        table,
    )
    print("  goals: " + ", ".join(f"{m} >= {g}" for m, g in GOALS.items()))


def feature_tables(workdir: Path, fs: str, name: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One feature set's tables: the training images' as the workflow made
    them, the new views' extracted again by the same extractors."""
    from udm.core.artifacts import read_metadata
    from udm.core.config import validated
    from udm.core.vocab import feature_set_bases
    from udm.features.combine import combine_feature_tables
    from udm.features.extract import extract_base_features

    options = validated(yaml.safe_load(Path(DEFAULT).read_text()))["features"]
    r = workdir / "results" / "synthetic"
    images = pd.read_parquet(r / "predict" / f"{name}_images.parquet")
    train, new = [], []
    for base in feature_set_bases(fs):
        path = r / "features" / f"{base}.parquet"
        train.append((pd.read_parquet(path), read_metadata(path)["groups"]))
        new.append(extract_base_features(images, base, options[base], base_dir=workdir))
    return combine_feature_tables(train)[0], combine_feature_tables(new)[0]


def training_truth(workdir: Path) -> pd.DataFrame:
    truth = pd.read_parquet(workdir / "results" / "synthetic" / "dataset" / "ground_truth.parquet")
    return truth[truth["language"] == "en"]


def clean_label_table(features: tuple[pd.DataFrame, pd.DataFrame], train_truth, truth: pd.DataFrame) -> pd.DataFrame:
    """`udm.evaluation.ranking.clean_label_accuracy` of one feature set's
    (training, new) feature tables."""
    from udm.evaluation.ranking import clean_label_accuracy

    train_features, new_features = features
    rows = clean_label_accuracy(train_features, train_truth, new_features, truth[truth["language"] == "en"])
    return pd.DataFrame(rows).set_index("category")


def limits_table(workdir: Path, features, summary: pd.DataFrame, mentions: pd.DataFrame) -> pd.DataFrame:
    """`udm.evaluation.label_limits.top_word_accuracy` of the final models'
    words: one reference classifier under the final rule's labels, with the
    objects it excludes as negatives, and with the true words."""
    from udm.evaluation.label_limits import top_word_accuracy

    labels = pd.read_parquet(workdir / "results" / "synthetic" / "models" / "final" / "labels" / "en.parquet")
    categories = summary[["concept", "category"]].drop_duplicates("concept")
    labels = labels[labels["concept"].isin(set(categories["concept"]))]
    train_features, new_features = features
    return top_word_accuracy(train_features, labels, training_truth(workdir), new_features, mentions, categories)


def print_limits(table: pd.DataFrame) -> None:
    print_titled(
        "  what limits the best word of each category: one reference classifier (a logistic regression per word,"
        " C=1, on the features) under three label sets, scored as top_<category> above:",
        table,
    )


def new_object_mentions(descriptions: pd.DataFrame, *, stem: bool) -> pd.DataFrame:
    """Per new object and word: how many of its English descriptions use it
    (the pipeline's tokenizer and mention counts)."""
    from udm.text.tokenize import mention_counts, tokenize_descriptions

    en = descriptions[descriptions["language"] == "en"]
    return mention_counts(tokenize_descriptions(en, "en", stem=stem))


PICTURE = REPO / "docs" / "images" / "predict_contact_sheet.jpg"


def picture_settings(config: dict, probabilities: pd.DataFrame, seed: int) -> dict:
    """What made the README's picture: the ranking, features, method and label
    rule of its run (tests/test_readme_picture.py compares them with the defaults)."""
    return {
        "rank_by": str(probabilities["rank_by"].iloc[0]),
        "feature_set": str(probabilities["features"].iloc[0]),
        "method": str(probabilities["method"].iloc[0]),
        "labels": config["labels"],
        "models_labels": config["models"]["labels"],
        "new_objects_seed": seed,
        "command": "python perf/predict_ranking.py --picture",
    }


def make_picture(workdir: Path, config: dict, overrides: list[str], seed: int, path: Path) -> None:
    """The README's first picture: a `predict` run of the new objects with every
    `predict` setting at its default (feature set, ranking, method), its contact
    sheet as JPEG and its settings beside it (<path>.json)."""
    import json

    from PIL import Image
    from predict_speed import snakemake

    spec = {"name": "readme", "dataset": "synthetic", "images": LAYOUT}
    (workdir / "readme.yaml").write_text(yaml.safe_dump({"predict": spec}))
    snakemake(workdir, "predict", "--configfile", DEFAULT, *overrides, "models.yaml", "readme.yaml")
    out = workdir / "results" / "synthetic" / "predict"
    probabilities = pd.read_parquet(out / "readme.parquet")
    shown = probabilities[probabilities["language"] == probabilities["language"].iloc[0]]
    sheet = Image.open(out / "readme_contact_sheet.png").convert("RGB")
    if sheet.width > 1600:  # a README picture, not the full-resolution figure
        sheet = sheet.resize((1600, round(sheet.height * 1600 / sheet.width)), Image.LANCZOS)
    sheet.save(path, quality=80, optimize=True)
    from udm.core.deploy import Deploy
    from udm.core.plan import Plan

    method = Deploy({**config, "predict": spec}, Plan(config)).predict["method"]  # the contact sheet's
    settings = picture_settings(config, shown[shown["method"] == method], seed)
    path.with_suffix(".json").write_text(json.dumps(settings, indent=2, sort_keys=True) + "\n")
    print(f"wrote {path} and {path.with_suffix('.json').name}: {settings}")


def main() -> None:
    from predict_speed import new_objects, snakemake

    parser = argparse.ArgumentParser()
    parser.add_argument("--images", type=int, default=100)
    # default: the feature sets `predict` prefers (config predict.preferred_features),
    # so that --picture shows the default predict's own final models
    parser.add_argument("--features", nargs="+", default=None)
    parser.add_argument("--seed", type=int, default=777)
    parser.add_argument("--picture", action="store_true", help=f"also remake {PICTURE.relative_to(REPO)} (and .json)")
    parser.add_argument("--said-only", action="store_true", help="print only what the descriptions said")
    parser.add_argument("--keep", type=Path, help="working directory to use and keep")
    parser.add_argument("--forcerun", nargs="*", default=[], help="rules to rerun (e.g. train_classifiers)")
    parser.add_argument(
        "--configfile",
        nargs="*",
        type=Path,
        default=[],
        help="config files applied after the default (e.g. a label rule)",
    )
    args = parser.parse_args()
    if args.features is None:
        from udm.core.config import validated

        args.features = list(validated(yaml.safe_load(Path(DEFAULT).read_text()))["predict"]["preferred_features"])
    workdir = args.keep or Path(tempfile.mkdtemp(prefix="udm-ranking-"))
    workdir.mkdir(parents=True, exist_ok=True)
    config = yaml.safe_load(Path(DEFAULT).read_text())
    overrides = [str(f.resolve()) for f in args.configfile]
    synthetic = {}  # the training dataset's settings an override changes: the new objects follow them
    for extra in overrides:
        extra = yaml.safe_load(Path(extra).read_text()) or {}
        config["labels"] = {**config["labels"], **extra.get("labels", {})}
        synthetic.update(extra.get("datasets", {}).get("synthetic", {}).get("synthetic", {}))
    truth, descriptions = new_objects(workdir, args.images, args.seed, with_descriptions=True, synthetic=synthetic)
    # the run's own label rule says which words a new object's descriptions "use"
    min_mentions = int(config["labels"]["min_mentions"])
    mentions = new_object_mentions(descriptions, stem=bool(config["tokenize"]["stem"]))
    models = {"datasets": ["synthetic"], "languages": ["en"], "features": args.features}
    (workdir / "models.yaml").write_text(yaml.safe_dump({"models": models}))
    force = ["--forcerun", *args.forcerun] if args.forcerun else []
    for fs in args.features:
        name = f"ranking_{fs.replace('+', '_')}"  # a predict name is [A-Za-z0-9_]
        spec = {"name": name, "dataset": "synthetic", "images": LAYOUT, "feature_set": fs}
        (workdir / f"{name}.yaml").write_text(yaml.safe_dump({"predict": spec}))
        wall = snakemake(workdir, "predict", *force, "--configfile", DEFAULT, *overrides, "models.yaml", f"{name}.yaml")
        force = []  # once is enough
        r = workdir / "results" / "synthetic"
        probabilities = pd.read_parquet(r / "predict" / f"{name}.parquet")
        probabilities = probabilities[probabilities["language"] == "en"]
        summary = pd.read_parquet(r / "models" / "final" / fs / "summary.parquet")
        summary = summary[(summary["language"] == "en") & summary["trained"]]
        en = truth[truth["language"] == "en"]
        n_words = probabilities["concept"].nunique()
        default = probabilities["rank_by"].iloc[0]
        print(
            f"\n== {fs}: {args.images} new views, {n_words} words, predict {wall:.0f} s wall; default rank_by {default};"
            f" labels.min_mentions {min_mentions}"
        )
        said = said_table(workdir, probabilities, summary, mentions, truth)
        print_said(said)
        features = feature_tables(workdir, fs, name)
        print_limits(limits_table(workdir, features, summary, mentions))
        if args.said_only:
            said.assign(features=fs, seed=args.seed).to_csv(workdir / f"said_{name}_{args.seed}.csv")
            continue
        print_table(quality_table(probabilities, summary, en))
        print_described(described_table(probabilities, summary, mentions, min_mentions))
        common = sorted(set(probabilities.loc[probabilities["common"], "concept"]))
        print(f"\n-- the same with the {len(common)} common words left out ({', '.join(common)}):")
        kept = summary[~summary["concept"].isin(common)]
        print_table(quality_table(probabilities, kept, en, leave_out=set(common)))
        print_described(described_table(probabilities, kept, mentions, min_mentions, leave_out=set(common)))
        ceiling = clean_label_table(features, training_truth(workdir), truth)
        print(
            "\n-- with clean labels (a multinomial LR on the training objects' true words, applied to the new views):"
        )
        with pd.option_context("display.float_format", "{:.2f}".format):
            print(ceiling.rename(columns={"top_k": "top_2"}).to_string())
        calibration = pd.read_parquet(r / "models" / "final" / fs / "calibration_scores.parquet")
        print("\n-- calibration on held-out folds:")
        with pd.option_context("display.width", 250, "display.float_format", "{:.3f}".format):
            print(calibration[calibration["language"] == "en"].to_string(index=False))
    if args.picture:
        from udm.core.config import validated

        effective = yaml.safe_load(Path(DEFAULT).read_text())
        for extra in overrides:
            for key, value in (yaml.safe_load(Path(extra).read_text()) or {}).items():
                effective[key] = {**effective.get(key, {}), **value} if isinstance(value, dict) else value
        make_picture(workdir, validated(effective), overrides, args.seed, PICTURE)
    print(f"working directory: {workdir}")


if __name__ == "__main__":
    main()
