"""The paper's quantitative claims, one row each, against the run's own tables.

The paper's figures are constants from its text (below). The pipeline's figures
are read from the tables the workflow wrote (`tables[<group><suffix>]`, e.g.
`tables["table1_paired"]`, see udm.report.claim_sources), never computed here;
the paired intervals are those of the paired tables (udm.evaluation.statistics).
Verdicts follow the rules of udm.evaluation.verdicts.
"""

from __future__ import annotations

import math

import pandas as pd

from udm.core.vocab import TrainingFraction, reference_latent
from udm.evaluation import verdicts as v

COLUMNS = [
    "claim_id",
    "section",
    "claim",
    "paper",
    "dataset",
    "settings",
    "pipeline",
    "difference",
    "ci_low",
    "ci_high",
    "basis",
    "verdict",
    "reason",
]
PAIRED, POINT = "paired", "point"

# ---- the paper's figures (72 objects, RGB-D features unless said)
TABLE1 = {  # Table 1: min / mean / max concept F1
    "predefined": (0.246, 0.706, 0.956),
    "lr": (0.233, 0.607, 0.888),
    "udm-12": (0.257, 0.659, 0.968),
    "udm-50": (0.456, 0.713, 0.963),
    "udm-100": (0.242, 0.634, 0.900),
}
STATS = {"min": 0, "mean": 1, "max": 2}
MICRO_F1 = {"udm-50": 0.7218, "lr": 0.6699, "predefined": 0.7192}  # Concept-wise Comparison
PER_CATEGORY = {  # Concept-wise Comparison: mean F1 per category, and the method claimed best
    "colour": ({"predefined": 0.792, "lr": 0.578, "udm-50": 0.611}, "predefined"),
    "shape": ({"udm-50": 0.69, "predefined": 0.61, "lr": 0.52}, "udm-50"),
    "object": ({"udm-50": 0.754, "predefined": 0.674, "lr": 0.616}, "udm-50"),
}
CNN_MINIMUM = "UDM 0.37 (SmallVGGNet), 0.30 (NASNetLarge) vs CNN baseline 0.0"
LOW_RESOURCE_FLOOR = 0.65  # "With 10% of training data, all UDM variants reach an average F1-score >= 0.65"
MULTILINGUAL_FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)
MULTILINGUAL = {  # Table 2: mean F1 at 10%..70% training data
    "es": {"lr": (0.05, 0.14, 0.23, 0.41, 0.43, 0.49, 0.48), "udm": (0.14, 0.24, 0.32, 0.45, 0.45, 0.48, 0.52)},
    "hi": {
        "lr": (0.038, 0.160, 0.228, 0.334, 0.437, 0.504, 0.518),
        "udm": (0.187, 0.290, 0.413, 0.490, 0.516, 0.536, 0.552),
    },
}
LARGER = {"udm": 0.46, "lr": 0.39, "fraction": 0.1}  # 300 objects, NASNetLarge features
HIDDEN_BEST, HIDDEN_RANGE = 500, "100 to 600"

SECTIONS = {
    "table1": "Table 1",
    "micro": "Concept-wise Comparison",
    "category": "Concept-wise Comparison",
    "few": "Limited Resource Classifications (Fig. 2)",
    "cnn": "Efficacy over CNN models",
    "low": "Low Visual and Linguistic Resources (Fig. 3)",
    "multilingual": "Multi-Lingual Verifications (Table 2)",
    "larger": "Highly Complex, Multi-Colored Resource Verification",
    "hidden": "UDM Structure",
}


# ---------------------------------------------------------------- helpers


def _row(claim_id, section, claim, paper, **fields) -> dict:
    row = dict.fromkeys(COLUMNS)
    row.update(claim_id=claim_id, section=SECTIONS[section], claim=claim, paper=paper, **fields)
    return row


def _absent(claim_id, section, claim, paper, reason, source=None) -> dict:
    dataset = source["dataset"] if source else None
    return _row(claim_id, section, claim, paper, dataset=dataset, verdict=v.NOT_COMPARABLE, reason=reason)


