"""Ingestion of file-based datasets: formats, layouts, and one error per bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import SCHEMAS, read_table, write_table
from udm.core.errors import InputError
from udm.data.ingest.assemble import ingest_dataset
from udm.data.ingest.ids import InstanceIndex

INSTANCES = {"apple_1": "apple", "apple_2": "apple", "coffee_mug_1": "coffee_mug", "coffee_mug_2": "coffee_mug"}


# ----------------------------------------------------------------- fixtures


def write_png(path: Path, depth: bool = False, value: int = 100) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    # depth with relief (a real object's varies by centimetres; a flat map is a warning)
    relief = (1000 + value + 10 * np.arange(30).reshape(6, 5)).astype(np.uint16)
    img = relief if depth else np.full((6, 5, 3), value, np.uint8)
    assert cv2.imwrite(str(path), img)


def image_ids(instance: str, n_views: int = 2) -> list[str]:
    return [f"{instance}_1_{f}" for f in range(1, n_views + 1)]


def uw_tree(root: Path, instances=INSTANCES, n_views: int = 2, depth: bool = True) -> None:
    """The UW RGB-D layout: <class>/<instance>/<image>_crop.png (+ _depthcrop.png)."""
    for inst, cls in instances.items():
        for image in image_ids(inst, n_views):
            write_png(root / cls / inst / f"{image}_crop.png")
            if depth:
                write_png(root / cls / inst / f"{image}_depthcrop.png", depth=True)


def parallel_tree(root: Path, instances=INSTANCES, n_views: int = 2) -> None:
    for inst, cls in instances.items():
        for image in image_ids(inst, n_views):
            write_png(root / "rgb" / cls / inst / f"{image}.png")
            write_png(root / "depth" / cls / inst / f"{image}.png", depth=True)


def write_bytes(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def gls_lines(instances=INSTANCES, per_instance: int = 2) -> list[str]:
    lines = []
    for inst, cls in instances.items():
        for k in range(per_instance):
            lines.append(f"{cls}/{inst},this is a red {cls}, shiny {k}")
    return lines


def write_gls(path: Path, lines: list[str], bom: bool = False) -> Path:
    data = ("\n".join(lines) + "\n").encode("utf-8")
    return write_bytes(path, (b"\xef\xbb\xbf" if bom else b"") + data)


def uw_spec(**extra) -> dict:
    spec = {
        "source": "files",
        "descriptions": {"en": {"path": "en.txt", "format": "gls"}},
        "images": {
            "root": "rgbd",
            "rgb_pattern": "{class}/{instance}/{image}_crop.png",
            "depth_pattern": "{class}/{instance}/{image}_depthcrop.png",
        },
    }
    spec.update(extra)
    return spec


def feature_csv(path: Path, instances=INSTANCES, n_views: int = 2, n_feat: int = 3, edit=None) -> Path:
    rows = []
    for i, inst in enumerate(instances):
        for v, image in enumerate(image_ids(inst, n_views)):
            rows.append([image] + [str(i + v / 10 + j) for j in range(n_feat)])
    if edit:
        edit(rows)
    head = "image_name," + ",".join(f"feature_{j}" for j in range(n_feat))
    text = head + "\n" + "\n".join(",".join(r) for r in rows) + "\n"
    return write_bytes(path, text.encode())


def features_spec(**extra) -> dict:
    spec = {
        "source": "files",
        "descriptions": {"en": {"path": "en.txt", "format": "gls"}},
        "features": {
            "path": "features.csv",
            "id_column": "image_name",
            "instance_regex": r"^(?P<instance>.+)_\d+_\d+$",
            "groups": {"object": r"^feature_\d+$"},
        },
    }
    spec.update(extra)
    return spec


def expect_error(tmp_path: Path, spec: dict, where: str, *words: str, languages=("en",)) -> str:
    """Ingest must fail with one InputError whose message starts at `where` and has `words`."""
    with pytest.raises(InputError) as info:
        ingest_dataset(spec, list(languages), base_dir=tmp_path)
    msg = str(info.value)
    assert msg.startswith(where), msg
    for w in words:
        assert w in msg, msg
    return msg


# ------------------------------------------------------------ good inputs


def test_uw_layout_with_gls_descriptions(tmp_path):
    uw_tree(tmp_path / "rgbd", n_views=3)
    write_png(tmp_path / "rgbd" / "apple" / "apple_1" / "._apple_1_1_9_crop.png")  # hidden: ignored
    lines = gls_lines()
    lines[0] = "apple/apple_1_1_2,a picture of an apple, red, round"  # names one image
    lines.insert(2, "")  # blank line
    lines.insert(3, "apple/apple_2,   ")  # empty text: skipped and counted
    write_gls(tmp_path / "en.txt", lines, bom=True)
    out = ingest_dataset(uw_spec(), ["en"], base_dir=tmp_path)

    assert out["instances"].to_dict("list") == {
        "instance_id": sorted(INSTANCES),
        "class": [INSTANCES[i] for i in sorted(INSTANCES)],
    }
    img = out["images"]
    assert list(img.columns) == list(SCHEMAS["images"][0])
    assert len(img) == 12 and img["view"].tolist() == [0, 1, 2] * 4
    assert all(Path(p).is_file() for p in img["rgb_path"]) and all(Path(p).is_file() for p in img["depth_path"])
    assert img["depth_path"].str.endswith("_depthcrop.png").all()
    d = out["descriptions"]
    assert list(d.columns) == list(SCHEMAS["descriptions"][0])
    first = d[d["instance_id"] == "apple_1"].sort_values("description_id")
    assert first["description_id"].tolist() == ["en-apple_1-0000", "en-apple_1-0001"]
    assert first["text"].iloc[0] == "a picture of an apple, red, round"  # split at the first comma only
    assert d["annotator"].isna().all() and d["description_id"].is_unique
    assert len(d) == 8
    assert out["summary"]["descriptions"]["en"] == {
        "n": 8,
        "blank_lines": 1,
        "skipped_empty": 1,
        "nul_bytes": 0,
        "duplicates": 0,
    }
    assert out["ground_truth"].empty and out["concept_categories"].empty
    assert "feature_table" not in out
    for name in ("instances", "images", "descriptions", "ground_truth", "concept_categories"):
        write_table(out[name], tmp_path / f"{name}.parquet", name)
        assert len(read_table(tmp_path / f"{name}.parquet", name)) == len(out[name])


def test_parallel_tree_layout_and_devanagari(tmp_path):
    parallel_tree(tmp_path / "data")
    lines = [f"{c}/{i},यह एक हरा सेब है, {i}\r" for i, c in INSTANCES.items()]  # CRLF line ends
    write_gls(tmp_path / "hi.txt", lines)
    spec = {
        "descriptions": {"hi": {"path": "hi.txt"}},
        "images": {
            "root": "data",
            "rgb_pattern": "rgb/{class}/{instance}/{image}.png",
            "depth_pattern": "depth/{class}/{instance}/{image}.png",
        },
    }
    out = ingest_dataset(spec, ["hi"], base_dir=tmp_path)
    assert len(out["images"]) == 8
    assert out["images"]["depth_path"].str.contains("/depth/").all()
    assert out["descriptions"]["text"].iloc[0] == "यह एक हरा सेब है, apple_1"
    assert out["descriptions"]["description_id"].str.startswith("hi-").all()


def test_images_without_depth_or_class_folder(tmp_path):
    for inst in INSTANCES:
        for image in image_ids(inst):
            write_png(tmp_path / "flat" / f"{image}.png")
    write_gls(tmp_path / "en.txt", gls_lines())
    spec = uw_spec(images={"root": "flat", "rgb_pattern": "{image}.png", "verify": "exists"})
    out = ingest_dataset(spec, ["en"], base_dir=tmp_path)
    assert out["images"]["depth_path"].isna().all()
    assert dict(zip(out["instances"]["instance_id"], out["instances"]["class"])) == INSTANCES  # from the ids


def test_feature_table_only_csv(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())
    rows = "image_name,col_a,feature_0,col_b,feature_1\n" + "".join(
        f"{img},{i}.5,{i},{i}.25,-{i}\n" for i, inst in enumerate(INSTANCES) for img in image_ids(inst)
    )
    write_bytes(tmp_path / "features.csv", rows.encode())
    spec = features_spec()
    spec["features"]["groups"] = {"object": r"^feature_\d+$", "colour": r"^col_"}
    out = ingest_dataset(spec, ["en"], base_dir=tmp_path)
    ft = out["feature_table"]
    assert list(ft.columns) == ["image_id", "instance_id", "object__0", "object__1", "colour__0", "colour__1"]
    assert out["feature_groups"] == {"object": 2, "colour": 2}
    assert (ft.dtypes.iloc[2:] == np.float32).all()
    row = ft[ft["image_id"] == "apple_2_1_1"].iloc[0]
    assert (row["object__0"], row["object__1"], row["colour__0"], row["colour__1"]) == (1.0, -1.0, 1.5, 1.25)
    assert out["images"]["rgb_path"].isna().all() and out["images"]["depth_path"].isna().all()
    assert out["images"]["view"].tolist() == [0, 1] * 4
    assert dict(zip(out["instances"]["instance_id"], out["instances"]["class"])) == INSTANCES
    write_table(ft, tmp_path / "ft.parquet", "feature_table")


def test_parquet_feature_table_with_images(tmp_path):
    uw_tree(tmp_path / "rgbd", n_views=3)  # one frame more on disk than in the table
    write_gls(tmp_path / "en.txt", gls_lines())
    ids = [img for inst in INSTANCES for img in image_ids(inst, 2)]
    pd.DataFrame({"id": ids, "f_0": np.arange(8.0), "f_1": np.ones(8)}).to_parquet(tmp_path / "f.parquet")
    spec = uw_spec(features={"path": "f.parquet", "id_column": "id", "groups": {"shape": "^f_"}})
    out = ingest_dataset(spec, ["en"], base_dir=tmp_path)
    assert sorted(out["images"]["image_id"]) == sorted(ids)
    assert out["summary"]["unused_image_files"] == 4
    assert out["feature_table"]["shape__0"].tolist() == sorted(range(8), key=lambda i: ids[i])


def test_table_descriptions_with_quoting(tmp_path):
    uw_tree(tmp_path / "rgbd")
    write_gls(tmp_path / "en.txt", gls_lines())
    csv_text = (
        "item_id,description,extra\n"
        + "".join(f'{c}/{i},"una {c}, roja ""brillante""",x\n' for i, c in INSTANCES.items())
        + 'apple_1,"dos\nlíneas",y\n'
    )
    write_bytes(tmp_path / "es.csv", csv_text.encode())
    tsv_text = "id\ttext\n" + "".join(f'{i}\t"a\tb {i}"\n' for i in INSTANCES)
    write_bytes(tmp_path / "hi.tsv", tsv_text.encode())
    spec = uw_spec()
    spec["descriptions"]["es"] = {
        "path": "es.csv",
        "format": "table",
        "id_column": "item_id",
        "text_column": "description",
        "delimiter": ",",
    }
    spec["descriptions"]["hi"] = {"path": "hi.tsv", "format": "table"}
    out = ingest_dataset(spec, ["en", "es", "hi"], base_dir=tmp_path)
    d = out["descriptions"]
    es = d[d["language"] == "es"].set_index("description_id")["text"]
    assert es["es-apple_1-0000"] == 'una apple, roja "brillante"'
    assert es["es-apple_1-0001"] == "dos\nlíneas"
    assert d[d["language"] == "hi"]["text"].str.contains("\t").all()
    assert d["description_id"].is_unique


