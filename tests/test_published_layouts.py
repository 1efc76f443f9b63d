"""The two published datasets, laid out as config/examples/ describes them, run
end to end with the example configs unchanged.

The fixtures have the shapes of the real files (../shared/DATA-FACTS.md), at a
smaller size: fewer classes, the structure kept.

- UW-300-like: GLS descriptions ``<class>/<class>_<inst>,<text>`` with 6-34 per
  instance, classes of 3 instances for 4 folds, 5 images per instance, a 51-column
  ``feature_0..feature_50`` CSV with ``image_name`` ids ``<class>_<inst>_<video>_<frame>``
  (one CNN class score per UW class), no categories.
- trilingual-72-like: English, Spanish (with a byte-order mark) and Hindi
  (Devanagari) GLS files with the same ids, RGB + uint16 millimetre depth PNGs in
  the UW layout, 2-6 views per instance, and an annotation file with the published
  line shapes: ``<colour> <object> <shape>``, two words (``orange ellipsoid``), four
  (``yellow red tomato ellipsoid``) and object first (``carrot orange long-cone``).

The second config file only shortens training (`FAST`); the examples' experiments
(fractions, latent sizes, methods, figures) all run. Then the dataset stage's
inputs: editing a description file, the feature table, the annotation or one
image plans the dataset stage and everything downstream, and undoing the edit
plans nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml
from test_workflow import planned_jobs, snakemake

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "config" / "examples"

# shortens training only: every experiment, fraction and latent size of the examples runs
FAST = {"vae": {"epochs": 3, "n_seeds": 1}, "negatives": {"pvdm": {"epochs": 3}}}

COLOURS_EN = ["red", "green", "yellow", "blue", "white", "black", "brown", "orange", "purple"]
FRAMES_EN = [
    "{c} {o}",
    "a {c} {o}",
    "this is a {c} {o}",
    "a picture of a {c} {o} on a table",
    "this picture looks like a {c} {o}",
    "the {o} is {c}, i think",
    "it is a {o}",
    "{c} coloured {s} {o}",
    "a {s} {c} {o}",
    "a {c} {o}, {s}",
]


def typo(word: str, rng: np.random.Generator) -> str:
    i = int(rng.integers(1, len(word))) if len(word) > 2 else 0
    return word[:i] + word[i + 1 :]


FILLERS_EN = ["small", "shiny", "plastic", "toy", "object", "on the table", "in the picture", "kind of", "nice"]


def seen_colour(rng: np.random.Generator, colour: str, palette) -> str:
    """The instance's colour, or another one (~16% of the real English descriptions)."""
    return str(rng.choice([c for c in palette if c != colour])) if rng.random() < 0.15 else colour


def crowd_text(rng: np.random.Generator, frames: list[str], fillers: list[str], **words: str) -> str:
    """One crowd description: a frame filled with `words`, sometimes a filler word
    after it, sometimes a typo."""
    text = str(rng.choice(frames)).format(**words)
    if rng.random() < 0.4:
        text = f"{text} {rng.choice(fillers)}"
    if rng.random() < 0.1:
        words = text.split()
        k = int(rng.integers(len(words)))
        words[k] = typo(words[k], rng)
        text = " ".join(words)
    return text


def write_gls(path: Path, lines: list[str], bom: bool = False) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + ("\n".join(lines) + "\n").encode("utf-8"))


def write_config(path: Path, config: dict) -> Path:
    path.write_text(yaml.safe_dump(config, allow_unicode=True))
    return path


# --------------------------------------------------------- UW-300-like fixture

