"""Compare regenerated tables with the committed ones, numerically.

Usage: python .ci/compare_results.py <committed results dir> <regenerated results dir> [--configfile FILE ...]

Each dataset's tables come with the record of the numeric platform that made
them (`<dataset>/tables/platform.json`, rule record_platform).

The decision is per stage.  Each record holds the numeric fingerprints of the
stages (udm.numerics.fingerprint: the renderer, image preprocessing, the CNN,
kernel features, the VAE, the solver, PV-DM, svm, mlp).  A cell is fed by the
stages its features and methods go through (`feeding_stages`):

- every stage that feeds it has the same fingerprint on both sides: the
  pipeline is deterministic, so the cell must be equal to the bit, whatever
  the CPU names say; any difference is a bug or an uncommitted result;
- a feeding stage's fingerprint differs (or a record has no fingerprints and
  the platforms differ): the cross-platform rule of what computes the cell,
  and the script prints which stages differed.

Cross-platform rules:
  * keys, notes and counts (concepts per table or category): exact;
  * a method's cell (every method, UDM's too): within Z_NOISE times the
    method's measured spread under a platform-sized perturbation of its inputs
    (PLATFORM_NOISE, written by perf/platform_noise.py from two runs that differ
    by one library's code path), in changed test trials, for that experiment,
    method, feature set and study setting; where no measurement covers the cell,
    FLIPS_PLAIN (no torch stage feeds it) or FLIPS_CNN changed trials;
  * cells a VAE feeds, in addition: a platform's last bits act as another draw
    of the VAE seeds, so two platforms' means over n_seeds seeds differ by about
    sqrt(2 / n_seeds) x seed_sd; the tolerance is at least Z_SEED times that
    (seed_sd of the row, else the experiment's largest, scaled to the cell's
    concept count);
  * noise by nature (min / max over concepts, seed spreads, intervals,
    Wilcoxon statistics, p-values) of torch-fed rows: reported, never failed.
It prints the rule applied to each table and its largest deviation relative to
its tolerance; docs/reproducibility.md gives the measurements behind the numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))

from udm.core.platform import same_platform  # noqa: E402
from udm.numerics.fingerprint import STAGES, differing_stages  # noqa: E402

EXACT = 1e-9
PLATFORM_NOISE = ROOT / ".ci" / "platform_noise.json"
Z_NOISE = 4.0  # a measured spread (root mean square over a group's cells) times this
# cross-platform tolerances (docs/reproducibility.md, "How the comparison decides")
Z_SEED = 4.0  # measured across machines: at most 2.3 x sqrt(2 / n_seeds) x seed_sd
FLIPS_PLAIN = 3  # changed trials allowed in a cell no torch stage feeds (measured: one)
FLIPS_CNN = 8  # changed trials allowed in a CNN-fed LR cell (measured: 0.9)

TABLE_SUFFIXES = ("_all_concepts", "_each_fraction", "_paired", "_per_category", "_predefined")
SEED_COLUMNS = ("seed_sd", "seed_sd_max", "udm_seed_sd")
# wins / ties / losses of a paired comparison count concepts on either side of zero:
# a VAE draw moves a near-tie across it. The embedding-scale table describes one
# draw of the VAEs (their columns' spread, where the classifiers put weight).
WIN_COLUMNS = ("wins", "ties", "losses")
SCALE_COLUMNS = ("mu_sd", "sigma_sd", "sd_ratio", "sigma_coef_share", "sigma_logit_share")
NOISE_COLUMNS = {
    "min_f1",
    "max_f1",
    "ci_low",
    "ci_high",
    "wilcoxon_statistic",
    "p_value",
    *SEED_COLUMNS,
    *WIN_COLUMNS,
    *SCALE_COLUMNS,
}
COMPARISON_COLUMNS = {
    "difference",
    "mean_difference",
    "ci_low",
    "ci_high",
    "wilcoxon_statistic",
    "p_value",
    *WIN_COLUMNS,
}


@dataclass
class Settings:
    """What the tolerances need of the run's config."""

    n_seeds: int = 3
    n_trials: int = 10
    n_folds: int = 4
    # experiment name -> its feature sets (tables without a features column)
    experiment_features: dict[str, list[str]] = field(default_factory=dict)

    @classmethod
    def from_config(cls, *overrides: Path) -> Settings:
        """From config/config.yaml with the run's --configfile files merged over it (top-level keys)."""
        config: dict = {}
        for path in (ROOT / "config" / "config.yaml", *overrides):
            for key, value in (yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}).items():
                config[key] = {**config[key], **value} if isinstance(value, dict) and key in config else value
        return cls(
            n_seeds=int(config.get("vae", {}).get("n_seeds", 3)),
            n_trials=int(config.get("evaluation", {}).get("n_trials", 10)),
            n_folds=int(config.get("cv", {}).get("n_folds", 4)),
            experiment_features={k: list(v.get("features", [])) for k, v in config.get("experiments", {}).items()},
        )