def test_categories_table_and_annotation(tmp_path):
    uw_tree(tmp_path / "rgbd")
    for lang in ("en", "es"):
        write_gls(tmp_path / f"{lang}.txt", gls_lines())
    write_bytes(tmp_path / "cats.csv", b"token,category\nRed,colour\nround,shape\napple,object\ngreen,color\n")
    ann = [
        "apple/apple_1,red apple round",
        "apple/apple_2,orange apple round",
        "coffee_mug/coffee_mug_1,orange orange cylindrical",
        "coffee_mug/coffee_mug_2,white mug cylindrical",
    ]
    write_gls(tmp_path / "ann_es.txt", ann)
    spec = uw_spec()
    spec["descriptions"]["es"] = {"path": "es.txt"}
    spec["categories"] = {
        "en": {"path": "cats.csv", "format": "table"},
        "es": {"path": "ann_es.txt", "format": "annotation"},
    }
    out = ingest_dataset(spec, ["en", "es"], base_dir=tmp_path)
    cats = out["concept_categories"]
    en = dict(zip(cats[cats.language == "en"]["token"], cats[cats.language == "en"]["category"]))
    assert en == {"red": "colour", "round": "shape", "apple": "object", "green": "colour"}
    es = dict(zip(cats[cats.language == "es"]["token"], cats[cats.language == "es"]["category"]))
    assert es["orange"] == "colour"  # 2 instances as colour, 1 as object
    assert es["cylindrical"] == "shape" and es["mug"] == "object"
    assert out["summary"]["category_conflicts"] == {"es": ["orange"]}
    gt = out["ground_truth"]
    assert list(gt.columns) == list(SCHEMAS["ground_truth"][0])
    assert gt.set_index("instance_id").loc["coffee_mug_1"].tolist() == ["es", "orange", "orange", "cylindrical"]