def _f(x) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{float(x):.3f}"


def _settings(source: dict, **chosen) -> str:
    """Where a figure comes from: the experiment and its slice."""
    parts = [source["name"]]
    parts += [f"{k} {val}" for k, val in chosen.items() if val is not None]
    return "; ".join(parts)


def _normalized(df: pd.DataFrame, spec: dict) -> pd.DataFrame:
    """A table with a column for every setting: tables leave out those that do
    not vary within their experiment, the spec gives their single value."""
    out = df.copy()
    for column, key in (("language", "languages"), ("features", "features"), ("negatives", "negatives")):
        if column not in out.columns and len(spec.get(key, [])) == 1:
            out[column] = spec[key][0]
    if "fraction" not in out.columns and len(spec.get("fractions", [])) == 1:
        out["fraction"] = float(spec["fractions"][0])
    if "fraction" in out.columns:
        out["fraction"] = pd.to_numeric(out["fraction"]).round(6)
    return out


def _prefer(df: pd.DataFrame, **preferred) -> tuple[pd.DataFrame, dict]:
    """Narrow `df` to one value of each named column: the preferred one where the
    table has it, else its first. Returns the rows and the chosen values."""
    chosen = {}
    for column, want in preferred.items():
        if column not in df.columns or df.empty:
            continue
        values = sorted(df[column].dropna().astype(str).unique())
        pick = want if want in values else (values[0] if values else None)
        df = df[df[column].astype(str) == pick]
        chosen[column] = pick
    return df, chosen


def _at(df: pd.DataFrame, fraction: float) -> pd.DataFrame:
    return df[df["fraction"] == round(fraction, 6)] if "fraction" in df.columns else df.iloc[:0]


def _paired_row(paired: pd.DataFrame | None, reference: str, baseline: str) -> pd.Series | None:
    if paired is None or paired.empty:
        return None
    hit = paired[(paired["reference"] == reference) & (paired["baseline"] == baseline)]
    return hit.iloc[0] if len(hit) else None


def _from_paired(claim_id, section, claim, paper, source, settings, row, claimed_first=True) -> dict:
    """A comparison read from a paired table's row (reference - baseline); the
    claim may name the baseline first (the predefined classifier above UDM)."""
    sign = 1.0 if claimed_first else -1.0
    diff = sign * float(row["mean_difference"])
    lo, hi = sorted((sign * float(row["ci_low"]), sign * float(row["ci_high"])))
    a, b = (row["reference"], row["baseline"]) if claimed_first else (row["baseline"], row["reference"])
    fa, fb = (
        (row["mean_reference"], row["mean_baseline"])
        if claimed_first
        else (row["mean_baseline"], row["mean_reference"])
    )
    return _row(
        claim_id,
        section,
        claim,
        paper,
        dataset=source["dataset"],
        settings=f"{settings}; {int(row['n_concepts'])} concepts both evaluated",
        pipeline=f"{a} {_f(fa)} vs {b} {_f(fb)}",
        difference=diff,
        ci_low=lo,
        ci_high=hi,
        basis=PAIRED,
        verdict=v.interval_verdict(lo, hi),
    )


def _from_points(claim_id, section, claim, paper, source, settings, a, fa, b, fb) -> dict:
    diff = float(fa) - float(fb) if not (pd.isna(fa) or pd.isna(fb)) else math.nan
    return _row(
        claim_id,
        section,
        claim,
        paper,
        dataset=source["dataset"],
        settings=settings,
        pipeline=f"{a} {_f(fa)} vs {b} {_f(fb)}",
        difference=diff,
        basis=POINT,
        verdict=v.point_verdict(diff),
        reason=None if not math.isnan(diff) else "a figure is missing from the table",
    )