def read_record(results: Path, dataset: str) -> dict | None:
    path = results / dataset / "tables" / "platform.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None


def experiment_of(stem: str) -> str:
    for suffix in TABLE_SUFFIXES:
        if stem.endswith(suffix):
            return stem[: -len(suffix)]
    return stem


def is_count(column: str) -> bool:
    return column.startswith("n_") or column.endswith("_n")


def cell_methods(row: pd.Series, column: str) -> set[str]:
    """The methods whose numbers a cell is (or compares)."""
    if column.startswith("udm_"):
        return {"udm"}
    if column.startswith("lr_"):
        return {"lr"}
    if column.startswith("predefined_"):
        return {"predefined"}
    if column == "mean_reference" and "reference" in row:
        return {str(row["reference"])}
    if column == "mean_baseline" and "baseline" in row:
        return {str(row["baseline"])}
    if column in COMPARISON_COLUMNS:  # a paired comparison: both of its sides
        sides = {str(row[c]) for c in ("reference", "baseline") if c in row}
        return sides | {m for m in ("udm", "lr", "predefined") if f"{m}_f1" in row}
    if "method" in row:
        return {str(row["method"])}
    return {"udm"}  # unknown: assume a VAE behind it


def torch_fed(row: pd.Series, column: str, features: list[str]) -> bool:
    feats = [str(row["features"])] if "features" in row and pd.notna(row["features"]) else features
    return any(m.startswith("udm") for m in cell_methods(row, column)) or any("cnn" in f for f in feats)


# the stages a cell goes through, beyond its features' and methods' own: every
# cell's images come from the renderer (synthetic data) and its labels'
# negatives from PV-DM; LR, predefined and UDM fit with the solver
COMMON_STAGES = {"render", "pvdm"}
FEATURE_STAGES = {"kernel": {"kernel"}, "cnn": {"preprocess", "cnn"}}
METHOD_STAGES = {
    "lr": {"solver"},
    "predefined": {"solver"},
    "udm": {"vae", "solver"},
    "svm": {"svm"},
    "mlp": {"mlp"},
}


def method_kind(method: str) -> str:
    """udm-50 -> udm; other names as they are."""
    return "udm" if method.startswith("udm") else method


def cell_features(row: pd.Series, features: list[str]) -> list[str]:
    return [str(row["features"])] if "features" in row and pd.notna(row["features"]) else features


def feeding_stages(row: pd.Series, column: str, features: list[str]) -> set[str]:
    """The numeric stages whose bits a cell depends on (every stage for a method
    or feature set this script does not know: a plug-in may use any)."""
    stages = set(COMMON_STAGES)
    for feature_set in cell_features(row, features):
        for base in feature_set.split("+"):
            stages |= FEATURE_STAGES.get(base, set(STAGES) if base != "external" else set())
    for method in cell_methods(row, column):
        stages |= METHOD_STAGES.get(method_kind(method), set(STAGES))
    return stages


def noise_group(experiment: str, row: pd.Series, column: str, features: list[str]) -> str:
    """The key of a cell's measured platform noise: experiment, methods, feature
    sets and study setting (factor=value)."""
    methods = "+".join(sorted(method_kind(m) for m in cell_methods(row, column)))
    setting = f"{row['factor']}={row['value']}" if "factor" in row and "value" in row else ""
    return "|".join((experiment, methods, ",".join(cell_features(row, features)), setting))


def read_noise(path: Path = PLATFORM_NOISE) -> dict[str, float]:
    """Measured spread in changed trials per noise group (empty where not measured)."""
    if not path.exists():
        return {}
    return {k: float(v["rms_trials"]) for k, v in json.loads(path.read_text(encoding="utf-8"))["groups"].items()}


def seed_spread(df: pd.DataFrame) -> tuple[float, float]:
    """The table's largest seed spread and its smallest concept count (nan where none)."""
    spreads = [pd.to_numeric(df[c], errors="coerce").max() for c in SEED_COLUMNS if c in df]
    counts = [pd.to_numeric(df[c], errors="coerce").min() for c in ("n_concepts", "n_concepts_min") if c in df]
    return max([s for s in spreads if pd.notna(s)], default=math.nan), min(counts, default=math.nan)