def test_class_regex_for_bare_ids_and_crlf(tmp_path):
    """Feature table + table descriptions with bare instance ids: classes from class_regex."""
    feature_csv(tmp_path / "features.csv")
    text = "id,text\r\n" + "".join(f"{i},a thing {i}\r\n" for i in INSTANCES)
    write_bytes(tmp_path / "en.csv", text.encode())
    spec = features_spec(descriptions={"en": {"path": "en.csv", "format": "table"}})
    # names the file whose ids lack the class, and what would give one
    expect_error(
        tmp_path, spec, f"{tmp_path / 'en.csv'}:", "no class known for 4 instance(s)", "'<class>/'", "class_regex"
    )
    spec["class_regex"] = r"^(?P<class>.+)_\d+$"
    out = ingest_dataset(spec, ["en"], base_dir=tmp_path)
    assert dict(zip(out["instances"]["instance_id"], out["instances"]["class"])) == INSTANCES
    assert not out["descriptions"]["text"].str.contains("\r").any()


def test_instance_index_without_instance_list():
    index = InstanceIndex(None)
    assert index.resolve("apple_1_2_3") == "apple_1" and index.resolve("apple_1") == "apple_1"
    known = InstanceIndex(frozenset({"apple_1"}), {"apple_1_2_3": "apple_1"})
    assert known.resolve("apple_1_2_3") == "apple_1" and known.resolve("apple_1_9_9") is None


