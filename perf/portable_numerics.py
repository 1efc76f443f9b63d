"""What `numerics.portable` costs and buys: the VAE, the CNN features, the
classifier solver and PV-DM under different numeric platforms, each in its own
process (the libraries read these variables when they load).

Another CPU is simulated on this one by capping its instruction sets (MKL,
oneDNN, torch's own kernels, OpenBLAS, numba's target) one step below the host's
AVX2.  For every setting it prints the seconds of each stage and whether each
output is bit-identical to the host's default run (else the largest absolute
difference).  Asserts nothing.

    python perf/portable_numerics.py [--repeat 2] [--epochs 50] [--images 16] [--settings "host default;host, portable"]

The shapes are the pipeline's: the default dataset's kernel features (703
features on 540 training images, latent size 50) for the VAE, EfficientNet-Lite0
on 224 x 224 images (made here: smooth random colour fields) for the CNN, one
fold's classifiers (40 concepts on 240 rows of 100 features) for the solver,
and 72 Spanish-sized documents for PV-DM.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"
sys.path.insert(0, str(SCRIPTS))

from udm.core.platform import PORTABLE_ENV, cpu_info, portable_env  # noqa: E402

# a CPU one step below this one: AVX without AVX2/FMA (Sandy Bridge)
CAPPED_AVX = {
    "MKL_ENABLE_INSTRUCTIONS": "AVX",
    "ONEDNN_MAX_CPU_ISA": "AVX",
    "ATEN_CPU_CAPABILITY": "default",
    "OPENBLAS_CORETYPE": "Sandybridge",
    "NUMBA_CPU_NAME": "sandybridge",
    "NUMBA_CPU_FEATURES": "",
}
# two steps below: SSE4.2 only (Nehalem)
CAPPED_SSE = {
    "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
    "ONEDNN_MAX_CPU_ISA": "SSE41",
    "ATEN_CPU_CAPABILITY": "default",
    "OPENBLAS_CORETYPE": "Nehalem",
    "NUMBA_CPU_NAME": "nehalem",
    "NUMBA_CPU_FEATURES": "",
}
# this CPU pinned to the capped CPU's path: what the switch does on a bigger CPU
# (an AVX-512 one pinned to AVX2), one step lower, where this CPU can show it
PINNED_AVX = {
    "MKL_CBWR": "AVX",
    "ONEDNN_MAX_CPU_ISA": "AVX",
    "ATEN_CPU_CAPABILITY": "default",
    "OPENBLAS_CORETYPE": "Sandybridge",
    "NUMBA_CPU_NAME": "sandybridge",
    "NUMBA_CPU_FEATURES": "",
}
SETTINGS = {
    "host default": {},
    "host, portable": portable_env(cpu_info()),
    "capped AVX": CAPPED_AVX,
    "capped SSE4.2": CAPPED_SSE,
    "host, pinned AVX": PINNED_AVX,
    "capped AVX, pinned AVX": {**CAPPED_AVX, "MKL_CBWR": "AVX"},
}
STAGES = ("vae", "cnn", "solver", "pvdm")


def probe(out_dir: Path, epochs: int, n_images: int) -> dict[str, float]:
    """Run every stage in this process; save its outputs; return its seconds."""
    import torch

    from udm.models.embedding.vae import embed, fit_vae

    torch.set_num_threads(1)
    seconds = {}
    rng = np.random.default_rng(0)
    X = rng.standard_normal((540, 703)).astype(np.float32)
    start = time.perf_counter()
    model, _ = fit_vae(X, latent_dim=50, epochs=epochs, batch_size=64, learning_rate=1e-3, seed=1)
    seconds["vae"] = time.perf_counter() - start
    np.save(out_dir / "vae.npy", embed(model, X))

    import cv2
    import pandas as pd

    from udm.features.cnn import extract_cnn_features

    image_dir = out_dir / "images"
    image_dir.mkdir()
    rows = []
    for i in range(n_images):
        field = cv2.resize(rng.integers(0, 256, (6, 6, 3), dtype=np.uint8), (180, 240), interpolation=cv2.INTER_CUBIC)
        path = image_dir / f"img_{i:03d}.png"
        cv2.imwrite(str(path), field)
        rows.append({"image_id": f"img_{i:03d}", "instance_id": f"i{i}", "rgb_path": str(path), "depth_path": None})
    start = time.perf_counter()
    features, _ = extract_cnn_features(pd.DataFrame(rows))
    seconds["cnn"] = time.perf_counter() - start
    np.save(out_dir / "cnn.npy", features.filter(like="cnn__").to_numpy())

    from udm.models.solvers.logistic import fit_logistic_batched

    Xs = rng.standard_normal((240, 100))
    Y = (rng.random((40, 240)) < 0.3).astype(float)
    Y[:, 0], Y[:, 1] = 1.0, 0.0
    start = time.perf_counter()
    coef, intercept = fit_logistic_batched(Xs, Y, np.ones_like(Y), C=1.0)
    seconds["solver"] = time.perf_counter() - start
    np.save(out_dir / "solver.npy", np.column_stack([coef, intercept]))

    from udm.text.pvdm import train_paragraph_vectors

    vocab = [f"w{i}" for i in range(300)]
    docs = [
        {"description_id": f"d{i}_{j}", "instance_id": f"inst{i:02d}", "tokens": list(rng.choice(vocab, 8))}
        for i in range(72)
        for j in range(5)
    ]
    tokens = pd.DataFrame(docs)
    start = time.perf_counter()
    vectors = train_paragraph_vectors(tokens, sorted(tokens["instance_id"].unique()), seed=3)
    seconds["pvdm"] = time.perf_counter() - start
    np.save(out_dir / "pvdm.npy", np.stack(vectors["vector"].to_numpy()))
    return seconds


def run_setting(env_update: dict[str, str], out_dir: Path, args) -> dict[str, float]:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in PORTABLE_ENV and k not in CAPPED_AVX and k != "MKL_ENABLE_INSTRUCTIONS"
    }
    env.update(env_update)
    env.update({"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0"})
    # a private numba cache: each target compiles its own solver, as the switch keys it
    env["NUMBA_CACHE_DIR"] = str(out_dir.parent / "numba-cache")
    cmd = [
        sys.executable,
        __file__,
        "--probe",
        str(out_dir),
        "--epochs",
        str(args.epochs),
        "--images",
        str(args.images),
    ]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if done.returncode:
        raise SystemExit(f"probe failed for {env_update}:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def compare(a: Path, b: Path, stage: str) -> str:
    x, y = np.load(a / f"{stage}.npy"), np.load(b / f"{stage}.npy")
    if x.shape == y.shape and x.tobytes() == y.tobytes():
        return "identical"
    return f"max |diff| {np.abs(x.astype(float) - y.astype(float)).max():.1e}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--epochs", type=int, default=50)
    parser.add_argument("--images", type=int, default=16)
    parser.add_argument(
        "--settings", default=";".join(SETTINGS), help="the settings to run, ';'-separated (default: all)"
    )
    parser.add_argument("--probe", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.probe:
        print(json.dumps(probe(args.probe, args.epochs, args.images)))
        return
    cpu = cpu_info()
    print(f"CPU: {cpu['model']}; vector extensions: {', '.join(cpu['vector_extensions'])}")
    print(f"VAE: {args.epochs} epochs, 540 x 703, latent 50; CNN: {args.images} images; one thread each\n")
    with tempfile.TemporaryDirectory() as tmp:
        chosen = {name: SETTINGS[name] for name in args.settings.split(";")}
        dirs, times = {}, {name: {s: [] for s in STAGES} for name in chosen}
        for r in range(args.repeat):
            for name, env in chosen.items():  # interleaved: load drifts hit every setting alike
                out = Path(tmp) / f"{r}-{name.replace(' ', '_').replace(',', '')}"
                out.mkdir()
                for stage, s in run_setting(env, out, args).items():
                    times[name][stage].append(s)
                dirs.setdefault(name, out)
        base = dirs["host default"]
        print(
            f"{'setting':22s}"
            + "".join(f"{s + ' s':>10s}" for s in STAGES)
            + "   vs host default: "
            + ", ".join(STAGES)
        )
        for name in chosen:
            cells = "".join(f"{min(times[name][s]):10.2f}" for s in STAGES)
            same = "; ".join(f"{s} {compare(base, dirs[name], s)}" for s in STAGES)
            print(f"{name:22s}{cells}   {same}")
        for a, b in (("host, pinned AVX", "capped AVX, pinned AVX"), ("host, pinned AVX", "capped AVX")):
            if a not in dirs or b not in dirs:
                continue
            same = "; ".join(f"{s} {compare(dirs[a], dirs[b], s)}" for s in STAGES)
            print(f"\n{a} vs {b}: {same}")
        print(f"(seconds: best of {args.repeat}; the solver's first run includes numba's compile for its target)")


if __name__ == "__main__":
    main()
