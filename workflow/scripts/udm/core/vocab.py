"""Every name list that more than one part of the pipeline needs, in one place.

The lists the config can name (methods, negative strategies, base feature sets,
concept categories) are read from the config schema (the figure kinds from
`udm.core.figure_kinds`, which a test holds against the schema's enum), so the schema's
enums and the code cannot drift apart; the rest are written here once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from udm.core.figure_kinds import FIGURE_KINDS

SCHEMA_PATH = Path(__file__).resolve().parents[3] / "schemas" / "config.schema.yaml"
# libyaml's loader where installed: faster, and every Snakemake start reads this
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_SCHEMA = yaml.load(SCHEMA_PATH.read_text(encoding="utf-8"), Loader=_LOADER)
_EXPERIMENT = _SCHEMA["$defs"]["experiment"]["properties"]

# the built-in methods, in the order tables list them: the paper's three, then
# two beyond it (udm.models.methods.interface); a plug-in's name is any other (config `methods`)
METHODS: tuple[str, ...] = ("predefined", "lr", "udm", "svm", "mlp")
# the input each built-in method reads (udm.models.methods.interface.INPUTS; a plug-in
# declares its own): the experiment plan needs it without importing models
BUILTIN_INPUTS: dict[str, str] = {
    "predefined": "group",
    "lr": "features",
    "udm": "embedding",
    "svm": "features",
    "mlp": "features",
}
# the paper's baselines, which UDM is compared against by default
BASELINES: tuple[str, ...] = ("predefined", "lr")


def ordered_methods(names) -> list[str]:
    """`names` in table order: the built-ins as `METHODS`, then plug-ins by name."""
    rank = {m: i for i, m in enumerate(METHODS)}
    return sorted(dict.fromkeys(names), key=lambda m: (rank.get(m, len(rank)), m))


def baselines_of(names) -> list[str]:
    """The methods of `names` that UDM is compared against, in table order."""
    return [m for m in ordered_methods(names) if m != "udm"]


# feature sets are these names joined by "+" ("kernel+cnn")
BASE_FEATURE_SETS: tuple[str, ...] = tuple(_SCHEMA["$defs"]["base_feature_set"]["enum"])
# the figure kinds (udm.core.figure_kinds, which the schema's enum repeats) and
# what each is, for the HTML report's labels
FIGURES: tuple[str, ...] = tuple(FIGURE_KINDS)
FIGURE_TITLES: dict[str, str] = {name: kind.title for name, kind in FIGURE_KINDS.items()}
# concept categories, in reporting order
CATEGORIES: tuple[str, ...] = tuple(_SCHEMA["properties"]["classifier"]["properties"]["category_groups"]["properties"])

# the feature groups of the built-in extractors (udm.features.kernel / cnn), so
# the config's classifier.category_groups can be checked at parse time without
# importing them; an external table's groups are the config's features.groups
FEATURE_GROUPS: dict[str, tuple[str, ...]] = {
    "kernel": ("color", "shape", "object"),
    "cnn": ("cnn",),
}

# the paper's headline latent size: figures and paired tables use it when an
# experiment has it, else its first latent size
REFERENCE_LATENT = 50

# the table files of an experiment: suffix -> what it holds
TABLE_KINDS: dict[str, str] = {
    "": "the main table",
    "_each_fraction": "each training fraction's own concepts",
    "_all_concepts": "over all concepts",
    "_per_category": "per category",
    "_paired": "paired comparison",
}


def reference_latent(latent_dims) -> int | None:
    latents = list(latent_dims)
    return REFERENCE_LATENT if REFERENCE_LATENT in latents else (latents[0] if latents else None)


def feature_set_bases(feature_set: str) -> list[str]:
    """``"kernel+cnn"`` -> ``["kernel", "cnn"]``."""
    return feature_set.split("+")


# Training fractions are whole percents (0.1, 0.25, 1.0): they name result
# folders ("p10") and table columns ("10%"), and a label must name one fraction
# exactly. The tolerance (in percentage points) absorbs float32 storage only.
PERCENT_TOLERANCE = 1e-4


@dataclass(frozen=True)
class TrainingFraction:
    """A training fraction, a whole percent from 1 to 100, and its spellings:
    `value` 0.1 (exactly the config's 0.1), `path` 'p10' (folders, file names,
    run names), `column` '10%' (table columns, figure labels)."""

    percent: int

    @classmethod
    def of(cls, fraction: float) -> TrainingFraction:
        """0.1 -> 10%. Anything else (0.625, 0.504, 0.004) is a ValueError,
        never rounded to a neighbouring percent."""
        pct = float(fraction) * 100.0
        whole = round(pct)
        if not abs(pct - whole) <= PERCENT_TOLERANCE or not 1 <= whole <= 100:
            raise ValueError(
                f"training fraction {fraction!r} is not a whole percent between 1% and 100% (e.g. 0.1, 0.25, 1.0)"
            )
        return cls(int(whole))

    @classmethod
    def parse(cls, path: str) -> TrainingFraction:
        """'p10' -> 10%, the inverse of `path`."""
        digits = path[1:]
        if not (path.startswith("p") and digits.isdigit() and 1 <= int(digits) <= 100):
            raise ValueError(f"not a training-fraction label: {path!r} (expected 'p1' .. 'p100')")
        return cls(int(digits))

    @property
    def value(self) -> float:
        return self.percent / 100.0

    @property
    def path(self) -> str:
        return f"p{self.percent}"

    @property
    def column(self) -> str:
        return f"{self.percent}%"