# ------------------------------------------------------------- bad inputs


@pytest.fixture
def uw(tmp_path):
    """A valid UW-layout dataset; tests break one thing each."""
    uw_tree(tmp_path / "rgbd")
    write_gls(tmp_path / "en.txt", gls_lines())
    return tmp_path


def test_gls_line_without_comma(uw):
    lines = gls_lines()
    lines[3] = "apple/apple_2 no comma here"
    path = write_gls(uw / "en.txt", lines)
    expect_error(uw, uw_spec(), f"{path}:4:", "no comma")


def test_gls_id_not_class_slash_instance(uw):
    lines = gls_lines()
    lines[1] = "apple_1,an apple"
    path = write_gls(uw / "en.txt", lines)
    expect_error(uw, uw_spec(), f"{path}:2:", "<class>/<instance_id>")


def test_gls_id_naming_no_known_instance(uw):
    lines = gls_lines() + ["apple/apple_9,an apple", "pear/pear_1,a pear", "apple/apple_1_7_7,x"]
    path = write_gls(uw / "en.txt", lines)
    expect_error(uw, uw_spec(), f"{path}:9:", "'apple_9'", "3 line(s)", "apple_1_7_7")


def test_invalid_utf8_names_line(uw):
    data = ("\n".join(gls_lines()[:4]) + "\n").encode() + b"apple/apple_1,caf\xe9 latte\n"
    path = write_bytes(uw / "en.txt", data)
    expect_error(uw, uw_spec(), f"{path}:5:", "invalid UTF-8")


def test_missing_depth_file(uw):
    victim = uw / "rgbd" / "apple" / "apple_2" / "apple_2_1_2_depthcrop.png"
    victim.unlink()
    expect_error(uw, uw_spec(), f"{victim}:", "depth file", "1 of 8")


def test_depth_file_without_rgb(uw):
    (uw / "rgbd" / "apple" / "apple_2" / "apple_2_1_2_crop.png").unlink()
    expect_error(uw, uw_spec(), f"{uw / 'rgbd'}:", "no RGB file", "apple_2_1_2")


def test_unreadable_png(uw):
    victim = uw / "rgbd" / "coffee_mug" / "coffee_mug_1" / "coffee_mug_1_1_1_crop.png"
    victim.write_bytes(victim.read_bytes()[:20])  # truncated
    expect_error(uw, uw_spec(), f"{victim}:", "cannot be read")
    spec = uw_spec()
    spec["images"]["verify"] = "exists"  # the cheap mode does not decode
    assert len(ingest_dataset(spec, ["en"], base_dir=uw)["images"]) == 8