# the 51 classes of the UW subset, in the feature columns' order (one CNN score each)
UW_ALL_CLASSES = (
    "apple ball banana bell_pepper binder bowl calculator camera cap cell_phone cereal_box coffee_mug comb "
    "dry_battery flashlight food_bag food_box food_can food_cup food_jar garlic glue_stick greens hand_towel "
    "instant_noodles keyboard kleenex lemon lightbulb lime marker mushroom notebook onion orange peach pear "
    "pitcher plate pliers potato rubber_eraser scissors shampoo soda_can sponge stapler tomato toothbrush "
    "toothpaste water_bottle"
).split()
# the fixture's classes and instance counts: three of them with 3 instances, as five of the 51 are
UW_CLASSES = {
    "apple": 4,
    "banana": 4,
    "binder": 3,
    "camera": 3,
    "coffee_mug": 4,
    "food_box": 4,
    "lemon": 4,
    "mushroom": 3,
}
UW_VIEWS = [(1, 1), (1, 61), (2, 1), (2, 61), (4, 1)]  # 5 images per instance: (video, frame)


def write_uw300(root: Path) -> None:
    """data/uw300/descriptions_en.txt and features.csv under `root`."""
    rng = np.random.default_rng(300)
    lines, rows = [], []
    instances = [(cls, f"{cls}_{k}") for cls, n in UW_CLASSES.items() for k in range(1, n + 1)]
    for i, (cls, inst) in enumerate(instances):
        colour = COLOURS_EN[i % 5]  # five colours, each on 5-6 instances
        # 6-34 descriptions per instance, both ends present
        n = 6 if i == 0 else 34 if i == 1 else int(rng.integers(6, 35))
        for _ in range(n):
            c = seen_colour(rng, colour, COLOURS_EN)
            text = crowd_text(rng, FRAMES_EN, FILLERS_EN, c=c, o=cls.replace("_", " "), s="small")
            lines.append(f"{cls}/{inst},{text}")
        for video, frame in UW_VIEWS:
            logits = rng.normal(0, 1, len(UW_ALL_CLASSES))
            logits[UW_ALL_CLASSES.index(cls)] += 6
            scores = np.exp(logits) / np.exp(logits).sum()
            rows.append([f"{inst}_{video}_{frame}", *scores])
    order = rng.permutation(len(lines))  # the published file is not sorted by instance
    write_gls(root / "data/uw300/descriptions_en.txt", [lines[k] for k in order])
    table = pd.DataFrame(rows, columns=["image_name"] + [f"feature_{k}" for k in range(51)])
    table.to_csv(root / "data/uw300/features.csv", index=False, float_format="%.6f")


# -------------------------------------------------- trilingual-72-like fixture

# class -> colour(s) of each instance and the shape word its annotation line ends with
TRI_CLASSES = {
    "arch": (["yellow", "blue", "green", "red"], "block"),
    "cube": (["red", "blue", "yellow", "green"], "block"),
    "orange": (["orange"] * 4, "ellipsoid"),
    "tomato": (["red", "red", "red", "yellow red"], "ellipsoid"),
    "lemon": (["yellow", "yellow", "green", "yellow"], "ovoid"),
    "carrot": (["orange"] * 4, "long-cone"),
    "corn": (["yellow"] * 4, "long-cone"),
    "eggplant": (["purple"] * 4, "ovoid"),
}
OBJECT_FIRST = {"carrot", "corn", "eggplant"}  # as the published lines for carrot, corn, cabbage, eggplant
# the words people use for a shape in English descriptions
SHAPE_WORDS_EN = {"block": ["block"], "ellipsoid": ["round"], "ovoid": ["oval"], "long-cone": ["long", "cone"]}
BGR = {
    "red": (40, 40, 200),
    "green": (50, 170, 60),
    "yellow": (40, 210, 230),
    "blue": (200, 90, 40),
    "orange": (30, 130, 240),
    "purple": (120, 40, 110),
}

