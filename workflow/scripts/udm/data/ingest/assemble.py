"""Ingest a real dataset described by config: check everything, return the tables.

`ingest_dataset` reads the images / feature table first (they define the
instance list), then the descriptions (whose ids must name those instances or
their images), works out each instance's class from every source that states
it, checks coverage, and reads the optional categories.  All problems are found
here, before any expensive stage runs, each as one `InputError` naming file and
line / row.

The spec (``datasets.<name>`` in the config, ``source: files``)::

    source: files
    instance_regex: '^(?P<instance>.+)_\\d+_\\d+$'  # optional: image id -> instance id
    class_regex: '^(?P<class>.+)_\\d+$'            # optional: instance id -> class
    descriptions:                                  # one file per language
      en: {path: d/en.txt, format: gls}
      es: {path: d/es.csv, format: table, id_column: item_id, text_column: description, delimiter: ","}
    images:                                        # optional
      root: d/rgbd
      rgb_pattern: "{class}/{instance}/{image}_crop.png"
      depth_pattern: "{class}/{instance}/{image}_depthcrop.png"   # optional
      verify: decode                               # decode (default) | exists
      allow_blank_depth: false                     # an all-zero depth map: error (default) or warning
    features:                                      # optional
      path: d/features.csv                         # .csv or .parquet (or format: csv|parquet)
      id_column: image_name
      instance_regex: '^(?P<instance>.+)_\\d+_\\d+$'
      groups: {object: '^feature_\\d+$'}
    categories:                                    # optional, per language
      en: {path: d/categories.csv, format: table}  # columns token,category
      es: {path: d/annotation_es.txt, format: annotation}
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from udm.core.errors import InputError
from udm.data.ingest.categories import GT_COLUMNS, load_categories, merge_categories
from udm.data.ingest.descriptions import count_duplicates, load_descriptions, resolve_descriptions
from udm.data.ingest.feature_table import read_feature_table
from udm.data.ingest.ids import DEFAULT_INSTANCE_REGEX, InstanceIndex, captured, check_class_name, compile_id_regex
from udm.data.ingest.images import assign_views, discover_images, verify_depth_headers, verify_readable

ALLOWED_KEYS: dict[str, set[str]] = {
    # "languages" (the dataset's languages) and "synthetic" are the config's; the
    # `languages` argument decides what is read
    "": {
        "source",
        "languages",
        "synthetic",
        "descriptions",
        "images",
        "features",
        "categories",
        "instance_regex",
        "class_regex",
    },
    "descriptions": {"path", "format", "id_column", "text_column", "delimiter", "encoding"},
    "images": {"root", "rgb_pattern", "depth_pattern", "verify", "allow_blank_depth"},
    "features": {"path", "format", "id_column", "instance_regex", "groups"},
    "categories": {"path", "format", "delimiter", "token_column", "category_column"},
}
REQUIRED_KEYS: dict[str, set[str]] = {
    "descriptions": {"path"},
    "images": {"root", "rgb_pattern"},
    "features": {"path", "id_column", "groups"},
    "categories": {"path"},
}
VERIFY_MODES = ("decode", "exists")


def ingest_dataset(spec: Mapping[str, Any], languages: list[str], base_dir: str | Path = ".") -> dict[str, Any]:
    """Read and check a file-based dataset.

    Returns a dict with the DataFrames "instances", "images", "descriptions",
    "ground_truth", "concept_categories" (columns as in `udm.core.artifacts.SCHEMAS`),
    "feature_table" and "feature_groups" ({group: n_columns}, config order) when a
    feature table is configured, and "summary" (a JSON-able dict of counts to log:
    skipped empty descriptions, unused image files, category conflicts, ...).
    Relative paths in `spec` are relative to `base_dir`; image paths in the
    output are ``base_dir/root/...`` as given, not resolved.
    """
    check_spec(spec, languages)
    base = Path(base_dir)
    summary: dict[str, Any] = {}
    result: dict[str, Any] = {}

    # 1. images and / or the feature table define the instance list
    feat = spec.get("features") or {}
    instance_rx = compile_id_regex(
        spec.get("instance_regex") or feat.get("instance_regex") or DEFAULT_INSTANCE_REGEX,
        "instance",
        "instance_regex",
    )
    features = None
    if feat:
        feat_rx = compile_id_regex(
            feat.get("instance_regex") or instance_rx.pattern, "instance", "features.instance_regex"
        )
        features, groups = read_feature_table(
            base / feat["path"], feat["id_column"], feat["groups"], feat_rx, feat.get("format")
        )
        result["feature_table"] = features.sort_values("image_id", kind="mergesort").reset_index(drop=True)
        result["feature_groups"] = groups
    if spec.get("images"):
        img = spec["images"]
        images = discover_images(base / img["root"], img["rgb_pattern"], img.get("depth_pattern"), instance_rx)
        if features is not None:
            images = _match_files_to_features(images, features, base / feat["path"], summary)
        if img.get("verify", "decode") == "decode":
            summary.update(verify_readable(images, bool(img.get("allow_blank_depth", False))))
        else:
            summary.update(verify_depth_headers(images))
        summary["images_verified"] = img.get("verify", "decode")
    else:
        images = _images_from_features(features)
    index = InstanceIndex(
        frozenset(images["instance_id"]), dict(zip(images["image_id"], images["instance_id"])), instance_rx
    )

    # 2. descriptions of the requested languages: ids must name those instances / images
    described, counts = [], {}
    for lang in languages:
        entry = spec["descriptions"][lang]
        path = base / entry["path"]
        raw, n = load_descriptions(entry, path)
        resolved = resolve_descriptions(raw, lang, path, index)
        described.append((path, resolved))
        counts[lang] = {"n": int(len(resolved)), **n, "duplicates": count_duplicates(resolved)}
    summary["descriptions"] = counts

    # 3. categories; an annotation also gives ground truth and states classes
    class_rx = compile_id_regex(spec["class_regex"], "class", "class_regex") if spec.get("class_regex") else None
    known = stated_classes(images, described, class_rx)  # the object word of a bare-id annotation line
    cat_tables, annotated, conflicts, unannotated = [], [], {}, {}
    for lang in languages:
        entry = (spec.get("categories") or {}).get(lang)
        if not entry:
            continue
        path = base / entry["path"]
        cats, gt, clash = load_categories(entry, path, lang, index, known)
        cat_tables.append(cats)
        conflicts.update(clash)
        if gt is not None:
            annotated.append((path, gt))
            unannotated[lang] = len(index.instances - set(gt["instance_id"]))
    summary["category_conflicts"] = conflicts
    summary["instances_without_annotation"] = unannotated

    # 4. coverage: every instance is described in every language
    for lang, (path, d) in zip(languages, described):
        check_coverage(index.instances, set(d["instance_id"]), path, lang)

    # 5. classes, from every source that states one, must agree
    classes = resolve_classes(sorted(index.instances), images, described + annotated, class_rx)

    images = assign_views(images)
    summary["n_instances"], summary["n_images"] = len(classes), len(images)
    descriptions = pd.concat([d for _, d in described], ignore_index=True)
    result.update(
        instances=pd.DataFrame({"instance_id": list(classes), "class": list(classes.values())}).astype("str"),
        images=images[["image_id", "instance_id", "view", "rgb_path", "depth_path"]].astype(
            {"image_id": "str", "instance_id": "str", "rgb_path": "str", "depth_path": "str"}
        ),
        descriptions=descriptions[["description_id", "instance_id", "language", "annotator", "text"]]
        .sort_values(["language", "description_id"])
        .reset_index(drop=True),
        ground_truth=(
            pd.concat([gt[GT_COLUMNS] for _, gt in annotated], ignore_index=True)
            if annotated
            else pd.DataFrame({c: pd.Series(dtype="str") for c in GT_COLUMNS})
        ),
        concept_categories=merge_categories(cat_tables),
        summary=summary,
    )
    return result


def check_spec(spec: Mapping[str, Any], languages: list[str]) -> None:
    """Unknown or missing keys, and languages without a description file."""
    if not isinstance(spec, Mapping):
        raise InputError(None, "dataset spec must be a mapping")
    if spec.get("source", "files") != "files":
        raise InputError(None, f"dataset spec: source must be 'files' here, got {spec.get('source')!r}")
    _check_keys(spec, "", "dataset spec")
    for section in ("images", "features"):
        if spec.get(section) is not None:
            _check_keys(spec[section], section, section)
    for section in ("descriptions", "categories"):
        for lang, entry in (spec.get(section) or {}).items():
            _check_keys(entry, section, f"{section}.{lang}")
    for lang, entry in (spec.get("descriptions") or {}).items():
        encoding = str(entry.get("encoding", "utf-8")).lower().replace("_", "-")
        if encoding not in ("utf-8", "utf8", "utf-8-sig"):
            raise InputError(None, f"descriptions.{lang}.encoding: only UTF-8 is read, got {entry['encoding']!r}")
    if not languages:
        raise InputError(None, "no languages requested")
    configured = sorted(spec.get("descriptions") or {})
    missing = [lang for lang in languages if lang not in configured]
    if missing:
        raise InputError(None, f"descriptions: no file configured for language(s) {missing} (configured: {configured})")
    if not spec.get("images") and not spec.get("features"):
        raise InputError(None, "dataset spec: give images and/or features (no visual data configured)")
    verify = (spec.get("images") or {}).get("verify", "decode")
    if verify not in VERIFY_MODES:
        raise InputError(None, f"images.verify must be one of {list(VERIFY_MODES)}, got {verify!r}")


def _check_keys(entry: Any, section: str, name: str) -> None:
    if not isinstance(entry, Mapping):
        raise InputError(None, f"{name} must be a mapping")
    unknown = sorted(set(entry) - ALLOWED_KEYS[section])
    if unknown:
        allowed = sorted(ALLOWED_KEYS[section])
        raise InputError(None, f"{name}: unknown key {unknown[0]!r} (allowed: {allowed})")
    missing = sorted(REQUIRED_KEYS.get(section, set()) - set(entry))
    if missing:
        raise InputError(None, f"{name}: missing key {missing[0]!r}")


def _images_from_features(features: pd.DataFrame) -> pd.DataFrame:
    """Images of a feature-table-only dataset: ids from the table, no files."""
    none = pd.Series([None] * len(features), dtype="str")
    return pd.DataFrame(
        {
            "image_id": features["image_id"],
            "instance_id": features["instance_id"],
            "image_class": none,
            "rgb_path": none,
            "depth_path": none,
        }
    )


def _match_files_to_features(
    files: pd.DataFrame, features: pd.DataFrame, table: Path, summary: dict[str, Any]
) -> pd.DataFrame:
    """The feature table defines the image set: each of its images needs a file;
    extra files (e.g. the other frames of a UW video) are ignored and counted."""
    have = set(files["image_id"])
    lacking = [i for i in features["image_id"] if i not in have]
    if lacking:
        raise InputError(
            table,
            f"{len(lacking)} image id(s) of the feature table have no image file matching "
            f"images.rgb_pattern, e.g. {', '.join(sorted(lacking)[:5])}",
        )
    wanted = set(features["image_id"])
    out = files[files["image_id"].isin(wanted)].reset_index(drop=True)
    summary["unused_image_files"] = int(len(files) - len(out))
    inst = dict(zip(features["image_id"], features["instance_id"]))
    for image, instance, rgb in zip(out["image_id"], out["instance_id"], out["rgb_path"]):
        if inst[image] != instance:
            raise InputError(
                rgb,
                f"image {image!r} is in instance {instance!r} by its path but {inst[image]!r} "
                "by the feature table's instance_regex",
            )
    return out


def stated_classes(
    images: pd.DataFrame, described: list[tuple[Path, pd.DataFrame]], class_rx: re.Pattern | None
) -> dict[str, str]:
    """instance -> the first class a folder, class_regex or description id states
    (`resolve_classes` checks later that they all agree)."""
    known: dict[str, str] = {}
    for instance, cls in zip(images["instance_id"], images["image_class"]):
        if isinstance(cls, str):
            known.setdefault(instance, cls)
    if class_rx is not None:
        for instance in set(images["instance_id"]):
            cls = captured(class_rx, instance, "class")
            if cls is not None:
                known.setdefault(instance, cls)
    for _, df in described:
        for instance, cls in zip(df["instance_id"], df["item_class"]):
            if isinstance(cls, str):
                known.setdefault(instance, cls)
    return known


def resolve_classes(
    instances: list[str],
    images: pd.DataFrame,
    sources: list[tuple[Path, pd.DataFrame]],
    class_rx: re.Pattern | None,
) -> dict[str, str]:
    """instance -> class from folder names, class_regex, and the ``<class>/`` prefixes
    of description / annotation ids; any disagreement or a missing class is an error."""
    known: dict[str, tuple[str, str]] = {}  # instance -> (class, where it came from)

    def state(instance: str, cls: str, path: object, where: object) -> None:
        if instance not in known:
            origin = f"{path or '<config>'}" + (f":{where}" if where is not None else "")
            known[instance] = (cls, origin)
        elif known[instance][0] != cls:
            first, origin = known[instance]
            problem = f"instance {instance!r} has class {cls!r} here but {first!r} at {origin}"
            raise InputError(path, problem, where)

    for instance, cls, rgb in zip(images["instance_id"], images["image_class"], images["rgb_path"]):
        if isinstance(cls, str):  # only with a {class} folder in the pattern
            state(instance, cls, rgb, None)
    if class_rx is not None:
        for instance in instances:
            cls = captured(class_rx, instance, "class")
            if cls is None:
                problem = f"regex {class_rx.pattern!r} does not match instance id {instance!r}"
                raise InputError(None, problem, "class_regex")
            check_class_name(cls, None, "class_regex")
            state(instance, cls, None, "class_regex")
    for path, df in sources:
        for instance, cls, line in zip(df["instance_id"], df["item_class"], df["line"]):
            if isinstance(cls, str):
                state(instance, cls, path, int(line))
    lacking = [i for i in instances if i not in known]
    if lacking:
        files = [str(path) for path, df in sources if df["instance_id"].isin(lacking).any()]
        where = files[0] if files else None
        in_files = f" in {', '.join(files)}" if files else ""
        raise InputError(
            where,
            f"no class known for {len(lacking)} instance(s), e.g. {', '.join(lacking[:5])}: their description "
            f"ids{in_files} have no '<class>/' prefix, and neither a {{class}} folder in images.rgb_pattern nor "
            "class_regex gives one; write the ids as '<class>/<instance>', or set one of those two keys",
        )
    return {i: known[i][0] for i in instances}


def check_coverage(instances: frozenset[str], described: set[str], path: Path, language: str) -> None:
    """Every instance with images / features has descriptions in this language."""
    lacking = sorted(instances - described)
    if lacking:
        raise InputError(
            path,
            f"{len(lacking)} instance(s) with images/features have no {language} description in this "
            f"file, e.g. {', '.join(lacking[:5])}",
        )
