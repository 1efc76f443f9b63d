"""The verdict of one of the paper's claims against the pipeline's figure.

The rules are written once, here, and quoted by docs/claims.md and by the claims
table's notes (`RULES`). A claim says a figure lies on one side of another (UDM
above LR) or of a threshold (at or above 0.65):

- with a paired 95% interval of the difference (claimed minus other, over the
  concepts both evaluated): *holds* where the interval lies on the claimed side
  of zero, *level* where it contains zero, *reversed* where it lies on the other
  side;
- with point figures only (a minimum or maximum over concepts, micro-F1, a mean
  per category, a threshold, figures from separate runs): *holds* / *reversed* by
  the side of the difference, *level* where the figures agree to 3 decimals (the
  precision the paper prints);
- UDM's figures from separate runs (a study's rows of VAE settings): level where
  the difference is within `SEED_NOISE` times the larger of the two rows' seed
  spreads (`udm_seed_sd`), since each VAE draw moves UDM by about that much;
- *not comparable* where the run has no figure for the claim, with the reason.
"""

from __future__ import annotations

import math

HOLDS = "holds"
LEVEL = "level"
REVERSED = "reversed"
NOT_COMPARABLE = "not comparable"
VERDICTS = (HOLDS, LEVEL, REVERSED, NOT_COMPARABLE)

# point figures this close are level: they agree to the paper's 3 decimals
POINT_TOLERANCE = 0.0005
# separate VAE runs: twice the larger seed spread is within their noise
SEED_NOISE = 2.0

RULES = (
    "paired basis: holds where the 95% interval of the difference (claimed minus other, "
    "paired over the concepts both evaluated) lies on the claimed side of zero, level where it "
    "contains zero, reversed where it lies on the other side",
    f"point basis (no interval: a minimum or maximum over concepts, micro-F1, a mean per category, a "
    f"threshold, figures of separate runs): holds or reversed by the side of the difference, level "
    f"where it is within {POINT_TOLERANCE} (the figures agree to the paper's 3 decimals)",
    f"UDM in separate runs (a study's VAE settings): level where the difference is within {SEED_NOISE:g} x the "
    "larger of the two rows' seed spread (udm_seed_sd)",
    "not comparable: the run has no figure for the claim; the reason column says why",
)


def _missing(*values) -> bool:
    return any(v is None or (isinstance(v, float) and math.isnan(v)) for v in values)


def interval_verdict(ci_low: float, ci_high: float) -> str:
    """Paired basis: the interval of (claimed - other)."""
    if _missing(ci_low, ci_high):
        return NOT_COMPARABLE
    if ci_low > 0:
        return HOLDS
    if ci_high < 0:
        return REVERSED
    return LEVEL


def point_verdict(difference: float, tolerance: float = POINT_TOLERANCE) -> str:
    """Point basis: the difference (claimed - other), or figure minus threshold;
    within `tolerance` (at least POINT_TOLERANCE) it is level."""
    if _missing(difference):
        return NOT_COMPARABLE
    tolerance = max(POINT_TOLERANCE, 0.0 if _missing(tolerance) else float(tolerance))
    if difference > tolerance:
        return HOLDS
    if difference < -tolerance:
        return REVERSED
    return LEVEL


def threshold_verdict(value: float, threshold: float) -> str:
    """'At or above `threshold`': level counts as holding (the claim includes equality)."""
    verdict = point_verdict(_difference(value, threshold))
    return HOLDS if verdict == LEVEL else verdict


def _difference(value: float, other: float) -> float:
    return math.nan if _missing(value, other) else float(value) - float(other)
