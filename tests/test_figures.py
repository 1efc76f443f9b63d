"""Each figure function writes a non-empty PNG and PDF from small synthetic inputs."""

import numpy as np
import pandas as pd
import pytest

from udm.report import figures

CONCEPTS = {
    "red": "colour",
    "green": "colour",
    "cube": "shape",
    "arch": "shape",
    "banana": "object",
    "lemon": "object",
    "the": None,
    "picture": None,
}


def synthetic_scores():
    r = np.random.default_rng(0)
    rows = []
    for features in ("classical", "cnn"):
        for negatives in ("all", "pvdm"):
            for fraction in (0.1, 0.2, 1.0):
                for method, dim in (("predefined", None), ("lr", None), ("udm", 12), ("udm", 50)):
                    for concept, category in CONCEPTS.items():
                        if method == "predefined" and category is None:
                            continue
                        for fold in range(2):
                            f1 = float(r.random())
                            rows.append(
                                {
                                    "language": "en",
                                    "features": features,
                                    "negatives": negatives,
                                    "fraction": fraction,
                                    "latent_dim": dim,
                                    "vae_seed": None if dim is None else 0,
                                    "fold": fold,
                                    "concept": concept,
                                    "category": category,
                                    "method": method,
                                    "n_trials": 10,
                                    "n_train_pos": int(r.integers(1, 60)),
                                    "n_train_neg": 40,
                                    "tp": 5,
                                    "fp": 3,
                                    "fn": 2,
                                    "precision": f1,
                                    "recall": f1,
                                    "f1": f1,
                                    "n_train_mentions": int(r.integers(2, 300)),
                                    "n_pos_instances": 3,
                                }
                            )
    df = pd.DataFrame(rows)
    df["latent_dim"] = df["latent_dim"].astype("Int16")
    return df


def check(tmp_path, name):
    png, pdf = tmp_path / f"{name}.png", tmp_path / f"{name}.pdf"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 1000
    assert not list(tmp_path.glob(".*.tmp"))  # atomic: no temporary file left behind
    return png, pdf


def paths(tmp_path, name):
    return tmp_path / f"{name}.png", tmp_path / f"{name}.pdf"


SCORES = synthetic_scores()
SLICE = dict(language="en", features="classical", negatives="all", fraction=1.0)


def test_f1_vs_labelled_examples_is_reproducible(tmp_path):
    figures.plot_f1_vs_labelled_examples(SCORES, *paths(tmp_path, "a"), **SLICE)
    png, pdf = check(tmp_path, "a")
    first = png.read_bytes(), pdf.read_bytes()
    figures.plot_f1_vs_labelled_examples(SCORES, *paths(tmp_path, "a"), **SLICE)
    assert (png.read_bytes(), pdf.read_bytes()) == first
    assert b"CreationDate" not in first[1]


def test_low_resource_curves(tmp_path):
    figures.plot_low_resource_curves(SCORES, *paths(tmp_path, "b"), languages=["en"])
    check(tmp_path, "b")


def test_f1_vs_annotation_frequency(tmp_path):
    figures.plot_f1_vs_annotation_frequency(SCORES, *paths(tmp_path, "c"), language="en", negatives="all")
    check(tmp_path, "c")


def test_f1_by_category(tmp_path):
    figures.plot_f1_by_category(SCORES, *paths(tmp_path, "d"), **SLICE)
    check(tmp_path, "d")


def test_choose_concepts_mixes_categories():
    positives = pd.Series({"red": 9, "green": 8, "blue": 7, "cube": 3, "banana": 1, "the": 10})
    cats = {"red": "colour", "green": "colour", "blue": "colour", "cube": "shape", "banana": "object"}
    assert figures.choose_concepts(positives, 4, cats) == ["red", "cube", "banana", "the"]
    assert figures.choose_concepts(positives, 2) == ["the", "red"]