def test_instance_with_images_but_no_descriptions(uw):
    path = write_gls(uw / "en.txt", [line for line in gls_lines() if "coffee_mug" not in line])
    expect_error(uw, uw_spec(), f"{path}:", "2 instance(s)", "coffee_mug_1, coffee_mug_2")


def test_class_conflict_between_folder_and_description(uw):
    lines = gls_lines()
    lines[5] = "banana/coffee_mug_1,a mug"
    path = write_gls(uw / "en.txt", lines)
    expect_error(uw, uw_spec(), f"{path}:6:", "'banana'", "'coffee_mug'")


def test_language_without_description_file(uw):
    expect_error(uw, uw_spec(), "<config>:", "'es'", languages=("en", "es"))


def test_config_keys_of_the_schema_are_accepted(uw):
    spec = uw_spec(languages=["en"])
    spec["descriptions"]["en"]["encoding"] = "utf-8"
    assert len(ingest_dataset(spec, ["en"], base_dir=uw)["instances"]) == 4
    spec["descriptions"]["en"]["encoding"] = "latin-1"
    expect_error(uw, spec, "<config>:", "only UTF-8")


def test_unknown_spec_key(uw):
    spec = uw_spec()
    spec["images"]["rgb_patern"] = "x"
    expect_error(uw, spec, "<config>:", "'rgb_patern'")


def test_table_missing_text_column(uw):
    path = write_bytes(uw / "es.csv", b"item_id,text\napple/apple_1,hola\n")
    spec = uw_spec(
        descriptions={"en": {"path": "es.csv", "format": "table", "id_column": "item_id", "text_column": "description"}}
    )
    expect_error(uw, spec, f"{path}:1:", "'description'")


def test_table_ragged_row(uw):
    path = write_bytes(uw / "es.csv", b"id,text\napple/apple_1,hola\napple/apple_2,a,b\n")
    spec = uw_spec(descriptions={"en": {"path": "es.csv", "format": "table"}})
    expect_error(uw, spec, f"{path}:3:", "3 fields")


@pytest.mark.parametrize(
    ("cell", "words"),
    [
        ("nan", ["missing value"]),
        ("", ["missing value"]),
        ("inf", ["infinite"]),
        ("-Infinity", ["infinite"]),
        ("abc", ["non-numeric", "'abc'"]),
        ("1e39", ["float32"]),
    ],
)
def test_feature_csv_bad_cell(tmp_path, cell, words):
    write_gls(tmp_path / "en.txt", gls_lines())

    def edit(rows):
        rows[4][2] = cell  # data row 5 -> line 6, column feature_1

    path = feature_csv(tmp_path / "features.csv", edit=edit)
    expect_error(tmp_path, features_spec(), f"{path}:6:", "'feature_1'", *words)


def test_feature_csv_duplicate_ids(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())

    def edit(rows):
        rows[6][0] = rows[1][0]

    path = feature_csv(tmp_path / "features.csv", edit=edit)
    expect_error(tmp_path, features_spec(), f"{path}:3:", "apple_1_1_2", "lines 3, 8")


def test_feature_id_not_matching_instance_regex(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())

    def edit(rows):
        rows[2][0] = "apple_2-1-1"

    path = feature_csv(tmp_path / "features.csv", edit=edit)
    expect_error(tmp_path, features_spec(), f"{path}:4:", "'apple_2-1-1'", "instance_regex")


def test_feature_parquet_nan_names_row(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())
    ids = [img for inst in INSTANCES for img in image_ids(inst)]
    values = np.ones(8)
    values[2] = np.nan
    path = tmp_path / "f.parquet"
    pd.DataFrame({"id": ids, "feature_0": values}).to_parquet(path)
    spec = features_spec(features={"path": "f.parquet", "id_column": "id", "groups": {"object": "feature"}})
    expect_error(tmp_path, spec, f"{path}:row 3:", "'feature_0'", "missing value")


