"""Does training the 4 fold VAEs of one job together pay off?  Prints figures only.

Compares, for the realistic workload (about 243 training rows; 703 / 1280 / 1983
features; 500 hidden units; latent 50), wall time of
  sequential - `udm.models.embedding.vae.fit_vae` once per fold, one after another;
  bmm        - the 4 models' weights stacked, every layer one `torch.baddbmm`,
               one backward and one fused Adam step for all four;
  vmap       - `torch.func.stack_module_state` + `vmap(grad(functional_call))`.
The stacked variants here assume equal batch counts (the best case for stacking;
real folds differ in size, which would need masking and a per-model Adam step).
Each timing is the minimum of `--repeats` runs, because other jobs may share the
machine.  Run from the repo root:  python perf/vae_stacking.py

`--convergence` instead prints training / held-out loss per epoch and CPU time per
VAE for a few batch sizes and learning rates: the figures behind the defaults in
`udm.models.embedding.pretraining.DEFAULT_PARAMS`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))

from udm.models.embedding.vae import (  # noqa: E402
    VAE,
    fit_vae,
    init_vae,
    per_example_loss,
    set_torch_determinism,
    train_epoch,
    vae_loss,
)

LAYERS = ("fc1", "fc_mu", "fc_logvar", "fc3", "fc4")


def workload(n_rows: int, n_features: int, seed: int = 0) -> np.ndarray:
    """Clustered low-rank data plus noise, standardized: 18 classes like the real set."""
    r = np.random.default_rng(seed)
    cls = r.integers(0, 18, n_rows)
    centres, mixing = r.normal(size=(18, 20)), r.normal(size=(20, n_features))
    X = (centres[cls] + 0.3 * r.normal(size=(n_rows, 20))) @ mixing + r.normal(size=(n_rows, n_features))
    X = (X - X.mean(0)) / X.std(0)
    return X.astype(np.float32)


def sequential(X, seeds, latent, hidden, epochs, batch, lr, threads):
    for s in seeds:
        fit_vae(
            X,
            latent_dim=latent,
            hidden_units=hidden,
            epochs=epochs,
            batch_size=batch,
            learning_rate=lr,
            seed=s,
            threads=threads,
        )


def stacked_bmm(X, seeds, latent, hidden, epochs, batch, lr, threads):
    set_torch_determinism(threads)
    models = [init_vae(X.shape[1], latent, hidden, s) for s in seeds]
    P = {}
    for name in LAYERS:
        P[name + ".w"] = torch.stack([getattr(m, name).weight.detach().T for m in models]).contiguous().requires_grad_()
        P[name + ".b"] = (
            torch.stack([getattr(m, name).bias.detach()[None] for m in models]).contiguous().requires_grad_()
        )
    opt = torch.optim.Adam(list(P.values()), lr=lr, fused=True)
    gens = [torch.Generator().manual_seed(s) for s in seeds]
    Xt = torch.from_numpy(X)

    def lin(x, name):
        return torch.baddbmm(P[name + ".b"], x, P[name + ".w"])

    for _ in range(epochs):
        orders = [torch.randperm(len(X), generator=g).split(batch) for g in gens]
        for k in range(len(orders[0])):
            xb = torch.stack([Xt[o[k]] for o in orders])
            h = torch.relu(lin(xb, "fc1"))
            mu, logvar = lin(h, "fc_mu"), lin(h, "fc_logvar")
            eps = torch.stack([torch.randn(mu.shape[1:], generator=g) for g in gens])
            recon = lin(torch.relu(lin(mu + eps * torch.exp(0.5 * logvar), "fc3")), "fc4")
            loss = per_example_loss(recon, xb, mu, logvar).mean(dim=1).sum()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()


def stacked_vmap(X, seeds, latent, hidden, epochs, batch, lr, threads):
    from torch.func import functional_call, grad, stack_module_state, vmap

    set_torch_determinism(threads)
    models = [init_vae(X.shape[1], latent, hidden, s) for s in seeds]
    params, _ = stack_module_state(models)
    params = {k: v.detach().requires_grad_(False) for k, v in params.items()}
    base = _NoiseGiven(X.shape[1], latent, hidden).to("meta")
    opt = torch.optim.Adam(list(params.values()), lr=lr, fused=True)
    gens = [torch.Generator().manual_seed(s) for s in seeds]
    Xt = torch.from_numpy(X)

    def loss_one(p, xb, eps):
        mu, logvar, recon = functional_call(base, p, (xb, eps))
        return per_example_loss(recon, xb, mu, logvar).mean()

    grad_all = vmap(grad(loss_one))
    for _ in range(epochs):
        orders = [torch.randperm(len(X), generator=g).split(batch) for g in gens]
        for k in range(len(orders[0])):
            xb = torch.stack([Xt[o[k]] for o in orders])
            eps = torch.stack([torch.randn(len(o[k]), latent, generator=g) for o, g in zip(orders, gens)])
            grads = grad_all(params, xb, eps)
            for key, p in params.items():
                p.grad = grads[key]
            opt.step()


class _NoiseGiven(VAE):
    """forward with the noise passed in: vmap cannot draw from per-model generators."""

    def forward(self, x, eps):
        mu, logvar = self.encode(x)
        return mu, logvar, self.decode(mu + eps * torch.exp(0.5 * logvar))


def best_time(fn, repeats, *args) -> tuple[float, float]:
    """(min wall time, min process CPU time): CPU time is less disturbed by other
    jobs on a shared machine, wall time shows what two threads buy."""
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn(*args)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return min(wall), min(cpu)


def convergence(features: list[int], rows: int, latent: int, epochs: int) -> None:
    """Loss per epoch of the same loop as fit_vae, plus a held-out loss
    (80 rows of the same distribution, encoder mean decoded: no sampling)."""
    set_torch_determinism(1)
    checkpoints = [e for e in (1, 5, 10, 20, 30, 40, 50, 60, 80, 100, 150, 200) if e <= epochs]
    print(f"train / held-out loss at epochs {checkpoints}; {rows} training rows, latent {latent}, 1 thread")
    for d in features:
        X = torch.from_numpy(workload(rows + 80, d))
        train, held_out = X[:rows], X[rows:]
        for batch, lr in ((32, 1e-3), (64, 1e-3), (64, 2e-3), (128, 3e-3)):
            model = init_vae(d, latent, 500, 1)
            gen = torch.Generator().manual_seed(1)
            opt = torch.optim.Adam(model.parameters(), lr=lr, fused=True)
            cells, cpu = [], 0.0
            for epoch in range(1, epochs + 1):
                c = time.process_time()
                train_loss = train_epoch(model, opt, train, batch, gen)
                cpu += time.process_time() - c
                if epoch in checkpoints:
                    with torch.no_grad():
                        mu, logvar = model.encode(held_out)
                        held = float(vae_loss(model.decode(mu), held_out, mu, logvar))
                    cells.append(f"{train_loss:.0f}/{held:.0f}")
            print(
                f"d={d} batch={batch} lr={lr:g}: {cpu / epochs * 1e3:.0f} ms/epoch cpu | " + " ".join(cells), flush=True
            )


def _load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--features", type=int, nargs="+", default=[703, 1280, 1983])
    ap.add_argument("--rows", type=int, default=243)
    ap.add_argument("--models", type=int, default=4)
    ap.add_argument("--latent", type=int, default=50)
    ap.add_argument("--epochs", type=int, default=None, help="default 10 (timings), 100 (--convergence)")
    ap.add_argument("--batch-size", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--convergence", action="store_true", help="print loss curves instead of timings")
    a = ap.parse_args()
    if a.convergence:
        convergence(a.features, a.rows, a.latent, a.epochs or 100)
        return
    a.epochs = a.epochs or 10
    seeds = list(range(a.models))
    print(f"{a.models} VAEs x {a.epochs} epochs, {a.rows} rows, latent {a.latent}, 500 hidden; min of {a.repeats}")
    print(f"load average before: {_load()}")
    print("wall s (cpu s) per set of models; speed-up = sequential / stacked, on wall (cpu)")
    print(
        f"{'threads':>7} {'features':>8} {'batch':>5} {'sequential':>14} {'bmm':>14} {'vmap':>14} {'bmm x':>12} {'vmap x':>12}"
    )
    for threads in a.threads:
        for d in a.features:
            X = workload(a.rows, d)
            for batch in a.batch_size:
                args = (X, seeds, a.latent, 500, a.epochs, batch, 1e-3, threads)
                for fn in (sequential, stacked_bmm, stacked_vmap):  # warm-up: lazy init, allocator
                    fn(X, seeds, a.latent, 500, 1, batch, 1e-3, threads)
                ts = best_time(sequential, a.repeats, *args)
                tb = best_time(stacked_bmm, a.repeats, *args)
                tv = best_time(stacked_vmap, a.repeats, *args)
                cells = [f"{w:6.2f} ({c:5.2f})" for w, c in (ts, tb, tv)]
                gains = [f"{ts[0] / x[0]:4.2f} ({ts[1] / x[1]:4.2f})" for x in (tb, tv)]
                print(
                    f"{threads:>7} {d:>8} {batch:>5} "
                    + " ".join(f"{c:>14}" for c in cells)
                    + " "
                    + " ".join(f"{g:>12}" for g in gains),
                    flush=True,
                )
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