def test_probability_matrix(tmp_path):
    insts = [f"obj_{i}" for i in range(8)]
    images = pd.DataFrame([(f"{x}_1_{v}", x) for x in insts for v in (1, 2)], columns=["image_id", "instance_id"])
    fold_of = {x: i % 2 for i, x in enumerate(insts)}
    r = np.random.default_rng(1)
    preds, labels = [], []
    for concept in CONCEPTS:
        for x in insts:
            labels.append((fold_of[x], concept, x, "test", int(r.integers(-1, 2)), 1))
            for v in (1, 2):
                preds.append(
                    ("en", "classical", "all", 1.0, fold_of[x], concept, "udm", 50, f"{x}_1_{v}", float(r.random()))
                )
    preds = pd.DataFrame(
        preds,
        columns=[
            "language",
            "features",
            "negatives",
            "fraction",
            "fold",
            "concept",
            "method",
            "latent_dim",
            "image_id",
            "probability",
        ],
    )
    preds["latent_dim"] = preds["latent_dim"].astype("Int16")
    labels = pd.DataFrame(labels, columns=["fold", "concept", "instance_id", "split", "label", "n_mentions"])
    figures.plot_probability_matrix(
        preds,
        images,
        labels,
        *paths(tmp_path, "e"),
        language="en",
        features="classical",
        negatives="all",
        n_concepts=5,
        categories=CONCEPTS,
    )
    check(tmp_path, "e")
    figures.plot_probability_matrix(
        preds,
        images,
        labels,
        *paths(tmp_path, "f"),
        concepts=["red", "cube"],
        fold=0,
        language="en",
        features="classical",
        negatives="all",
    )
    check(tmp_path, "f")


def test_vae_loss(tmp_path):
    losses = pd.DataFrame(
        [
            (f, d, k, e, 100.0 / (e + 1) + f + k)
            for f in range(4)
            for d in (12, 50)
            for k in range(3)
            for e in range(20)
        ],
        columns=["fold", "latent_dim", "vae_seed", "epoch", "loss"],
    )
    figures.plot_vae_loss(losses, *paths(tmp_path, "g"))
    check(tmp_path, "g")


def test_missing_columns_is_an_input_error(tmp_path):
    from udm.core.errors import InputError

    with pytest.raises(InputError, match="n_train_mentions"):
        figures.plot_f1_vs_annotation_frequency(
            SCORES.drop(columns="n_train_mentions"), *paths(tmp_path, "h"), language="en", negatives="all"
        )