def _method_value(table: pd.DataFrame, label: str, column: str):
    hit = table[table["method"].astype(str) == label] if "method" in table.columns else table.iloc[:0]
    return float(hit.iloc[0][column]) if len(hit) and column in hit.columns else None


# ---------------------------------------------------------------- Table 1 and its section


def table1_claims(tables: dict, source: dict) -> list[dict]:
    spec = source["spec"]
    latent = reference_latent(spec.get("latent_dims", [])) if source["run"] else 50
    ref = f"udm-{latent}"
    claims = []
    for stat in ("mean", "min", "max"):
        for base in ("lr", "predefined"):
            claims.append((f"table1.{stat}.udm50_above_{base}", "table1", stat, "udm-50", base))
    for stat in ("mean", "min"):
        for other in ("udm-12", "udm-100"):
            claims.append((f"table1.{stat}.udm50_above_{other.replace('-', '')}", "table1", stat, "udm-50", other))
    for base in ("lr", "predefined"):
        claims.append((f"micro.udm50_above_{base}", "micro", "micro", "udm-50", base))
    for category, (_, best) in PER_CATEGORY.items():
        for other in (m for m in ("predefined", "lr", "udm-50") if m != best):
            claim_id = f"category.{category}.{best.replace('-', '')}_above_{other.replace('-', '')}"
            claims.append((claim_id, "category", category, best, other))

    rows = []
    for claim_id, section, stat, a, b in claims:
        paper_figs = _paper_figures(section, stat)
        claim = f"{_name(a)} above {_name(b)}" + (f" ({stat} F1)" if section == "table1" else "")
        if section == "micro":
            claim = f"{_name(a)} above {_name(b)} (micro-F1)"
        if section == "category":
            claim = f"{stat} concepts: {_name(a)} above {_name(b)} (mean F1)"
        paper = f"{a} {_f(paper_figs[a])} vs {b} {_f(paper_figs[b])}"
        if not source["run"]:
            rows.append(_absent(claim_id, section, claim, paper, source["reason"], source))
            continue
        # the pipeline's reference latent stands in for 50; the latent sweep needs the sizes themselves
        pa, pb = (ref if m == "udm-50" else m for m in (a, b))
        rows.append(_table1_row(tables, source, claim_id, section, stat, claim, paper, pa, pb))
    rows.append(
        _absent(
            "few_labelled.udm50_above_lr",
            "few",
            "UDM above category-free LR for concepts with few labelled examples",
            "Fig. 2: density of F1 against labelled examples (no figure in the text)",
            "no table gives F1 by a concept's number of labelled examples; the figure "
            f"results/{source['dataset'] or '<dataset>'}/figures/{source['name'] or '<experiment>'}"
            "_f1_vs_labelled_examples.png shows it",
            source,
        )
    )
    return rows


def _name(label: str) -> str:
    return {"lr": "category-free LR", "predefined": "predefined category"}.get(label, label.upper())


def _paper_figures(section: str, stat: str) -> dict:
    if section == "table1":
        return {m: figs[STATS[stat]] for m, figs in TABLE1.items()}
    if section == "micro":
        return MICRO_F1
    return PER_CATEGORY[stat][0]


