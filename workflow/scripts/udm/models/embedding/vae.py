"""Gaussian VAE: the unsupervised pretraining stage of UDM.

Shaped like the PyTorch examples' VAE (one hidden ReLU layer in the encoder and in
the decoder), but with a Gaussian likelihood, because the inputs are standardized
real-valued features and not pixels in [0, 1].  The embedding Z of an image is the
encoder's [mu, sigma]: deterministic, no sample is drawn at prediction time.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

log = logging.getLogger(__name__)
# the loss is logged at the first and last epoch and this many times in between
LOSS_REPORTS = 5


def check_vae_params(
    *,
    latent_dim: int,
    hidden_units: int = 500,
    epochs: int = 1,
    batch_size: int = 1,
    learning_rate: float = 1e-3,
    weight_decay: float = 0.0,
    threads: int = 1,
) -> None:
    """Raise ValueError naming the first parameter that is out of range."""
    positive_ints = {
        "latent_dim": latent_dim,
        "hidden_units": hidden_units,
        "epochs": epochs,
        "batch_size": batch_size,
        "threads": threads,
    }
    for name, value in positive_ints.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if not (isinstance(learning_rate, (int, float)) and math.isfinite(learning_rate) and learning_rate > 0):
        raise ValueError(f"learning_rate must be a positive finite number, got {learning_rate!r}")
    if not (isinstance(weight_decay, (int, float)) and math.isfinite(weight_decay) and weight_decay >= 0):
        raise ValueError(f"weight_decay must be a finite number >= 0, got {weight_decay!r}")


class VAE(nn.Module):
    """x -> h (ReLU) -> (mu, logvar);  z -> h (ReLU) -> mean of p(x|z) (linear)."""

    def __init__(self, n_features: int, latent_dim: int, hidden_units: int = 500):
        super().__init__()
        check_vae_params(latent_dim=latent_dim, hidden_units=hidden_units)
        if n_features <= 0:
            raise ValueError(f"n_features must be a positive integer, got {n_features!r}")
        self.n_features = n_features
        self.latent_dim = latent_dim
        self.hidden_units = hidden_units
        self.fc1 = nn.Linear(n_features, hidden_units)
        self.fc_mu = nn.Linear(hidden_units, latent_dim)
        self.fc_logvar = nn.Linear(hidden_units, latent_dim)
        self.fc3 = nn.Linear(latent_dim, hidden_units)
        self.fc4 = nn.Linear(hidden_units, n_features)

    def encode(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = F.relu(self.fc1(x))
        return self.fc_mu(h), self.fc_logvar(h)

    def reparameterize(
        self, mu: torch.Tensor, logvar: torch.Tensor, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """z = mu + sigma * eps.  `generator` makes the noise reproducible per model
        (the stacked trainer needs one noise stream per model)."""
        eps = torch.randn(mu.shape, generator=generator, dtype=mu.dtype, device=mu.device)
        return mu + eps * torch.exp(0.5 * logvar)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        return self.fc4(F.relu(self.fc3(z)))

    def forward(
        self, x: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        mu, logvar = self.encode(x)
        z = self.reparameterize(mu, logvar, generator)
        return self.decode(z), mu, logvar


def vae_loss(recon: torch.Tensor, x: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """Negative ELBO per example, averaged over the batch.

    Reconstruction: -log N(x; recon, I) without its constant, i.e. 0.5 * squared
    error summed over features.  KL(q(z|x) || N(0, I)) in closed form, summed over
    latent units.  The batch mean (not the sum as in the PyTorch example) keeps the
    gradient scale independent of the batch size.
    """
    return per_example_loss(recon, x, mu, logvar).mean()


def per_example_loss(recon: torch.Tensor, x: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """The negative ELBO of each example (summed over the last axis)."""
    reconstruction = 0.5 * (recon - x).pow(2).sum(dim=-1)
    kl = -0.5 * (1 + logvar - mu.pow(2) - logvar.exp()).sum(dim=-1)
    return reconstruction + kl


def _as_training_array(X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=np.float32)
    if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"X_train must be a non-empty 2-D array, got shape {X.shape}")
    if not np.isfinite(X).all():
        row = int(np.argwhere(~np.isfinite(X))[0, 0])
        raise ValueError(f"X_train has a non-finite value in row {row}")
    return X


def set_torch_determinism(threads: int) -> None:
    """Deterministic kernels and a fixed thread count (the result of a float sum
    may depend on how it is split across threads)."""
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)


def batch_order(n_rows: int, batch_size: int, generator: torch.Generator) -> list[torch.Tensor]:
    """One epoch's shuffled mini-batches; the last one may be smaller."""
    return list(torch.randperm(n_rows, generator=generator).split(batch_size))