def test_feature_column_in_no_group_or_two(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())
    path = feature_csv(tmp_path / "features.csv")
    spec = features_spec()
    spec["features"]["groups"] = {"object": r"^feature_[01]$"}
    expect_error(tmp_path, spec, f"{path}:1:", "'feature_2'", "no feature group")
    spec["features"]["groups"] = {"object": r"^feature_", "shape": r"_2$"}
    expect_error(tmp_path, spec, f"{path}:1:", "'feature_2'", "several feature groups")


def test_feature_ids_without_image_files(uw):
    path = feature_csv(uw / "features.csv", n_views=3)
    spec = uw_spec(features=features_spec()["features"])
    expect_error(uw, spec, f"{path}:", "4 image id(s)", "apple_1_1_3")


def test_category_table_bad_category(uw):
    path = write_bytes(uw / "cats.tsv", b"token\tcategory\nred\tcolour\nbig\tsize\n")
    spec = uw_spec(categories={"en": {"path": "cats.tsv"}})
    expect_error(uw, spec, f"{path}:3:", "'size'")


def test_annotation_bad_line(uw):
    path = write_gls(uw / "ann.txt", ["apple/apple_1,red apple round", "apple/apple_2,apple"])
    spec = uw_spec(categories={"en": {"path": "ann.txt", "format": "annotation"}})
    expect_error(uw, spec, f"{path}:2:", "at least two words")
    path = write_gls(uw / "ann.txt", ["apple/apple_7,red apple round"])
    expect_error(uw, spec, f"{path}:1:", "'apple_7'")


# ------------------------------------------------ the example configs work


def load_example(name: str) -> dict:
    yaml = pytest.importorskip("yaml")
    path = Path(__file__).resolve().parents[1] / "config" / "examples" / f"{name}.yaml"
    return yaml.safe_load(path.read_text())["datasets"][name]


def test_example_uw300_config(tmp_path):
    spec = load_example("uw300")
    write_gls(tmp_path / spec["descriptions"]["en"]["path"], gls_lines())
    feature_csv(tmp_path / spec["features"]["path"], n_views=5)
    out = ingest_dataset(spec, spec["languages"], base_dir=tmp_path)
    assert len(out["images"]) == 20 and out["feature_groups"] == {"object": 3}


def test_example_trilingual72_config(tmp_path):
    spec = load_example("trilingual72")
    uw_tree(tmp_path / spec["images"]["root"])
    for lang, entry in spec["descriptions"].items():
        write_gls(tmp_path / entry["path"], gls_lines(), bom=lang == "es")
    ann = [f"{c}/{i},red {c} round" for i, c in INSTANCES.items()]
    write_gls(tmp_path / spec["categories"]["en"]["path"], ann)
    out = ingest_dataset(spec, spec["languages"], base_dir=tmp_path)
    assert sorted(out["descriptions"]["language"].unique()) == ["en", "es", "hi"]
    assert len(out["ground_truth"]) == 4 and set(out["concept_categories"]["category"]) == {"colour", "object", "shape"}


def test_annotation_lines_as_published(uw, caplog):
    """The 72-object set's annotation file: 2-4 words, the shape last, the class
    name the object word wherever it stands, every other word a colour, and the
    object word also the colour when nothing else is left."""
    lines = [
        "apple/apple_1,orange ellipsoid",  # no class name: fallback, logged
        "apple/apple_2,yellow red apple ellipsoid",  # two colours
        "coffee_mug/coffee_mug_1,coffee_mug white long-cone",  # object first
        "coffee_mug/coffee_mug_2,coffee_mug block",  # two words: the object is the colour too
    ]
    write_gls(uw / "ann.txt", lines)
    spec = uw_spec(categories={"en": {"path": "ann.txt", "format": "annotation"}})
    with caplog.at_level("WARNING"):
        out = ingest_dataset(spec, ["en"], base_dir=uw)
    gt = out["ground_truth"].set_index("instance_id")[["colour", "object", "shape"]]
    assert gt.loc["apple_1"].tolist() == ["orange", "orange", "ellipsoid"]
    assert gt.loc["apple_2"].tolist() == ["yellow red", "apple", "ellipsoid"]
    assert gt.loc["coffee_mug_1"].tolist() == ["white", "coffee_mug", "long-cone"]
    assert gt.loc["coffee_mug_2"].tolist() == ["coffee_mug", "coffee_mug", "block"]
    assert any("do not name the class 'apple'" in r.getMessage() for r in caplog.records)
    cats = dict(zip(out["concept_categories"]["token"], out["concept_categories"]["category"]))
    assert cats["yellow"] == cats["red"] == cats["white"] == "colour"
    assert cats["long-cone"] == cats["ellipsoid"] == "shape" and cats["apple"] == "object"
    # "orange" is a colour once and an object once: the tie goes to colour (CATEGORIES order);
    # "coffee_mug" is an object twice and a colour once
    assert cats["orange"] == "colour" and cats["coffee_mug"] == "object"


