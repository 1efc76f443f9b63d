"""Numeric fingerprints: a digest of small fixed computations of every numeric
stage, so two machines can tell which stage computes other bits.

Library code paths (what the platform record names) do not decide the bits on
their own: a kernel's blocking can follow the cache size, and a dispatcher can
pick a path no pin reaches.  So each stage runs a small computation with the
pipeline's own code on fixed, seeded inputs, and its output bytes are hashed.
Two machines whose digest of a stage is equal compute that stage's bits alike
on those inputs; `.ci/compare_results.py` then requires the tables the stage
feeds to be exact.

Each stage has parts (e.g. the VAE's matrix products at several inner sizes,
the solver's dual and primal paths), so a differing stage also says where.
The whole set takes a few seconds on one thread.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable

import numpy as np
import pandas as pd

# every stage a table can depend on, in pipeline order (STAGE_PARTS: its parts)
STAGES = ("render", "preprocess", "cnn", "kernel", "vae", "solver", "pvdm", "svm", "mlp")
DIGEST_CHARS = 12
# the feature widths the pipeline's VAEs and classifiers see (kernel, cnn, kernel+cnn)
WIDTHS = (703, 1280, 1983)
# inner sizes of the float32 matrix products (torch, MKL): a blocking that follows
# the cache splits the inner sum at one of these on one CPU and not on another
INNER_SIZES = (64, 256, 500, 703, 1024, 1280, 1983, 2048)
SEED = 20240521


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:DIGEST_CHARS]


def _rng(*parts) -> np.random.Generator:
    from udm.core.seeds import rng

    return rng(SEED, "fingerprint", *parts)


def _rendered_view() -> tuple[np.ndarray, np.ndarray]:
    """One synthetic view (BGR uint8, depth uint16) from the dataset's renderer."""
    from udm.data.synthetic.generate import instance_model
    from udm.data.synthetic.render import render_view, sample_view

    solids, radius, noise, albedo = instance_model("tomato", "red", SEED, "tomato_1")
    g = _rng("view")
    view = sample_view(g, (700.0, 900.0), (1100.0, 1400.0), 3.0, 0.05, 0.01)
    return render_view(solids, radius, albedo, noise, view, g, 128)


def render() -> dict[str, str]:
    bgr, depth = _rendered_view()
    return {"rgb": digest(bgr), "depth": digest(depth)}


def _network_inputs() -> np.ndarray:
    """Four CNN inputs: the rendered view, a non-square crop of it (padded), and
    two seeded noise images, preprocessed as the pipeline does."""
    from udm.features.cnn import preprocess

    bgr, _ = _rendered_view()
    g = _rng("cnn")
    noise = [g.integers(0, 256, (96, 112, 3), dtype=np.uint8), g.integers(0, 256, (300, 260, 3), dtype=np.uint8)]
    return np.stack([preprocess(bgr), preprocess(np.ascontiguousarray(bgr[10:110, :90])), *map(preprocess, noise)])


def preprocess() -> dict[str, str]:
    x = _network_inputs()
    return {"cubic": digest(x[:2]), "noise": digest(x[2:])}


def cnn() -> dict[str, str]:
    """The network on seeded inputs of its own (its bits alone: `network`, `single`,
    and the stem convolution), and on the rendered, preprocessed views (`pipeline`,
    which also moves when the renderer or the preprocessing does)."""
    import torch

    from udm.features.cnn import embed, load_model

    torch.set_num_threads(1)
    model = load_model()
    fixed = (_rng("cnn", "fixed").random((4, 3, 224, 224), dtype=np.float32) - 0.5) * 2
    with torch.inference_mode():
        stem = model._bn0(model._conv_stem(torch.from_numpy(fixed)))
    return {
        "stem": digest(stem.numpy()),
        "network": digest(embed(model, fixed)),
        "single": digest(embed(model, fixed[:1])),
        "pipeline": digest(embed(model, _network_inputs())),
    }