def init_vae(n_features: int, latent_dim: int, hidden_units: int, seed: int) -> VAE:
    """A freshly initialised VAE whose weights depend on `seed` only."""
    torch.manual_seed(seed)
    return VAE(n_features, latent_dim, hidden_units)


def fit_vae(
    X_train: np.ndarray,
    *,
    latent_dim: int,
    hidden_units: int = 500,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int,
    weight_decay: float = 0.0,
    threads: int = 1,
    label: str = "VAE",
) -> tuple[VAE, list[float]]:
    """Train a VAE on standardized training rows with Adam.

    Weights come from `torch.manual_seed(seed)`; the batch order and the
    reparameterisation noise from one `torch.Generator` seeded with `seed`.
    Returns the model (in eval mode) and the mean per-example loss of each epoch;
    the loss is logged every few epochs, prefixed with `label`.
    """
    check_vae_params(
        latent_dim=latent_dim,
        hidden_units=hidden_units,
        epochs=epochs,
        batch_size=batch_size,
        learning_rate=learning_rate,
        weight_decay=weight_decay,
        threads=threads,
    )
    X = torch.from_numpy(_as_training_array(X_train))
    set_torch_determinism(threads)
    model = init_vae(X.shape[1], latent_dim, hidden_units, seed)
    generator = torch.Generator().manual_seed(seed)
    optimizer = FusedAdam(model.parameters(), lr=learning_rate, weight_decay=weight_decay)
    model.train()
    every = max(1, epochs // LOSS_REPORTS)
    losses = []
    for epoch in range(1, epochs + 1):
        losses.append(train_epoch(model, optimizer, X, batch_size, generator))
        if epoch == 1 or epoch % every == 0 or epoch == epochs:
            log.info("%s: epoch %d/%d, loss %.3f per image", label, epoch, epochs, losses[-1])
    model.eval()
    return model, losses


class FusedAdam:
    """`torch.optim.Adam(fused=True)`'s update, bit for bit, without its per-step
    Python bookkeeping (hooks, grouping the tensors, one step counter per tensor).

    At 51 features that bookkeeping is a sixth of a training step.  Every tensor's
    step count is the same, so they share one counter.  tests/test_vae.py checks
    the trained weights against torch.optim.Adam's.
    """

    def __init__(self, params, *, lr: float, weight_decay: float = 0.0, betas=(0.9, 0.999), eps: float = 1e-8):
        self.params = list(params)
        self.exp_avgs = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        self.exp_avg_sqs = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        step = torch.zeros((), dtype=torch.float32)  # the dtype torch's fused Adam keeps
        self._step, self._steps = step, [step] * len(self.params)
        self.lr, self.weight_decay, self.betas, self.eps = lr, weight_decay, betas, eps

    def zero_grad(self, set_to_none: bool = True) -> None:
        """Drop the gradients (always to None; the argument is torch's signature)."""
        for p in self.params:
            p.grad = None

    @torch.no_grad()
    def step(self) -> None:
        grads = [p.grad for p in self.params]
        if any(g is None for g in grads):
            raise RuntimeError("FusedAdam.step: a parameter has no gradient; call backward() first")
        self._step.add_(1)
        torch._fused_adam_(
            self.params,
            grads,
            self.exp_avgs,
            self.exp_avg_sqs,
            [],
            self._steps,
            amsgrad=False,
            lr=self.lr,
            beta1=self.betas[0],
            beta2=self.betas[1],
            weight_decay=self.weight_decay,
            eps=self.eps,
            maximize=False,
            grad_scale=None,
            found_inf=None,
        )


def train_epoch(
    model: VAE,
    optimizer: FusedAdam | torch.optim.Optimizer,
    X: torch.Tensor,
    batch_size: int,
    generator: torch.Generator,
) -> float:
    """One epoch of shuffled mini-batch steps; returns the mean per-example loss."""
    total = 0.0
    for idx in batch_order(X.shape[0], batch_size, generator):
        xb = X[idx]
        recon, mu, logvar = model(xb, generator)
        loss = vae_loss(recon, xb, mu, logvar)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        total += float(loss.detach()) * len(idx)
    return total / X.shape[0]


def embed(model: VAE, X: np.ndarray) -> np.ndarray:
    """Z = [mu, sigma] of every row, sigma = exp(0.5 * logvar); float32, shape
    (n, 2 * latent_dim).  Deterministic: no sample is drawn."""
    X = np.asarray(X, dtype=np.float32)
    if X.ndim != 2 or X.shape[1] != model.n_features:
        raise ValueError(f"embed expects shape (n, {model.n_features}), got {X.shape}")
    with torch.no_grad():
        mu, logvar = model.encode(torch.from_numpy(np.ascontiguousarray(X)))
        Z = torch.cat([mu, torch.exp(0.5 * logvar)], dim=1)
    return Z.numpy().astype(np.float32, copy=False)