def _table1_row(tables, source, claim_id, section, stat, claim, paper, a, b) -> dict:
    spec = source["spec"]
    prefer = dict(language="en", features="kernel", negatives="pvdm")  # the paper's Table 1 slice
    table, chosen = _prefer(_normalized(tables["table1"], spec), **prefer)
    data = ", ".join(TrainingFraction.of(f).column for f in spec.get("fractions", []))
    base = _settings(source, **chosen, data=data)
    labels = set(table["method"].astype(str))
    if a not in labels or b not in labels:
        missing = a if a not in labels else b
        return _absent(claim_id, section, claim, paper, f"{missing} is not in {source['name']}'s table", source)
    if section == "table1" and stat == "mean":
        paired, _ = _prefer(_normalized(tables["table1_paired"], spec), **prefer)
        row = _paired_row(paired, a, b)
        if row is not None:
            return _from_paired(claim_id, section, claim, paper, source, base, row)
    if section == "category":
        table, _ = _prefer(_normalized(tables["table1_per_category"], spec), **prefer)
        column, n_column = f"{stat}_f1", f"{stat}_n"
        n = _method_value(table, a, n_column)
        settings = f"{base}; {int(n)} {stat} concepts" if n is not None else base
        return _from_points(
            claim_id, section, claim, paper, source, settings, a, _method_value(table, a, column), b,
            _method_value(table, b, column),
        )  # fmt: skip
    column = {"micro": "micro_f1"}.get(section, f"{stat}_f1")
    n = _method_value(table, a, "n_concepts")
    settings = f"{base}; {int(n)} concepts of the headline table" if n is not None else base
    return _from_points(
        claim_id, section, claim, paper, source, settings, a, _method_value(table, a, column), b,
        _method_value(table, b, column),
    )  # fmt: skip


# ---------------------------------------------------------------- CNN features, low resource


def cnn_minimum_claims(tables: dict, source: dict) -> list[dict]:
    claim_id, claim = "cnn.udm_min_above_lr", "with CNN features, UDM's minimum concept F1 above the CNN baseline's"
    if not source["run"]:
        return [_absent(claim_id, "cnn", claim, CNN_MINIMUM, source["reason"], source)]
    table = _normalized(tables["cnn_minimum"], source["spec"])
    cnn = sorted(f for f in table.get("features", pd.Series(dtype=str)).astype(str).unique() if "cnn" in f)
    if "min_f1" not in table.columns or not cnn:
        reason = f"{source['name']} has no minimum F1 with cnn features (a one-fraction experiment with cnn)"
        return [_absent(claim_id, "cnn", claim, CNN_MINIMUM, reason, source)]
    table, chosen = _prefer(table, features="cnn" if "cnn" in cnn else cnn[0], negatives="pvdm", language="en")
    ref = f"udm-{reference_latent(source['spec']['latent_dims'])}"
    fraction = TrainingFraction.of(source["spec"]["fractions"][0]).column
    settings = _settings(source, **chosen, data=fraction)
    return [
        _from_points(
            claim_id,
            "cnn",
            claim,
            CNN_MINIMUM,
            source,
            settings,
            ref,
            _method_value(table, ref, "min_f1"),
            "lr",
            _method_value(table, "lr", "min_f1"),
        )  # fmt: skip
    ]


def low_resource_claims(tables: dict, source: dict) -> list[dict]:
    rows = []
    floor_claim = f"at 10% training data, UDM's mean F1 at or above {LOW_RESOURCE_FLOOR}"
    paper = f"every UDM variant >= {LOW_RESOURCE_FLOOR}"
    if not source["run"]:
        rows.append(_absent("low.udm_floor_10", "low", floor_claim, paper, source["reason"], source))
        for pct in (10, 20):
            claim = f"at {pct}% training data, UDM above category-free LR"
            rows.append(_absent(f"low.udm_above_lr_{pct}", "low", claim, "UDM above the baselines", source["reason"]))
        return rows
    spec = source["spec"]
    main = _normalized(tables["low_resource"], spec)
    column = TrainingFraction.of(0.1).column
    udm = main[main["method"].astype(str).str.startswith("udm")]
    if column not in main.columns or udm.empty:
        rows.append(
            _absent("low.udm_floor_10", "low", floor_claim, paper, f"{source['name']} has no 10% UDM row", source)
        )
    for _, r in udm.sort_values(["features", "negatives"]).iterrows() if column in main.columns else []:
        value = float(r[column])
        rows.append(
            _row(
                f"low.udm_floor_10.{r['features']}.{r['negatives']}",
                "low",
                floor_claim,
                paper,
                dataset=source["dataset"],
                settings=_settings(source, features=r["features"], negatives=r["negatives"], data="10%")
                + f"; {int(r['n_concepts_min'])} concepts at every fraction",
                pipeline=f"{r['method']} {_f(value)}",
                difference=value - LOW_RESOURCE_FLOOR,
                basis=POINT,
                verdict=v.threshold_verdict(value, LOW_RESOURCE_FLOOR),
            )
        )
    paired = _normalized(tables["low_resource_paired"], spec)
    ref = f"udm-{reference_latent(spec['latent_dims'])}"
    for fraction in (0.1, 0.2):
        pct = TrainingFraction.of(fraction).column
        claim = f"at {pct} training data, UDM above category-free LR"
        part = _at(paired, fraction)
        part = part[(part["reference"] == ref) & (part["baseline"] == "lr")] if len(part) else part
        if part.empty:
            rows.append(
                _absent(f"low.udm_above_lr_{pct[:-1]}", "low", claim, "UDM above the baselines",
                        f"{source['name']} has no {pct} UDM-LR pair", source)
            )  # fmt: skip
        for _, r in part.sort_values(["features", "negatives"]).iterrows():
            settings = _settings(source, features=r["features"], negatives=r["negatives"], data=pct)
            rows.append(
                _from_paired(
                    f"low.udm_above_lr_{pct[:-1]}.{r['features']}.{r['negatives']}",
                    "low",
                    claim,
                    "UDM above the baselines (Fig. 3, no figure in the text)",
                    source,
                    settings,
                    r,
                )  # fmt: skip
            )
    return rows