# ------------------------------------------------- what a reader sees in them


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figure a plot function draws, instead of its files."""
    figs = []
    monkeypatch.setattr(figures, "save", lambda fig, png, pdf: figs.append(fig))
    yield figs
    for fig in figs:
        figures.plt.close(fig)


def test_f1_vs_labelled_examples_has_a_colour_bar_for_its_density_colours(tmp_path, drawn):
    figures.plot_f1_vs_labelled_examples(SCORES, *paths(tmp_path, "a"), **SLICE)
    (fig,) = drawn
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 1 and "density" in bars[0].get_ylabel()
    points = [c for ax in fig.axes for c in ax.collections if c.get_array() is not None]
    assert points and all(c.norm.vmin == 0 and c.norm.vmax == 1 for c in points)  # one scale for both panels


def test_low_resource_curves_have_a_panel_per_setting_and_each_method_in_its_own_colour(tmp_path, drawn):
    figures.plot_low_resource_curves(SCORES, *paths(tmp_path, "b"), languages=["en"])
    (fig,) = drawn
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 4  # 2 feature sets x 2 negatives
    settings = SCORES[["features", "negatives"]].drop_duplicates().itertuples(index=False)
    assert {ax.get_title().split(" (")[0] for ax in panels} == {f"en, {f} features, {n} negatives" for f, n in settings}
    for ax in panels:
        udm, lr = ax.get_lines()
        assert udm.get_color() == figures.COLOURS["udm"] and lr.get_color() == figures.COLOURS["lr"]
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["UDM-50", "category-free LR"]
    # a single setting (the multilingual figure): one panel per language
    one = SCORES[(SCORES["features"] == "cnn") & (SCORES["negatives"] == "pvdm")]
    figures.plot_low_resource_curves(one, *paths(tmp_path, "b"), languages=["en"])
    assert len([ax for ax in drawn[1].axes if ax.get_visible()]) == 1


def test_vae_loss_says_the_curves_still_fall(tmp_path, drawn):
    losses = pd.DataFrame(
        [(f, 50, 0, e, 100.0 / e) for f in range(2) for e in range(1, 51)],
        columns=["fold", "latent_dim", "vae_seed", "epoch", "loss"],
    )
    figures.plot_vae_loss(losses, *paths(tmp_path, "g"))
    (fig,) = drawn
    title = fig.axes[0].get_title()
    # 100/45 -> 100/50: the loss fell 11.1% over the last 5 of 50 epochs
    assert "last 5 of 50 epochs: loss fell 11.1%" in title, title
    assert "not trained to a plateau" in fig._suptitle.get_text()
    assert figures.last_epochs_fall(np.array([3.0, 2.0, 2.0])) == 0.0


def probability_inputs():
    """8 objects of 2 classes, 2 images each; "image" is positive for every object."""
    insts = ["plum_2", "apple_10", "plum_1", "apple_2", "apple_1", "plum_3", "apple_3", "plum_10"]
    instances = pd.DataFrame({"instance_id": insts, "class": [x.split("_")[0] for x in insts]})
    images = pd.DataFrame([(f"{x}_1_{v}", x) for x in insts for v in (1, 2)], columns=["image_id", "instance_id"])
    r = np.random.default_rng(2)
    preds, labels = [], []
    for concept in ["red", "round", "plum", "image"]:
        for i, x in enumerate(insts):
            positive = concept == "image" or (concept == "plum") == x.startswith("plum") or i % 3 == 0
            labels.append((i % 2, concept, x, "test", int(positive), 2 * int(positive)))
            for v in (1, 2):
                preds.append(("en", "kernel", "pvdm", 1.0, i % 2, concept, "udm", 50, f"{x}_1_{v}", float(r.random())))
    columns = ["language", "features", "negatives", "fraction", "fold", "concept", "method", "latent_dim"]
    preds = pd.DataFrame(preds, columns=columns + ["image_id", "probability"])
    labels = pd.DataFrame(labels, columns=["fold", "concept", "instance_id", "split", "label", "n_mentions"])
    return preds, images, labels, instances


def test_probability_matrix_groups_objects_by_class_and_drops_words_positive_for_nearly_all(tmp_path, drawn):
    preds, images, labels, instances = probability_inputs()
    cats = {"red": "colour", "round": "shape", "plum": "object"}
    kw = dict(language="en", features="kernel", negatives="pvdm", categories=cats)
    figures.plot_probability_matrix(preds, images, labels, *paths(tmp_path, "m"), instances=instances, **kw)
    (fig,) = drawn
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["apple", "plum"]  # one label per class
    assert list(ax.get_xticks()) == [1.5, 5.5]  # at the middle of its 4 objects
    rows = [t.get_text() for t in ax.get_yticklabels()]
    assert "image" not in " ".join(rows) and "red (colour)" in rows and "plum (object)" in rows
    assert "left out, positive for > 80% of the objects: image" in ax.get_title()
    assert "grouped by class (2 classes)" in ax.get_xlabel()
    matrix = ax.get_images()[0].get_array()
    assert matrix.shape == (3, 8)


# ------------------------------------------------- methods beyond the paper


def with_plugins(scores):
    """SCORES and two plug-ins: 'centroid' on the features (scored as LR was)
    and 'centroid_z' on the embedding (scored as UDM was, at latent sizes 12 and 50)."""
    lr = scores[scores["method"] == "lr"].assign(method="centroid")
    z = scores[scores["method"] == "udm"].assign(method="centroid_z")
    return pd.concat([scores, lr, z.assign(f1=1 - z["f1"])], ignore_index=True)


EXPERIMENT = {
    "languages": ["en"],
    "features": ["classical", "cnn"],
    "negatives": ["all", "pvdm"],
    "fractions": [0.1, 0.2, 1.0],
    "latent_dims": [12, 50],
    "methods": ["predefined", "lr", "udm"],
    "embedding_methods": ["udm"],
}
PLUGGED = {
    **EXPERIMENT,
    "methods": ["udm", "centroid_z", "lr", "centroid", "predefined"],
    "embedding_methods": ["udm", "centroid_z"],
}


def test_figures_draw_every_method_a_method_on_the_embedding_at_each_latent_size():
    from udm.report.experiment_figures import drawn_methods

    assert drawn_methods(PLUGGED, [12, 50]) == [
        ("predefined", None),
        ("lr", None),
        ("udm", 12),
        ("udm", 50),
        ("centroid", None),
        ("centroid_z", 12),
        ("centroid_z", 50),
    ]
    assert drawn_methods(PLUGGED, [50])[-2:] == [("centroid", None), ("centroid_z", 50)]


def test_a_method_beyond_the_paper_gets_its_own_style_and_leaves_the_paper_methods_as_they_were():
    from udm.report.experiment_figures import drawn_methods

    paper = figures.method_styles(drawn_methods(EXPERIMENT, [12, 50]))
    plugged = figures.method_styles(drawn_methods(PLUGGED, [12, 50]))
    assert {md: plugged[md] for md in paper} == paper
    assert paper[("udm", 50)].colour == figures.UDM_SHADES[1] and paper[("lr", None)].colour == figures.COLOURS["lr"]
    mine = [plugged[md] for md in plugged if md not in paper]
    assert [s.label for s in mine] == ["centroid", "centroid_z-12", "centroid_z-50"]
    colours = [s.colour for s in plugged.values()]
    assert len(set(colours)) == len(colours)  # every (method, latent size) its own colour
    markers = {s.marker for md, s in plugged.items() if md[0] in ("centroid", "centroid_z")}
    assert len(markers) == 2 and not markers & {s.marker for s in paper.values()}
    # one latent size: the method's own colour, as UDM's in the learning curves
    one = figures.method_styles(drawn_methods(PLUGGED, [50]))
    assert one[("udm", 50)].colour == figures.COLOURS["udm"]
    assert one[("centroid_z", 50)].colour == plugged[("centroid_z", 50)].colour


def legend_texts(fig) -> list[str]:
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
    return [t.get_text() for legend in legends for t in legend.get_texts()]


@pytest.mark.parametrize(
    "figure, expected",
    [
        ("f1_by_category", ["centroid", "centroid_z-12", "centroid_z-50"]),
        ("f1_vs_annotation_frequency", ["centroid (n = 8 concepts)", "centroid_z-50 (n = 8 concepts)"]),
        ("low_resource_curves", ["centroid", "centroid_z-50"]),
    ],
)
def test_an_experiments_figures_draw_its_plugins_in_the_legend(tmp_path, drawn, figure, expected):
    from udm.report.experiment_figures import experiment_figure

    experiment_figure(figure, with_plugins(SCORES), PLUGGED, *paths(tmp_path, figure))
    experiment_figure(figure, SCORES, EXPERIMENT, *paths(tmp_path, figure))
    plugged, paper = (legend_texts(fig) for fig in drawn)
    assert set(expected) <= set(plugged), plugged
    assert set(plugged) - set(paper) >= set(expected) and set(paper) <= set(plugged)


def test_a_plugin_gets_its_panel_of_f1_vs_labelled_examples_and_moves_no_other(tmp_path, drawn):
    from udm.report.experiment_figures import experiment_figure

    # every method of a setting trains on the same labels: one count per concept
    scores = with_plugins(SCORES)
    key = ["features", "negatives", "fraction", "fold", "concept"]
    counts = scores.drop_duplicates(key).set_index(key)["n_train_pos"]
    scores["n_train_pos"] = counts.reindex(pd.MultiIndex.from_frame(scores[key])).to_numpy()
    one = {**PLUGGED, "features": ["classical"], "negatives": ["all"], "fractions": [1.0]}
    experiment_figure("f1_vs_labelled_examples", scores, one, *paths(tmp_path, "x"))
    paper = {**one, "methods": ["lr", "udm"], "embedding_methods": ["udm"]}
    experiment_figure("f1_vs_labelled_examples", scores, paper, *paths(tmp_path, "x"))
    plugged, alone = drawn
    titles = [ax.get_title() for ax in plugged.axes if ax.get_visible() and ax.get_title()]
    assert titles == [
        "predefined category (n = 6 concepts)",
        "category-free LR (n = 8 concepts)",
        "UDM-50 (n = 8 concepts)",
        "centroid (n = 8 concepts)",
        "centroid_z-50 (n = 8 concepts)",
    ]

    def quadrant(fig, title):
        (ax,) = [ax for ax in fig.axes if ax.get_title() == title]
        (patch,) = ax.patches
        return patch.get_width(), [t.get_text() for t in ax.get_legend().get_texts()]

    for title in ("category-free LR (n = 8 concepts)", "UDM-50 (n = 8 concepts)"):
        assert quadrant(plugged, title) == quadrant(alone, title)