@dataclass
class Verdict:
    table: str
    rule: str
    problems: list[str] = field(default_factory=list)
    worst: tuple[float, str] = (0.0, "")  # largest |deviation| / tolerance of a checked cell
    reported: tuple[float, str] = (0.0, "")  # largest |deviation| of a reported-only cell

    def check(self, deviation: float, tolerance: float, where: str) -> None:
        ratio = deviation / tolerance if tolerance > 0 else (math.inf if deviation > EXACT else 0.0)
        if ratio > self.worst[0]:
            self.worst = (ratio, where)
        if deviation > tolerance + EXACT:
            self.problems.append(f"{where}: deviation {deviation:.4g} > tolerance {tolerance:.4g}")

    def report(self, deviation: float, where: str) -> None:
        if deviation > self.reported[0]:
            self.reported = (deviation, where)


def compare_table(
    rel: Path,
    old: pd.DataFrame,
    new: pd.DataFrame,
    *,
    differing: set[str],
    settings: Settings,
    fallback: tuple[float, float],
    noise: dict[str, float] | None = None,
) -> Verdict:
    """`differing`: the stages whose fingerprints differ between the two runs."""
    noise = noise or {}
    verdict = Verdict(str(rel), "exact (equal fingerprints)")
    if list(old.columns) != list(new.columns) or old.shape != new.shape:
        verdict.problems.append(
            f"shape/columns changed {old.shape} {list(old.columns)} -> {new.shape} {list(new.columns)}"
        )
        return verdict
    experiment = experiment_of(rel.stem)
    features = settings.experiment_features.get(experiment, ["cnn"])  # unknown: may be torch-fed
    moved: set[str] = set()  # the differing stages that feed a cell of this table
    trials = settings.n_trials * settings.n_folds
    noise_scale = math.sqrt(2.0 / settings.n_seeds)
    # a row's seed_sd comes from n_seeds VAEs, a rough estimate (3 seeds: 2 degrees of
    # freedom); the table's rows and both runs pooled (root mean square) floor it
    seeds = np.array(
        [v for t in (old, new) for c in SEED_COLUMNS if c in t for v in pd.to_numeric(t[c], errors="coerce")]
    )
    seeds = seeds[~np.isnan(seeds)]
    pooled = float(np.sqrt(np.mean(seeds**2))) if len(seeds) else math.nan
    for col in old.columns:
        a, b = old[col], new[col]
        numeric = all(pd.api.types.is_numeric_dtype(c) and not pd.api.types.is_bool_dtype(c) for c in (a, b))
        if not numeric:
            differs = a.astype(object).fillna("").astype(str) != b.astype(object).fillna("").astype(str)
            for i in np.flatnonzero(differs.to_numpy()):
                verdict.problems.append(f"column {col!r} row {i}: {a.iloc[i]!r} -> {b.iloc[i]!r}")
            continue
        x, y = a.to_numpy(float), b.to_numpy(float)
        for i in range(len(x)):
            where = f"column {col!r} row {i}: {x[i]!r} -> {y[i]!r}"
            if np.isnan(x[i]) or np.isnan(y[i]):
                if np.isnan(x[i]) != np.isnan(y[i]):
                    verdict.problems.append(where)
                continue
            deviation = abs(x[i] - y[i])
            row = old.iloc[i]
            fed_by_moved = feeding_stages(row, col, features) & differing
            if not fed_by_moved or is_count(col) or col in ("latent_dim", "fraction", "value"):
                verdict.check(deviation, 0.0, where)
                continue
            moved |= fed_by_moved
            n_cell = _concepts(old, i, col)
            measured = noise.get(noise_group(experiment, row, col, features))
            # a changed trial moves one concept's F1 by at most 1 / trials, the mean by 1 / (trials n)
            per_concept = col in NOISE_COLUMNS
            if not torch_fed(row, col, features):
                flips = Z_NOISE * measured if measured is not None else FLIPS_PLAIN
                verdict.check(deviation, flips / (trials * (1 if per_concept else n_cell)), where)
            elif col in NOISE_COLUMNS:
                verdict.report(deviation, where)
            else:
                # CNN features' last bits flip a few predictions; a VAE's act as other seeds
                flips = Z_NOISE * measured if measured is not None else FLIPS_CNN
                tolerance = flips / (trials * n_cell)
                if any(m.startswith("udm") for m in cell_methods(row, col)):
                    sd, n_ref = _row_spread(old.iloc[i], new.iloc[i], fallback)
                    sd = np.nanmax([sd, pooled])
                    if sd == sd:  # not nan
                        tolerance = max(tolerance, Z_SEED * noise_scale * sd * math.sqrt(max(n_ref, 1) / n_cell))
                verdict.check(deviation, tolerance, where)
    if moved:
        verdict.rule = f"cross-platform where {', '.join(sorted(moved))} differ, exact elsewhere"
    return verdict


