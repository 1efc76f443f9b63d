"""The VAE's Adam step: torch.optim.Adam(fused=True) against udm's FusedAdam.

Both run the same fused update; FusedAdam skips Optimizer.step's per-step
Python bookkeeping.  Trains one VAE per (shape, optimizer) in this process on
one thread, alternating the two optimizers, and prints the seconds per VAE and
whether the trained weights are identical.  Asserts nothing.

    python perf/vae_optimizer.py [--epochs 50] [--repeat 3]

The shapes are the pipeline's: the UW-300 shape's 51 features on 1,125
training images, the default dataset's kernel features (703 on 540) and the
large dataset's CNN features (1,280 on 1,125); latent size 50.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))

from udm.models.embedding.vae import FusedAdam, init_vae, set_torch_determinism, train_epoch  # noqa: E402

SHAPES = {"UW-300 (51 features)": (1125, 51), "kernel (703)": (540, 703), "large CNN (1,280)": (1125, 1280)}
OPTIMIZERS = {
    "torch.optim.Adam(fused=True)": lambda params: torch.optim.Adam(params, lr=1e-3, fused=True),
    "FusedAdam": lambda params: FusedAdam(params, lr=1e-3),
}


def train(X: torch.Tensor, make_optimizer, epochs: int) -> tuple[float, list[torch.Tensor]]:
    """Seconds to train one VAE as fit_vae does, and its weights."""
    start = time.perf_counter()
    model = init_vae(X.shape[1], 50, 500, seed=3)
    generator = torch.Generator().manual_seed(3)
    optimizer = make_optimizer(model.parameters())
    for _ in range(epochs):
        train_epoch(model, optimizer, X, 64, generator)
    return time.perf_counter() - start, [p.detach() for p in model.parameters()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    set_torch_determinism(1)
    rng = np.random.default_rng(0)
    print(f"{'shape':22} {'optimizer':30} {'median s/VAE':>12} {'min':>6} {'max':>6}")
    for shape, (rows, cols) in SHAPES.items():
        X = torch.from_numpy(rng.standard_normal((rows, cols)).astype(np.float32))
        train(X, OPTIMIZERS["FusedAdam"], 1)  # warm up this shape's kernels
        seconds: dict[str, list[float]] = {name: [] for name in OPTIMIZERS}
        weights = {}
        for _ in range(args.repeat):
            for name, make in OPTIMIZERS.items():
                took, weights[name] = train(X, make, args.epochs)
                seconds[name].append(took)
        for name, s in seconds.items():
            print(f"{shape:22} {name:30} {statistics.median(s):12.2f} {min(s):6.2f} {max(s):6.2f}")
        a, b = weights.values()
        print(f"{shape:22} {'same weights bit for bit':30} {all(torch.equal(x, y) for x, y in zip(a, b))!s:>12}")


if __name__ == "__main__":
    main()
