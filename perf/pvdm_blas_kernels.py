"""Which PV-DM negatives change with OpenBLAS's kernels (gensim's Doc2Vec runs
its inner loops on scipy's BLAS, whose kernels OpenBLAS picks by CPU).

Trains one language's PV-DM and selects its negatives at one training fraction,
as rule select_negatives does, once per OPENBLAS_CORETYPE (each in its own
process), and prints the paragraph vectors' largest difference and the
(fold, concept, instance) selections that changed against the host's kernels.
Asserts nothing.  Needs a finished run's tokens, descriptions and folds:

    python perf/pvdm_blas_kernels.py [--results results/synthetic] [--lang es] [--fraction 0.7]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
CORETYPES = ("host", "Haswell", "Sandybridge", "Nehalem")


def probe(results: Path, lang: str, fraction: float, out: Path) -> None:
    import yaml
    from snakemake.utils import validate

    from udm.core.artifacts import read_table
    from udm.core.workers import in_process
    from udm.text.negatives import labels_and_negatives_by_fraction

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    validate(config, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"))
    tokens = read_table(results / "tokens" / f"{lang}.parquet", "tokens")
    descriptions = read_table(results / "dataset" / "descriptions.parquet", "descriptions")
    folds = read_table(results / "dataset" / "folds.parquet", "folds")
    ((_, negatives, vectors),) = labels_and_negatives_by_fraction(
        tokens,
        folds,
        descriptions[descriptions["language"] == lang],
        [fraction],
        config["seed"],
        label_params=config["labels"],
        pvdm_params=config["negatives"]["pvdm"],
        keep_fraction=config["negatives"]["keep_fraction"],
        strategies=["pvdm"],
        map_units=in_process,
    )
    np.save(out / "vectors.npy", np.stack(vectors["vector"].to_numpy()))
    negatives.drop(columns="similarity").to_parquet(out / "negatives.parquet")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path("results/synthetic"))
    parser.add_argument("--lang", default="es")
    parser.add_argument("--fraction", type=float, default=0.7)
    parser.add_argument("--probe", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.probe:
        probe(args.results, args.lang, args.fraction, args.probe)
        return
    keys = ["fold", "strategy", "concept", "instance_id"]
    with tempfile.TemporaryDirectory() as tmp:
        for coretype in CORETYPES:
            env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
            env.update({"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0"})
            if coretype != "host":
                env["OPENBLAS_CORETYPE"] = coretype
            out = Path(tmp) / coretype
            out.mkdir()
            cmd = [sys.executable, __file__, "--probe", str(out), "--results", str(args.results)]
            subprocess.run(cmd + ["--lang", args.lang, "--fraction", str(args.fraction)], env=env, check=True)
        base = Path(tmp) / "host"
        a = pd.read_parquet(base / "negatives.parquet")
        print(f"PV-DM {args.lang} at {args.fraction:.0%}: {len(a)} candidate negatives; against the host's kernels:")
        for coretype in CORETYPES[1:]:
            other = Path(tmp) / coretype
            diff = np.abs(np.load(base / "vectors.npy") - np.load(other / "vectors.npy")).max()
            m = a.merge(pd.read_parquet(other / "negatives.parquet"), on=keys, suffixes=("", "_other"))
            changed = m[m["selected"] != m["selected_other"]]
            where = sorted({(int(f), c) for f, c in zip(changed["fold"], changed["concept"])})
            print(f"  {coretype:12s} vectors max |diff| {diff:.1e}; {len(changed)} selections changed in {where}")


if __name__ == "__main__":
    main()
