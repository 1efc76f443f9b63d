"""Measure each method's spread under a platform-sized perturbation: the tables
of two runs of the same config that differ by one library's code path, cell by
cell, in changed test trials, pooled per experiment, method, feature set and
study setting.  `.ci/compare_results.py` reads the result (.ci/platform_noise.json)
as the cross-platform tolerance of those cells (Z_NOISE times the spread).

    # the reference: a normal run (e.g. the committed tables); the perturbed run:
    # OpenCV on its SSE4 path, every other library pinned as numerics.portable pins it
    OPENCV_CPU_DISABLE=AVX2,FMA3,AVX,FP16 MKL_CBWR=AVX2 ONEDNN_MAX_CPU_ISA=AVX2 ATEN_CPU_CAPABILITY=avx2 \\
      OPENBLAS_CORETYPE=Haswell NUMBA_CPU_NAME=haswell NUMBA_CPU_FEATURES= \\
      snakemake --cores 2 --directory <perturbed> --configfile <studies...> no_pins.yaml --config 'run_studies=[...]'
    python perf/platform_noise.py results <perturbed>/results --configfile <studies...> [--out .ci/platform_noise.json]

(no_pins.yaml sets `numerics.portable: false`, so the run keeps the variables
given.)  The perturbation changes the images' pixels (the renderer's blurs, the
image resizes) by a last bit here and there: what another CPU's dispatch does.
Every method downstream sees it through its inputs, as it would see another
CPU's.  The spread of a group is the root mean square of its cells' deviations
with one changed trial as a prior observation, so a group the perturbation left
alone still allows the smallest change another platform can make.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("compare_results", ROOT / ".ci" / "compare_results.py")
compare_results = importlib.util.module_from_spec(_spec)
sys.modules["compare_results"] = compare_results
_spec.loader.exec_module(compare_results)

KEY_COLUMNS = ("latent_dim", "fraction", "value")


def cell_deviations(reference: Path, perturbed: Path, settings) -> dict[str, list[float]]:
    """noise group -> each checked cell's deviation, in changed test trials."""
    trials = settings.n_trials * settings.n_folds
    groups: dict[str, list[float]] = defaultdict(list)
    for old_path in sorted(reference.glob("*/tables/*.csv")):
        new_path = perturbed / old_path.relative_to(reference)
        if not new_path.exists():
            continue
        old, new = pd.read_csv(old_path), pd.read_csv(new_path)
        if list(old.columns) != list(new.columns) or old.shape != new.shape:
            continue
        experiment = compare_results.experiment_of(old_path.stem)
        features = settings.experiment_features.get(experiment, ["cnn"])
        for col in old.columns:
            if compare_results.is_count(col) or col in KEY_COLUMNS or col in compare_results.NOISE_COLUMNS:
                continue
            if not all(
                pd.api.types.is_numeric_dtype(c) and not pd.api.types.is_bool_dtype(c) for c in (old[col], new[col])
            ):
                continue
            for i, (x, y) in enumerate(zip(old[col].to_numpy(float), new[col].to_numpy(float))):
                if np.isnan(x) or np.isnan(y):
                    continue
                n_cell = compare_results._concepts(old, i, col)
                group = compare_results.noise_group(experiment, old.iloc[i], col, features)
                groups[group].append(abs(x - y) * trials * n_cell)
    return groups


def spreads(groups: dict[str, list[float]]) -> dict[str, dict]:
    out = {}
    for group, values in sorted(groups.items()):
        v = np.asarray(values)
        out[group] = {
            "rms_trials": round(math.sqrt((float(np.sum(v**2)) + 1.0) / (len(v) + 1)), 3),
            "max_trials": round(float(v.max()), 3),
            "cells": len(v),
            "moved": int((v > 1e-6).sum()),
        }
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reference", type=Path, help="the reference run's results/ folder")
    parser.add_argument("perturbed", type=Path, help="the perturbed run's results/ folder")
    parser.add_argument("--configfile", type=Path, nargs="*", default=[], help="the runs' --configfile files")
    parser.add_argument("--out", type=Path, help="write the JSON here (else print only)")
    parser.add_argument("--perturbation", default="OpenCV on its SSE4 path (OPENCV_CPU_DISABLE=AVX2,FMA3,AVX,FP16)")
    args = parser.parse_args(argv)
    settings = compare_results.Settings.from_config(*args.configfile)
    groups = spreads(cell_deviations(args.reference, args.perturbed, settings))
    print(f"{'group':<70} {'cells':>5} {'moved':>5} {'rms':>7} {'max':>7}  (changed trials)")
    for group, g in groups.items():
        print(f"{group:<70} {g['cells']:>5} {g['moved']:>5} {g['rms_trials']:>7.2f} {g['max_trials']:>7.2f}")
    if args.out:
        record = {"perturbation": args.perturbation, "z": compare_results.Z_NOISE, "groups": groups}
        args.out.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"wrote {args.out}: {len(groups)} groups")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
