"""Compare regenerated tables with the committed ones, numerically.

Usage: python .ci/compare_results.py <committed results dir> <regenerated results dir>
The pipeline is deterministic, so any difference is a bug or an uncommitted result.
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd

TOLERANCE = 1e-9


def compare(committed: Path, regenerated: Path) -> list[str]:
    problems = []
    tables = sorted(committed.glob("*/tables/*.csv"))
    if not tables:
        return ["no committed tables found under " + str(committed)]
    for old_path in tables:
        rel = old_path.relative_to(committed)
        new_path = regenerated / rel
        if not new_path.exists():
            problems.append(f"{rel}: not regenerated")
            continue
        old, new = pd.read_csv(old_path), pd.read_csv(new_path)
        if list(old.columns) != list(new.columns) or old.shape != new.shape:
            problems.append(
                f"{rel}: shape/columns changed {old.shape} {list(old.columns)} -> {new.shape} {list(new.columns)}"
            )
            continue
        for col in old.columns:
            a, b = old[col], new[col]
            if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
                same = np.isclose(a.to_numpy(float), b.to_numpy(float), atol=TOLERANCE, rtol=0, equal_nan=True)
            else:
                same = (a.astype(object).fillna("").astype(str) == b.astype(object).fillna("").astype(str)).to_numpy()
            if not same.all():
                row = int(np.flatnonzero(~same)[0])
                problems.append(f"{rel}: column {col!r} row {row}: {a.iloc[row]!r} -> {b.iloc[row]!r}")
    for fig in sorted(committed.glob("*/figures/*")):
        if not (regenerated / fig.relative_to(committed)).exists():
            problems.append(f"{fig.relative_to(committed)}: figure not regenerated")
    return problems


if __name__ == "__main__":
    problems = compare(Path(sys.argv[1]), Path(sys.argv[2]))
    for p in problems:
        print("DIFFERS:", p)
    n = len(list(Path(sys.argv[1]).glob("*/tables/*.csv")))
    print(f"compared {n} tables: {'OK' if not problems else f'{len(problems)} differences'}")
    sys.exit(1 if problems else 0)