def _plain_view() -> tuple[np.ndarray, np.ndarray]:
    """A view made by exact arithmetic only (no renderer): a lit disc on a tilted
    wall, RGB uint8 and depth uint16 in mm."""
    rows, cols = np.mgrid[0:128, 0:128]
    r2 = (rows - 60) ** 2 + (cols - 66) ** 2
    disc = r2 < 40**2
    rgb = np.stack([120 + rows // 4, 110 + cols // 5, 100 + (rows + cols) // 8], -1).astype(np.uint8)
    rgb[disc] = np.stack([200 - r2[disc] // 20, 60 + rows[disc] // 3, 40 + cols[disc] // 4], -1).astype(np.uint8)
    depth = (1200 + rows * 2 - cols).astype(np.float64)
    depth[disc] = 800 - np.sqrt(40.0**2 - r2[disc]) * 3
    return rgb[..., ::-1].copy(), np.round(depth).astype(np.uint16)


def kernel() -> dict[str, str]:
    """Kernel features of the plain view (their bits alone) and of the rendered one."""
    import cv2

    from udm.features.kernel import view_features
    from udm.features.segment import View

    parts = {}
    for name, (bgr, depth) in (("plain", _plain_view()), ("rendered", _rendered_view())):
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0
        view = View(rgb=rgb, depth=depth.astype(np.float32), scale=1.0)
        for group, values in view_features(view, KERNEL_PARAMS, "fingerprint").items():
            parts[f"{name}_{group}"] = digest(values)
    return parts


# the kernel features' defaults (workflow/schemas/config.schema.yaml, features.kernel)
KERNEL_PARAMS = {
    "work_size": 128,
    "focal_length_px": 570.0,
    "depth_tolerance_mm": 30.0,
    "depth_edge_mm": 15.0,
    "min_object_fraction": 0.01,
}


def vae() -> dict[str, str]:
    import torch

    from udm.models.embedding.vae import embed, fit_vae, set_torch_determinism

    set_torch_determinism(1)
    g = torch.Generator().manual_seed(SEED)
    parts = {}
    for k in INNER_SIZES:  # one product, 64 x k times k x 500
        a, b = torch.rand(64, k, generator=g), torch.rand(k, 500, generator=g)
        parts[f"matmul_k{k}"] = digest((a @ b).numpy())
    for width in WIDTHS:  # a few Adam steps of the pipeline's VAE on standardized rows
        X = _rng("vae", width).standard_normal((96, width)).astype(np.float32)
        model, losses = fit_vae(
            X, latent_dim=50, hidden_units=500, epochs=2, batch_size=64, learning_rate=1e-3, seed=SEED
        )
        parts[f"train_{width}"] = digest(embed(model, X), np.asarray(losses))
    return parts


def _design(width: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A standardized design matrix and 40 concepts' labels and weights."""
    g = _rng("solver", width, n)
    X = g.standard_normal((n, width)).astype(np.float32)
    Y = (g.random((40, n)) < 0.3).astype(np.float64)
    S = (g.random((40, n)) < 0.6).astype(np.float64)
    Y[:, :2], S[:, :2] = [1.0, 0.0], 1.0  # every concept has both classes
    return X, Y, S


def solver() -> dict[str, str]:
    from udm.models.solvers.logistic import fit_logistic_batched, predict_proba

    parts = {}
    for name, width, n, extra in (
        ("dual_703", 703, 240, {}),
        ("dual_1280", 1280, 240, {}),
        ("primal_100", 100, 400, {}),
        ("newton_cg_300", 300, 900, {"newton_cg": True}),
        ("dual_1280_C1e5", 1280, 240, {"C": 1e5}),
    ):
        X, Y, S = _design(width, n)
        coef, intercept = fit_logistic_batched(X, Y, S, C=extra.pop("C", 1.0), **extra)
        parts[name] = digest(coef, intercept, predict_proba(X, coef, intercept))
    return parts


def pvdm() -> dict[str, str]:
    from udm.text.pvdm import train_paragraph_vectors

    g = _rng("pvdm")
    words = [f"w{i}" for i in range(60)]
    rows = [
        (f"i{d}_{k}", f"i{d}", list(g.choice(words, size=8))) for d in range(24) for k in range(3)
    ]  # 24 instances, 3 descriptions each
    tokens = pd.DataFrame(rows, columns=["description_id", "instance_id", "tokens"])
    vectors = train_paragraph_vectors(tokens, [f"i{d}" for d in range(24)], seed=SEED, vector_size=20, epochs=10)
    return {"vectors": digest(np.stack(vectors["vector"].to_numpy()))}


def _method_parts(module) -> dict[str, str]:
    parts = {}
    for width in (100, 1280):
        X, Y, S = _design(width, 120)
        rows = S[0] > 0
        model = module.fit(X[rows], Y[0, rows], seed=SEED)
        parts[f"width_{width}"] = digest(np.asarray(module.predict_proba(model, X), dtype=np.float64))
    return parts


def svm() -> dict[str, str]:
    from udm.models.methods import svm as module

    return _method_parts(module)


def mlp() -> dict[str, str]:
    from udm.models.methods import mlp as module

    return _method_parts(module)


STAGE_PARTS: dict[str, Callable[[], dict[str, str]]] = {
    "render": render,
    "preprocess": preprocess,
    "cnn": cnn,
    "kernel": kernel,
    "vae": vae,
    "solver": solver,
    "pvdm": pvdm,
    "svm": svm,
    "mlp": mlp,
}
assert tuple(STAGE_PARTS) == STAGES


def fingerprints() -> dict:
    """{"stages": stage -> digest, "parts": stage -> part -> digest, "seconds": stage -> s}.

    On one BLAS and one torch thread, as the pipeline's stages compute (the
    solver's primal and Newton-CG paths round differently on more BLAS threads)."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    stages, parts, seconds = {}, {}, {}
    for stage, compute in STAGE_PARTS.items():
        begun = time.perf_counter()
        with threadpool_limits(1):
            parts[stage] = compute()
        seconds[stage] = round(time.perf_counter() - begun, 3)
        stages[stage] = hashlib.sha256(repr(sorted(parts[stage].items())).encode()).hexdigest()[:DIGEST_CHARS]
    return {"stages": stages, "parts": parts, "seconds": seconds}


def differing_stages(a: dict | None, b: dict | None) -> set[str] | None:
    """The stages whose fingerprints differ between two records' fingerprints
    (None where either has none: the caller cannot decide per stage)."""
    if not a or not b or "stages" not in a or "stages" not in b:
        return None
    return {s for s in set(a["stages"]) | set(b["stages"]) if a["stages"].get(s) != b["stages"].get(s)}