# ------------------------------------- silent wrong results become errors


@pytest.mark.parametrize("verify", ["decode", "exists"])
def test_8bit_depth_png_is_an_error_not_millimetres(uw, verify):
    victim = uw / "rgbd" / "apple" / "apple_2" / "apple_2_1_1_depthcrop.png"
    assert cv2.imwrite(str(victim), np.full((6, 5), 200, np.uint8))
    spec = uw_spec()
    spec["images"]["verify"] = verify
    expect_error(uw, spec, f"{victim}:", "8-bit", "16-bit", "millimetres")


@pytest.mark.parametrize("verify", ["decode", "exists"])
def test_3_channel_depth_png_is_caught_at_ingestion(uw, verify):
    victim = uw / "rgbd" / "apple" / "apple_1" / "apple_1_1_2_depthcrop.png"
    assert cv2.imwrite(str(victim), np.full((6, 5, 3), 100, np.uint8))
    spec = uw_spec()
    spec["images"]["verify"] = verify
    expect_error(uw, spec, f"{victim}:", "3 channels")


@pytest.mark.parametrize("verify", ["decode", "exists"])
def test_depth_of_another_size_than_its_rgb_view_is_an_error(uw, verify):
    victim = uw / "rgbd" / "coffee_mug" / "coffee_mug_2" / "coffee_mug_2_1_1_depthcrop.png"
    assert cv2.imwrite(str(victim), np.full((12, 10), 1000, np.uint16))
    spec = uw_spec()
    spec["images"]["verify"] = verify
    expect_error(uw, spec, f"{victim}:", "10x12 pixels", "5x6", "coffee_mug_2_1_1_crop.png", "same size")


def test_duplicate_column_headers_in_a_feature_csv(tmp_path):
    """pandas would silently rename the second 'feature_1' to 'feature_1.1'."""
    write_gls(tmp_path / "en.txt", gls_lines())
    path = feature_csv(tmp_path / "features.csv")
    text = path.read_text().replace("feature_2", "feature_1", 1)
    path.write_text(text)
    expect_error(tmp_path, features_spec(), f"{path}:1:", "duplicate column names", "feature_1")