# ---------------------------------------------------------------- other languages, 300 objects, hidden size


def multilingual_claims(tables: dict, source: dict) -> list[dict]:
    rows = []
    ready = source["run"]
    paired = _normalized(tables["multilingual_paired"], source["spec"]) if ready else None
    ref = f"udm-{reference_latent(source['spec']['latent_dims'])}" if ready else "udm-50"
    for language, figures in MULTILINGUAL.items():
        for i, fraction in enumerate(MULTILINGUAL_FRACTIONS):
            pct = TrainingFraction.of(fraction).column
            claim_id = f"multilingual.{language}.udm_above_lr_{pct[:-1]}"
            claim = f"{language}, {pct} training data: UDM above category-free LR"
            paper = f"udm {_f(figures['udm'][i])} vs lr {_f(figures['lr'][i])}"
            if not ready:
                rows.append(_absent(claim_id, "multilingual", claim, paper, source["reason"], source))
                continue
            part = _at(paired, fraction)
            part = part[(part["language"] == language) & (part["reference"] == ref) & (part["baseline"] == "lr")]
            part, chosen = _prefer(part, features="kernel", negatives="pvdm")
            if part.empty:
                reason = f"{source['name']} has no {language} UDM-LR pair at {pct}"
                rows.append(_absent(claim_id, "multilingual", claim, paper, reason, source))
                continue
            settings = _settings(source, language=language, **chosen, data=pct)
            rows.append(_from_paired(claim_id, "multilingual", claim, paper, source, settings, part.iloc[0]))
    return rows


def larger_claims(tables: dict, source: dict) -> list[dict]:
    claim_id, claim = "larger.udm_above_lr_10", "300 objects, 10% training data: UDM above the CNN baseline"
    paper = f"udm {_f(LARGER['udm'])} vs lr (NASNetLarge) {_f(LARGER['lr'])}"
    if not source["run"]:
        return [_absent(claim_id, "larger", claim, paper, source["reason"], source)]
    spec = source["spec"]
    part = _at(_normalized(tables["larger_paired"], spec), LARGER["fraction"])
    ref = f"udm-{reference_latent(spec['latent_dims'])}"
    part = part[(part["reference"] == ref) & (part["baseline"] == "lr")] if len(part) else part
    part, chosen = _prefer(part, features="cnn", negatives="pvdm", language="en")
    if part.empty:
        return [_absent(claim_id, "larger", claim, paper, f"{source['name']} has no 10% UDM-LR pair", source)]
    settings = _settings(source, **chosen, data="10%")
    return [_from_paired(claim_id, "larger", claim, paper, source, settings, part.iloc[0])]


