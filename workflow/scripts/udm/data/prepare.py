"""The dataset's tables from its source (synthetic generator or files), one set
of tables whatever the source, and the summary of what was read (written to the
dataset stage's log and to summary.json)."""

from __future__ import annotations

import pandas as pd

# the tables every source yields, one artifact each
DATASET_TABLES = ("instances", "images", "descriptions", "ground_truth", "concept_categories")


def load_source(spec: dict, seed: int, image_dir: str, base_dir: str = ".") -> dict:
    """Tables of the dataset from its source (synthetic generator or files)."""
    languages = list(spec["languages"])
    if spec["source"] == "synthetic":
        from udm.data.synthetic.generate import generate_synthetic

        tables = generate_synthetic(spec.get("synthetic", {}), languages, seed, image_dir)
    else:
        from udm.data.ingest.assemble import ingest_dataset

        tables = ingest_dataset(spec, languages, base_dir=base_dir)
    if "feature_table" not in tables:  # no external feature table: an empty one
        empty = pd.Series([], dtype="str")
        tables["feature_table"] = pd.DataFrame({"image_id": empty, "instance_id": empty})
        tables["feature_groups"] = {}
    return tables


def dataset_summary(tables: dict, spec: dict, n_folds: int) -> dict:
    """What the dataset stage read, as JSON-able counts: the source's own
    summary (files: kept, skipped-empty, blank and duplicate description lines
    per language, unused image files, category conflicts, ...) with the table
    sizes of either source."""
    descriptions = tables["descriptions"]
    per_language = descriptions.groupby("language").size()
    summary = dict(tables.get("summary") or {})
    counts = summary.get("descriptions") or {}
    summary["descriptions"] = {
        str(lang): {**counts.get(str(lang), {}), "n": int(n)} for lang, n in per_language.items()
    }
    summary.update(
        source=spec["source"],
        n_instances=int(len(tables["instances"])),
        n_classes=int(tables["instances"]["class"].nunique()),
        n_images=int(len(tables["images"])),
        n_folds=int(n_folds),
        n_category_words=int(len(tables["concept_categories"])),
        feature_groups=dict(tables.get("feature_groups") or {}),
    )
    return summary


def summary_lines(summary: dict) -> list[str]:
    """The summary as sentences for the job's log, one fact per line."""
    lines = [
        f"{summary['source']} dataset: {summary['n_instances']} instances of {summary['n_classes']} classes, "
        f"{summary['n_images']} images, {summary['n_folds']} folds"
    ]
    for lang, c in sorted(summary["descriptions"].items()):
        parts = [f"{c['n']} kept"]
        if "skipped_empty" in c:
            parts.append(f"{c['skipped_empty']} skipped (empty text)")
        if "blank_lines" in c:
            parts.append(f"{c['blank_lines']} blank lines")
        if c.get("nul_bytes"):
            parts.append(f"{c['nul_bytes']} with a NUL byte (read as a space; warnings name the lines)")
        if "duplicates" in c:
            parts.append(f"{c['duplicates']} duplicates of an earlier line of the same instance (kept)")
        lines.append(f"descriptions {lang}: " + ", ".join(parts))
    if "images_verified" in summary:
        lines.append(f"image files checked by: {summary['images_verified']}")
    if summary.get("grey_rgb_images"):
        lines.append(f"RGB images with one grey channel (colour features grey): {summary['grey_rgb_images']}")
    if summary.get("flat_depth_maps"):
        lines.append(f"depth maps that barely vary (metres or saturated?): {summary['flat_depth_maps']}")
    if summary.get("blank_depth_maps"):
        lines.append(f"all-zero depth maps kept (images.allow_blank_depth): {summary['blank_depth_maps']}")
    if "unused_image_files" in summary:
        lines.append(f"image files not in the feature table (ignored): {summary['unused_image_files']}")
    if summary.get("feature_groups"):
        groups = ", ".join(f"{g} {n}" for g, n in summary["feature_groups"].items())
        lines.append(f"external feature table: columns per group {groups}")
    for lang, words in sorted((summary.get("category_conflicts") or {}).items()):
        lines.append(f"category conflicts {lang} (words annotated in several categories): {', '.join(words)}")
    for lang, n in sorted((summary.get("instances_without_annotation") or {}).items()):
        lines.append(f"instances without an annotation line {lang}: {n}")
    lines.append(f"category words: {summary['n_category_words']}")
    return lines