def test_duplicate_column_names_in_a_feature_parquet(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    write_gls(tmp_path / "en.txt", gls_lines())
    ids = [img for inst in INSTANCES for img in image_ids(inst)]
    table = pa.Table.from_arrays(
        [pa.array(ids), pa.array(np.arange(8.0)), pa.array(np.arange(8.0) * 2)], names=["id", "f", "f"]
    )
    path = tmp_path / "f.parquet"
    pq.write_table(table, path)
    spec = features_spec(features={"path": "f.parquet", "id_column": "id", "groups": {"object": "^f$"}})
    expect_error(tmp_path, spec, f"{path}:columns:", "duplicate column names", "'f'")


def test_duplicate_description_lines_are_kept_and_counted(uw):
    lines = gls_lines()
    lines += [lines[0], lines[0], lines[3]]  # the same text for the same instance again
    write_gls(uw / "en.txt", lines)
    out = ingest_dataset(uw_spec(), ["en"], base_dir=uw)
    assert len(out["descriptions"]) == len(lines)  # kept
    assert out["summary"]["descriptions"]["en"]["duplicates"] == 3


def test_all_constant_feature_table_is_an_error(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())

    def edit(rows):
        for row in rows:
            row[1:] = ["0.5"] * (len(row) - 1)

    path = feature_csv(tmp_path / "features.csv", edit=edit)
    expect_error(tmp_path, features_spec(), f"{path}:", "single value over all 8 rows", "no visual information")


# ------------------------------------------------------------ clear messages


def test_instance_of_the_feature_table_without_descriptions_names_the_file(tmp_path):
    """Not "no class known for 1 instance(s)" at <config>: the description file
    lacks the instance."""
    gls = write_gls(tmp_path / "en.txt", gls_lines())
    feature_csv(tmp_path / "features.csv", instances={**INSTANCES, "apple_3": "apple"})
    expect_error(tmp_path, features_spec(), f"{gls}:", "1 instance(s)", "no en description", "apple_3")


def test_header_only_feature_table_is_reported_as_such(tmp_path):
    write_gls(tmp_path / "en.txt", gls_lines())
    path = write_bytes(tmp_path / "features.csv", b"image_name,feature_0,feature_1\n")
    expect_error(tmp_path, features_spec(), f"{path}:", "header but no data rows")


def test_cr_only_line_endings_read_like_crlf(uw):
    lines = gls_lines()
    write_bytes(uw / "en.txt", "\r".join(lines).encode() + b"\r")
    cr = ingest_dataset(uw_spec(), ["en"], base_dir=uw)
    write_bytes(uw / "en.txt", "\r\n".join(lines).encode() + b"\r\n")
    crlf = ingest_dataset(uw_spec(), ["en"], base_dir=uw)
    assert len(cr["descriptions"]) == len(lines)
    pd.testing.assert_frame_equal(cr["descriptions"], crlf["descriptions"])
    lines[2] = "apple/apple_2 no comma here"
    path = write_bytes(uw / "en.txt", "\r".join(lines).encode() + b"\r")
    expect_error(uw, uw_spec(), f"{path}:3:", "no comma")


def test_cr_only_feature_csv_and_description_table(tmp_path):
    path = feature_csv(tmp_path / "features.csv")
    path.write_bytes(path.read_bytes().replace(b"\n", b"\r"))
    rows = "".join(f"{cls}/{inst},a red {cls}\r" for inst, cls in INSTANCES.items())
    write_bytes(tmp_path / "en.csv", ("id,text\r" + rows).encode())
    spec = features_spec(descriptions={"en": {"path": "en.csv", "format": "table"}})
    out = ingest_dataset(spec, ["en"], base_dir=tmp_path)
    assert len(out["feature_table"]) == 8 and len(out["descriptions"]) == 4


def test_dataset_stage_writes_the_summary_to_its_log_and_summary_json(uw, monkeypatch, caplog):
    """Kept, skipped-empty and duplicate descriptions, unused image files and
    category conflicts: in the job's log and in results/<d>/dataset/summary.json."""
    import json

    from udm.stages import prepare_dataset

    uw_tree(uw / "rgbd", n_views=3)  # a third view per instance, not in the feature table
    lines = gls_lines()
    lines += [lines[0], "apple/apple_1,   "]  # a duplicate and an empty text
    write_gls(uw / "en.txt", lines)
    feature_csv(uw / "features.csv")
    # "orange" is a colour for apple_1 and the object for apple_2: a category conflict
    write_gls(uw / "ann.txt", ["apple/apple_1,orange apple round", "apple/apple_2,red orange round"])
    spec = uw_spec(
        languages=["en"],
        features=features_spec()["features"],
        categories={"en": {"path": "ann.txt", "format": "annotation"}},
    )
    out = uw / "results" / "dataset"
    outputs = {name: str(out / f"{name}.parquet") for name in ("instances", "images", "descriptions", "folds")}
    outputs |= {n: str(out / f"{n}.parquet") for n in ("ground_truth", "concept_categories", "feature_table")}
    outputs["summary"] = str(out / "summary.json")
    monkeypatch.chdir(uw)
    with caplog.at_level("INFO"):
        prepare_dataset.main(
            inputs={},
            outputs=outputs,
            params={"spec": spec, "n_folds": 2, "seed": 1, "image_dir": str(out / "images")},
            wildcards={"dataset": "d"},
        )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["descriptions"]["en"] == {
        "n": 9,
        "blank_lines": 0,
        "skipped_empty": 1,
        "nul_bytes": 0,
        "duplicates": 1,
    }
    assert summary["unused_image_files"] == 4
    assert summary["category_conflicts"] == {"en": ["orange"]}
    assert summary["n_instances"] == 4 and summary["n_images"] == 8 and summary["source"] == "files"
    log = "\n".join(r.getMessage() for r in caplog.records)
    assert "descriptions en: 9 kept, 1 skipped (empty text), 0 blank lines, 1 duplicates" in log
    assert "image files not in the feature table (ignored): 4" in log
    assert "category conflicts en (words annotated in several categories): orange" in log