def hidden_size_claims(tables: dict, source: dict) -> list[dict]:
    claim = f"VAE hidden size {HIDDEN_BEST} best of {HIDDEN_RANGE} (UDM mean F1)"
    paper = f"{HIDDEN_BEST} best of {HIDDEN_RANGE} (no figures in the text)"
    if not source["run"]:
        return [_absent("hidden.500_best", "hidden", claim, paper, source["reason"], source)]
    table = tables["sensitivity"]
    part = table[table["factor"] == "vae.hidden_units"].copy()
    part["size"] = pd.to_numeric(part["value"], errors="coerce")
    if part.empty or HIDDEN_BEST not in set(part["size"]):
        reason = f"study {source['name']} has no vae.hidden_units rows with {HIDDEN_BEST}"
        return [_absent("hidden.500_best", "hidden", claim, paper, reason, source)]
    part["fraction"] = pd.to_numeric(part["fraction"]).round(6)
    rows = []
    for (features, fraction), cell in part.groupby(["features", "fraction"], sort=True):
        best = cell[cell["size"] == HIDDEN_BEST]
        others = cell[cell["size"] != HIDDEN_BEST]
        if best.empty or others.empty:
            continue
        top = others.loc[others["udm_f1"].idxmax()]
        a, b = float(best.iloc[0]["udm_f1"]), float(top["udm_f1"])
        # separate VAE runs: a difference within their seed noise is level
        noise = v.SEED_NOISE * max(float(best.iloc[0]["udm_seed_sd"]), float(top["udm_seed_sd"]))
        pct = TrainingFraction.of(fraction).column
        rows.append(
            _row(
                f"hidden.500_best.{features}.{pct[:-1]}",
                "hidden",
                claim,
                paper,
                dataset=source["dataset"],
                settings=_settings(source, features=features, data=pct)
                + f"; UDM-50 in separate runs, {int(best.iloc[0]['n_concepts'])} concepts",
                pipeline=f"{HIDDEN_BEST} {_f(a)} vs best other ({int(top['size'])}) {_f(b)}; seed noise {_f(noise)}",
                difference=a - b,
                basis=POINT,
                verdict=v.point_verdict(a - b, tolerance=noise),
            )
        )
    return rows


# ---------------------------------------------------------------- the table


def claim_rows(tables: dict[str, pd.DataFrame], sources: dict[str, dict]) -> pd.DataFrame:
    """Every claim's row, in the paper's order."""
    rows = (
        table1_claims(tables, sources["table1"])
        + cnn_minimum_claims(tables, sources["cnn_minimum"])
        + low_resource_claims(tables, sources["low_resource"])
        + multilingual_claims(tables, sources["multilingual"])
        + larger_claims(tables, sources["larger"])
        + hidden_size_claims(tables, sources["sensitivity"])
    )
    df = pd.DataFrame(rows, columns=COLUMNS)
    for column in ("difference", "ci_low", "ci_high"):
        df[column] = pd.to_numeric(df[column]).astype(float)
    return df


def verdict_counts(df: pd.DataFrame) -> dict[str, int]:
    counts = df["verdict"].value_counts()
    return {name: int(counts.get(name, 0)) for name in v.VERDICTS}


def notes(df: pd.DataFrame) -> list[str]:
    counts = verdict_counts(df)
    return [
        "verdicts: " + ", ".join(f"{n} {name}" for name, n in counts.items()) + f" of {len(df)} claims",
        *v.RULES,
        "paper: the figures of the paper's text and tables (constants); pipeline: read from this run's tables "
        "(results/<dataset>/tables/<experiment>*.csv, named by the settings column); difference: claimed minus other "
        "(for a threshold: figure minus threshold)",
        "UDM's figures are at the experiment's reference latent size (50 where it runs) unless the claim names one",
        "docs/claims.md: how to read it, and how to point the claims at your own experiments (config claims)",
    ]