ES_OBJECTS = {  # word, feminine
    "arch": ("arco", False),
    "cube": ("cubo", False),
    "orange": ("naranja", True),
    "tomato": ("tomate", False),
    "lemon": ("limón", False),
    "carrot": ("zanahoria", True),
    "corn": ("maíz", False),
    "eggplant": ("berenjena", True),
}
ES_COLOURS = {  # masculine, feminine
    "red": ("rojo", "roja"),
    "yellow": ("amarillo", "amarilla"),
    "green": ("verde", "verde"),
    "blue": ("azul", "azul"),
    "orange": ("naranja", "naranja"),
    "purple": ("morado", "morada"),
}
ES_FRAMES = ["{a} {o} {c}", "es {a} {o} {c}", "esto es {a} {o} {c}", "una foto de {a} {o} {c}", "{o} de color {c}"]
ES_FILLERS = ["pequeño", "brillante", "de plástico", "sobre la mesa", "en la foto", "juguete", "bonito"]
HI_OBJECTS = {  # Devanagari word, feminine
    "arch": ("मेहराब", True),
    "cube": ("घन", False),
    "orange": ("संतरा", False),
    "tomato": ("टमाटर", False),
    "lemon": ("नींबू", False),
    "carrot": ("गाजर", True),
    "corn": ("भुट्टा", False),
    "eggplant": ("बैंगन", False),
}
HI_COLOURS = {  # masculine, feminine, oblique: adjectives ending in -ā inflect (हरा / हरी / हरे)
    "red": ("लाल", "लाल", "लाल"),
    "yellow": ("पीला", "पीली", "पीले"),
    "green": ("हरा", "हरी", "हरे"),
    "blue": ("नीला", "नीली", "नीले"),
    "orange": ("नारंगी", "नारंगी", "नारंगी"),
    "purple": ("बैंगनी", "बैंगनी", "बैंगनी"),
}
# {c}: the colour agreeing with the object; {r}: with रंग ("colour", masculine oblique before का)
HI_FRAMES = ["यह एक {c} {o} है", "{r} रंग का {o}", "एक {c} {o} की तस्वीर", "यह {o} {c} है", "{c} {o}"]
HI_FILLERS = ["छोटा", "चमकदार", "मेज़ पर", "खिलौना", "प्लास्टिक का", "सुंदर"]


def annotation_line(cls: str, inst: str, colours: str, shape: str) -> str:
    if cls == colours:  # "orange/orange_1,orange ellipsoid": the colour word is the object word
        return f"{cls}/{inst},{cls} {shape}"
    if cls in OBJECT_FIRST:
        return f"{cls}/{inst},{cls} {colours} {shape}"
    return f"{cls}/{inst},{colours} {cls} {shape}"