def _concepts(df: pd.DataFrame, i: int, col: str) -> float:
    """The concepts a cell averages over (its category's for <category>_f1)."""
    row = df.iloc[i]
    if col.endswith("_f1") and f"{col[:-3]}_n" in df:
        n = row[f"{col[:-3]}_n"]
    else:
        n = next((row[c] for c in ("n_concepts", "n_concepts_min") if c in df and pd.notna(row[c])), 1)
    return float(max(n, 1)) if pd.notna(n) else 1.0


def _row_spread(old_row: pd.Series, new_row: pd.Series, fallback: tuple[float, float]) -> tuple[float, float]:
    """The row's own seed spread (the larger of the two runs') and its concept count,
    else the experiment's."""
    spreads = [float(r[c]) for r in (old_row, new_row) for c in SEED_COLUMNS if c in r and pd.notna(r[c])]
    if spreads:
        n = next((old_row[c] for c in ("n_concepts", "n_concepts_min") if c in old_row), fallback[1])
        return max(spreads), float(n)
    return fallback


def dataset_differences(old: dict | None, new: dict | None) -> set[str]:
    """The stages whose fingerprints differ (printed); without fingerprints on
    both sides, none where the platforms are the same and all where not."""
    stages = differing_stages((old or {}).get("fingerprints"), (new or {}).get("fingerprints"))
    if stages is not None:
        what = ", ".join(sorted(stages)) if stages else "none"
        print(f"  stages whose numeric fingerprints differ: {what}")
        return stages
    same = old is not None and new is not None and same_platform(old, new)
    why = "same" if same else ("a record is missing" if old is None or new is None else "differ")
    print(f"  no fingerprints to compare; numeric platforms {why}: {'exact' if same else 'cross-platform rules'}")
    return set() if same else set(STAGES)


def compare(
    committed: Path, regenerated: Path, settings: Settings | None = None, noise: dict[str, float] | None = None
) -> tuple[list[str], list[Verdict]]:
    settings = settings or Settings.from_config()
    noise = read_noise() if noise is None else noise
    problems, verdicts = [], []
    tables = sorted(committed.glob("*/tables/*.csv"))
    if not tables:
        return ["no committed tables found under " + str(committed)], []
    differing = {}
    for dataset in sorted({p.relative_to(committed).parts[0] for p in tables}):
        print(f"{dataset}:")
        differing[dataset] = dataset_differences(read_record(committed, dataset), read_record(regenerated, dataset))
    frames = {}
    for old_path in tables:
        rel = old_path.relative_to(committed)
        new_path = regenerated / rel
        if not new_path.exists():
            problems.append(f"{rel}: not regenerated")
            continue
        frames[rel] = (pd.read_csv(old_path), pd.read_csv(new_path))
    # each experiment's largest seed spread: the fallback of its tables without one
    spreads: dict[tuple[str, str], tuple[float, float]] = {}
    for rel, (old, new) in frames.items():
        key = (rel.parts[0], experiment_of(rel.stem))
        s_old, n_old = seed_spread(old)
        s_new, _ = seed_spread(new)
        s = np.nanmax([s_old, s_new, spreads.get(key, (math.nan, math.nan))[0]])
        n = np.nanmin([n_old, spreads.get(key, (math.nan, math.nan))[1]])
        spreads[key] = (float(s), float(n))
    for rel, (old, new) in frames.items():
        fallback = spreads.get((rel.parts[0], experiment_of(rel.stem)), (math.nan, math.nan))
        verdict = compare_table(
            rel, old, new, differing=differing[rel.parts[0]], settings=settings, fallback=fallback, noise=noise
        )
        verdicts.append(verdict)
        problems += [f"{rel}: {p}" for p in verdict.problems]
    for fig in sorted(committed.glob("*/figures/*")):
        if not (regenerated / fig.relative_to(committed)).exists():
            problems.append(f"{fig.relative_to(committed)}: figure not regenerated")
    return problems, verdicts


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("committed", type=Path)
    parser.add_argument("regenerated", type=Path)
    parser.add_argument("--configfile", type=Path, nargs="*", default=[], help="the run's --configfile files")
    args = parser.parse_args(argv)
    settings = Settings.from_config(*args.configfile)
    problems, verdicts = compare(args.committed, args.regenerated, settings)
    for v in verdicts:
        line = f"{v.table}: {v.rule}; largest deviation / tolerance {v.worst[0]:.3g}"
        if v.worst[1] and v.worst[0] > 0:
            line += f" ({v.worst[1]})"
        if v.reported[0] > 0:
            line += f"; reported, not failed: largest {v.reported[0]:.4g} ({v.reported[1]})"
        print(line)
    for p in problems:
        print("DIFFERS:", p)
    n = len(list(args.committed.glob("*/tables/*.csv")))
    print(f"compared {n} tables: {'OK' if not problems else f'{len(problems)} differences'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