def draw_view(rng: np.random.Generator, colour: str, shape: str) -> tuple[np.ndarray, np.ndarray]:
    """An RGB crop (BGR for cv2) and its uint16 depth in millimetres: the object
    about 0.75 m away, the table behind it about 1.1 m, a few dropouts (0)."""
    h, w = int(rng.integers(48, 72)), int(rng.integers(48, 72))
    mask = np.zeros((h, w), np.uint8)
    cy, cx = h // 2, w // 2
    if shape == "block":
        cv2.rectangle(mask, (w // 5, h // 4), (4 * w // 5, 3 * h // 4), 255, -1)
    elif shape == "long-cone":
        pts = np.array([[w // 6, cy - h // 8], [w // 6, cy + h // 8], [5 * w // 6, cy]], np.int32)
        cv2.fillPoly(mask, [pts], 255)
    else:
        axes = (w // 3, h // 3) if shape == "ellipsoid" else (w // 3, h // 4)
        cv2.ellipse(mask, (cx, cy), axes, float(rng.uniform(0, 180)), 0, 360, 255, -1)
    obj = mask > 0
    bgr = np.clip(rng.normal(150, 6, (h, w, 3)), 0, 255).astype(np.uint8)
    bgr[obj] = np.clip(np.array(BGR[colour]) + rng.normal(0, 8, (int(obj.sum()), 3)), 0, 255).astype(np.uint8)
    depth = rng.normal(1100, 4, (h, w))
    depth[obj] = 750 + rng.normal(0, 3, int(obj.sum()))
    depth[rng.random((h, w)) < 0.01] = 0
    return bgr, depth.astype(np.uint16)


def write_trilingual72(root: Path) -> None:
    """data/trilingual72/{descriptions_en,es,hi.txt, rgbd/, annotation.txt} under `root`."""
    rng = np.random.default_rng(72)
    base = root / "data/trilingual72"
    lines: dict[str, list[str]] = {"en": [], "es": [], "hi": []}
    annotation, n_image = [], 0
    for cls, (colours, shape) in TRI_CLASSES.items():
        for k, inst_colours in enumerate(colours, start=1):
            inst = f"{cls}_{k}"
            annotation.append(annotation_line(cls, inst, inst_colours, shape))
            colour = inst_colours.split()[-1]
            es_obj, es_fem = ES_OBJECTS[cls]
            hi_obj, hi_fem = HI_OBJECTS[cls]
            # fewer descriptions per instance than published (77-87, 54-101, 63-117), Spanish the fewest
            for _ in range(int(rng.integers(18, 24))):
                c, s = seen_colour(rng, colour, BGR), str(rng.choice(SHAPE_WORDS_EN[shape]))
                lines["en"].append(f"{cls}/{inst},{crowd_text(rng, FRAMES_EN, FILLERS_EN, c=c, o=cls, s=s)}")
            for _ in range(int(rng.integers(13, 27))):
                c = ES_COLOURS[seen_colour(rng, colour, BGR)][es_fem]
                text = crowd_text(rng, ES_FRAMES, ES_FILLERS, a="una" if es_fem else "un", o=es_obj, c=c)
                lines["es"].append(f"{cls}/{inst},{text}")
            for _ in range(int(rng.integers(16, 31))):
                forms = HI_COLOURS[seen_colour(rng, colour, BGR)]
                text = crowd_text(rng, HI_FRAMES, HI_FILLERS, o=hi_obj, c=forms[hi_fem], r=forms[2])
                lines["hi"].append(f"{cls}/{inst},{text}")
            # 2-6 views, about 3 on average here (4.5 in the published set)
            n_views = 6 if n_image == 0 else int(rng.integers(2, 5))
            for v in range(n_views):
                bgr, depth = draw_view(rng, colour, shape)
                folder = base / "rgbd" / cls / inst
                folder.mkdir(parents=True, exist_ok=True)
                assert cv2.imwrite(str(folder / f"{inst}_1_{v + 1}_crop.png"), bgr)
                assert cv2.imwrite(str(folder / f"{inst}_1_{v + 1}_depthcrop.png"), depth)
                n_image += 1
    for lang, text in lines.items():
        write_gls(base / f"descriptions_{lang}.txt", text, bom=lang == "es")
    write_gls(base / "annotation.txt", annotation)


# ------------------------------------------------------------------ the runs


def configfiles(workdir: Path, example: str) -> list[str]:
    """The example over config/config.yaml, as `snakemake --configfile
    config/examples/<example>` run in the repository merges them (in another
    directory the Snakefile's `configfile:` finds no config/config.yaml), then
    the settings that only shorten training."""
    fast = workdir / "fast.yaml"
    if not fast.exists():
        write_config(fast, FAST)
    return ["--configfile", str(REPO / "config" / "config.yaml"), str(EXAMPLES / example), str(fast)]


def run_example(workdir: Path, example: str) -> dict[str, int]:
    """Run the example in `workdir`; the jobs it ran, per rule."""
    return planned_jobs(snakemake(workdir, *configfiles(workdir, example)))


def plan(workdir: Path, example: str, *args: str) -> dict[str, int]:
    return planned_jobs(snakemake(workdir, "-n", *args, *configfiles(workdir, example)))


RUN_JOBS: dict[str, dict[str, int]] = {}  # workdir -> the jobs its run ran, per rule


@pytest.fixture(scope="module")
def uw300(tmp_path_factory) -> Path:
    workdir = tmp_path_factory.mktemp("uw300")
    write_uw300(workdir)
    RUN_JOBS[str(workdir)] = run_example(workdir, "uw300.yaml")
    return workdir


@pytest.fixture(scope="module")
def trilingual72(tmp_path_factory) -> Path:
    workdir = tmp_path_factory.mktemp("trilingual72")
    write_trilingual72(workdir)
    RUN_JOBS[str(workdir)] = run_example(workdir, "trilingual72.yaml")
    return workdir


def read_table(workdir: Path, dataset: str, name: str) -> pd.DataFrame:
    return pd.read_csv(workdir / "results" / dataset / "tables" / f"{name}.csv")


# ------------------------------------------------------------------ UW-300


def test_uw300_small_classes_have_distinct_folds_and_a_warning(uw300):
    folds = pd.read_parquet(uw300 / "results/uw300/dataset/folds.parquet")
    assert len(folds) == sum(UW_CLASSES.values())
    assert sorted(folds["fold"].unique()) == [0, 1, 2, 3]  # every fold has test instances
    per_class = folds.groupby("class")["fold"].nunique()
    assert (per_class == pd.Series(UW_CLASSES).clip(upper=4).sort_index()).all()
    log = (uw300 / "logs/uw300/prepare_dataset.log").read_text()
    assert "WARNING" in log and "binder (3), camera (3), mushroom (3)" in log, log[-2000:]
    images = pd.read_parquet(uw300 / "results/uw300/dataset/images.parquet")
    assert len(images) == 5 * len(folds) and (images.groupby("instance_id").size() == 5).all()
    assert images.loc[images["instance_id"] == "coffee_mug_2", "image_id"].str.fullmatch(r"coffee_mug_2_\d_\d+").all()


def test_uw300_headline_tables_fall_back_to_all_concepts(uw300):
    for experiment in ("uw300_table1", "uw300_low_resource"):
        table = read_table(uw300, "uw300", experiment)
        everything = read_table(uw300, "uw300", f"{experiment}_all_concepts")
        note = (uw300 / f"results/uw300/tables/{experiment}.md").read_text()
        assert "headline table covers all concepts" in note, note
        assert "udm-50" in set(table["method"]) and "lr" in set(table["method"])
        # the same numbers as the _all_concepts table, and not empty
        numbers = [c for c in table.columns if c.endswith("%") or c in ("n_concepts", "mean_f1")]
        assert numbers
        pd.testing.assert_frame_equal(table[numbers], everything[numbers])
        assert table[numbers].notna().any().any()
    table1 = read_table(uw300, "uw300", "uw300_table1").set_index("method")
    assert list(table1.index) == ["predefined", "lr", "udm-12", "udm-50", "udm-100"]
    assert table1.loc["lr", "n_concepts"] >= 5 and 0 <= table1.loc["udm-50", "mean_f1"] <= 1
    assert np.isnan(table1.loc["predefined", "mean_f1"])  # no category table: not available
    assert "not available" in str(table1.loc["predefined", "notes"])


def test_uw300_object_words_are_easy_on_class_scores(uw300):
    """The public features are class scores: object words are learnt well by lr."""
    scores = pd.read_parquet(uw300 / "results/uw300/metrics/scores.parquet")
    lr = scores[(scores["method"] == "lr") & (scores["fraction"] == 1.0) & (scores["negatives"] == "pvdm")]
    per_concept = lr.groupby("concept")["f1"].mean()
    objects = per_concept.reindex(["apple", "banana", "lemon", "coffee", "mug"]).dropna()
    assert len(objects) >= 3 and objects.mean() > 0.8, per_concept.round(2).to_dict()


# ------------------------------------------------------------ trilingual 72


def test_trilingual72_annotation_as_published(trilingual72):
    gt = pd.read_parquet(trilingual72 / "results/trilingual72/dataset/ground_truth.parquet")
    gt = gt.set_index("instance_id")[["colour", "object", "shape"]]
    assert len(gt) == 32
    assert gt.loc["orange_1"].tolist() == ["orange", "orange", "ellipsoid"]
    assert gt.loc["tomato_4"].tolist() == ["yellow red", "tomato", "ellipsoid"]
    assert gt.loc["carrot_1"].tolist() == ["orange", "carrot", "long-cone"]
    assert gt.loc["arch_1"].tolist() == ["yellow", "arch", "block"]
    log = (trilingual72 / "logs/trilingual72/prepare_dataset.log").read_text()
    assert "do not name the class" not in log  # every published line names its class
    # "orange" is the colour of 8 instances (oranges, carrots) and the object of 4
    assert "category conflicts en (words annotated in several categories): orange" in log, log
    categories = pd.read_parquet(trilingual72 / "results/trilingual72/dataset/concept_categories.parquet")
    assert categories.set_index("token").loc["orange", "category"] == "colour"
    images = pd.read_parquet(trilingual72 / "results/trilingual72/dataset/images.parquet")
    assert images.groupby("instance_id").size().between(2, 6).all()
    descriptions = pd.read_parquet(trilingual72 / "results/trilingual72/dataset/descriptions.parquet")
    assert sorted(descriptions["language"].unique()) == ["en", "es", "hi"]
    assert not descriptions["text"].str.startswith("\ufeff").any()  # the BOM is not text
    assert descriptions.groupby("language")["instance_id"].nunique().eq(32).all()


def test_trilingual72_predefined_covers_the_annotated_concepts(trilingual72):
    scores = pd.read_parquet(trilingual72 / "results/trilingual72/metrics/scores.parquet")
    en = scores[(scores["language"] == "en") & (scores["method"] == "predefined")]
    categories = en.drop_duplicates("concept").set_index("concept")["category"]
    # the hyphenated shape of the annotation gives its parts the shape category
    assert categories["long"] == categories["cone"] == categories["block"] == "shape"
    assert categories["yellow"] == categories["orange"] == categories["purple"] == "colour"
    assert categories["tomato"] == categories["carrot"] == "object"
    table = read_table(trilingual72, "trilingual72", "tri_table1").set_index("method")
    assert list(table.index) == ["predefined", "lr", "udm-12", "udm-50", "udm-100"]
    assert table.loc["predefined", "n_concepts"] == table.loc["lr", "n_concepts"] >= 12
    assert (table["notes"] == "concepts with a category only").all()
    assert table["mean_f1"].between(0, 1).all()
    per_category = read_table(trilingual72, "trilingual72", "tri_table1_per_category").set_index("method")
    assert (per_category[["colour_n", "shape_n", "object_n"]] >= 2).all().all()


def test_trilingual72_multilingual_tables_cover_spanish_and_hindi(trilingual72):
    scores = pd.read_parquet(trilingual72 / "results/trilingual72/metrics/scores.parquet")
    hindi = set(scores.loc[scores["language"] == "hi", "concept"])
    assert {"लाल", "पीला", "पीले"} <= hindi, sorted(hindi)  # Devanagari, vowel signs kept, inflected forms apart
    assert {"rojo", "amarillo", "morada"} <= set(scores.loc[scores["language"] == "es", "concept"])
    table = read_table(trilingual72, "trilingual72", "tri_multilingual")
    note = (trilingual72 / "results/trilingual72/tables/tri_multilingual.md").read_text()
    assert "headline table covers all concepts" in note  # Spanish and Hindi have no categories here
    pcts = ["10%", "20%", "30%", "40%", "50%", "60%", "70%"]
    assert set(table["language"]) == {"es", "hi"} and set(pcts) <= set(table.columns)
    assert table[pcts].notna().all().all() and (table["n_concepts_min"] >= 3).all()
    figure = trilingual72 / "results/trilingual72/figures/tri_multilingual_low_resource_curves.png"
    assert figure.exists() and (trilingual72 / "results/trilingual72/dataset/contact_sheet.png").exists()


# -------------------------------------- every user data file is a dataset input


def restorer(*paths: Path):
    """Undo for edits of `paths`: their bytes and times back, new files removed."""
    saved = {p: (p.read_bytes(), p.stat()) if p.exists() else None for p in paths}

    def undo() -> None:
        for path, kept in saved.items():
            if kept is None:
                path.unlink(missing_ok=True)
            else:
                path.write_bytes(kept[0])
                os.utime(path, ns=(kept[1].st_atime_ns, kept[1].st_mtime_ns))

    return undo


# what an edit of a user's file reruns: the dataset stage and everything downstream
# of it (a description or annotation file); that and the feature extraction (an
# image's or the feature table's bytes); nothing (a touch: files count by content)
DATASET, VISUAL, NOTHING = "dataset", "visual", "nothing"


def check_each_edit_plans_everything(workdir: Path, example: str, edits: dict) -> None:
    """After a finished run: each edit (name -> (paths, edit, what it reruns))
    alone makes the dry run plan the dataset stage and every job downstream of it:
    what `--forcerun prepare_dataset` plans where the edit leaves what the VAEs
    read alone (a text file whose classes come from the image folders), and with
    the VAEs (`--forcerun prepare_dataset record_instance_inputs`) where it
    changes it (the images, the feature table, a text that states the classes);
    with the feature extraction too for a visual input, or nothing for a touch.
    With every edit undone, the unchanged rerun plans nothing (so the state each
    edit started from was the finished run's)."""
    text_only = plan(workdir, example, "--forcerun", "prepare_dataset")
    full = plan(workdir, example, "--forcerun", "prepare_dataset", "record_instance_inputs")
    ran = RUN_JOBS[str(workdir)]
    assert full["prepare_dataset"] == 1 and full["make_tables"] == ran["make_tables"] == 2
    assert full["plot_figure"] == ran["plot_figure"] and full["train_classifiers"] == ran["train_classifiers"]
    assert full["pretrain_vae"] == ran["pretrain_vae"] and "pretrain_vae" not in text_only
    assert not {"extract_features", "merge_features"} & set(full)  # the features read the tables' content only
    for name, (paths, edit, reruns) in edits.items():
        undo = restorer(*paths)
        try:
            edit(*paths)
            planned = plan(workdir, example)
            if reruns == NOTHING:
                assert planned == {}, name
                continue
            if reruns == VISUAL:
                assert planned.pop("record_visual_inputs") == 1, name
                assert planned.pop("extract_features") == ran["extract_features"], name
                assert planned.pop("merge_features") == ran["merge_features"], name
                assert planned == full, name
            elif "record_instance_inputs" in planned:  # no {class} folder: the text states the classes
                assert planned == full, name
            else:
                assert planned == text_only, name
        finally:
            undo()
    assert plan(workdir, example) == {}


def append_line(line: str):
    def edit(path: Path) -> None:
        path.write_bytes(path.read_bytes() + f"{line}\n".encode())

    return edit


def change_one_feature(path: Path) -> None:
    table = pd.read_csv(path)
    table.loc[3, "feature_7"] += 0.01
    table.to_csv(path, index=False, float_format="%.6f")


def change_one_pixel(path: Path) -> None:
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    img[0, 0] = 255 - img[0, 0]
    assert cv2.imwrite(str(path), img)


def add_view(rgb: Path, depth: Path) -> None:
    """A new view of lemon_2 (a copy of its first one)."""
    view = rgb.parent / "lemon_2_1_1"
    rgb.write_bytes(Path(f"{view}_crop.png").read_bytes())
    depth.write_bytes(Path(f"{view}_depthcrop.png").read_bytes())


def test_uw300_description_file_and_feature_table_are_dataset_inputs(uw300):
    data = uw300 / "data/uw300"
    edits = {
        "description file": ([data / "descriptions_en.txt"], append_line("apple/apple_1,a shiny apple"), DATASET),
        "feature table": ([data / "features.csv"], change_one_feature, VISUAL),
    }
    check_each_edit_plans_everything(uw300, "uw300.yaml", edits)


def test_trilingual72_images_descriptions_and_annotation_are_dataset_inputs(trilingual72):
    data = trilingual72 / "data/trilingual72"
    lemon = data / "rgbd/lemon/lemon_2"
    edits = {
        "one image rewritten": ([lemon / "lemon_2_1_1_crop.png"], change_one_pixel, VISUAL),
        "one depth image touched": ([lemon / "lemon_2_1_1_depthcrop.png"], lambda p: os.utime(p), NOTHING),
        "one view added": ([lemon / "lemon_2_1_9_crop.png", lemon / "lemon_2_1_9_depthcrop.png"], add_view, VISUAL),
        "annotation file": ([data / "annotation.txt"], append_line(""), DATASET),
    }
    check_each_edit_plans_everything(trilingual72, "trilingual72.yaml", edits)
