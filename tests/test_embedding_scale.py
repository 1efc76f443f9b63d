"""The mechanism table of the embedding study: column spreads and the sigma
columns' share of UDM's classifier weight, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from udm.report.embedding_scale import embedding_scale_table


def embedding(mu_sd: float, sigma_sd: float, n: int = 400, latent: int = 2) -> pd.DataFrame:
    gen = np.random.default_rng(0)
    rows = {"fold": np.zeros(n, int), "latent_dim": latent, "vae_seed": np.zeros(n, int),
            "image_id": [f"i{k}" for k in range(n)], "train": np.arange(n) < n - 10}  # fmt: skip
    table = pd.DataFrame(rows)
    for j in range(latent):
        table[f"mu__{j}"] = gen.standard_normal(n) * mu_sd
        table[f"sigma__{j}"] = 0.5 + gen.standard_normal(n) * sigma_sd
    return table


def classifiers(coefs: list[list[float]], latent: int = 2) -> pd.DataFrame:
    k = len(coefs)
    return pd.DataFrame(
        {"language": "en", "features": "kernel", "negatives": "pvdm", "fraction": 1.0, "fold": 0,
         "concept": [f"w{i}" for i in range(k)], "method": "udm", "latent_dim": pd.array([latent] * k, "Int16"),
         "vae_seed": 0, "coef": coefs}
    )  # fmt: skip


def test_spreads_and_sigma_shares_raw_and_rescaled():
    emb = embedding(mu_sd=1.0, sigma_sd=0.1)
    # raw: equal coefficients on every column, so the coefficient share is 1/2, but
    # the sigma columns move the logit 10x less: their share of its spread is 1/101
    raw = classifiers([[1.0, 1.0, 1.0, 1.0]])
    # rescaled: the sigma columns carry 3 of every 4 units of weight
    rescaled = classifiers([[1.0, 1.0, np.sqrt(3), np.sqrt(3)]])
    table = embedding_scale_table(
        {"kernel": emb}, {"raw": {"kernel": raw}, "standardized": {"kernel": rescaled}},
        latent_dim=2, fraction=1.0, language="en", negatives="pvdm",
    )  # fmt: skip
    assert list(table["embedding_input"]) == ["raw", "standardized"]
    assert table["mu_sd"].iloc[0] == pytest.approx(1.0, rel=0.1)
    assert table["sigma_sd"].iloc[0] == pytest.approx(0.1, rel=0.1)
    assert table["sd_ratio"].iloc[0] == pytest.approx(10.0, rel=0.15)
    assert table["sigma_coef_share"].tolist() == pytest.approx([0.5, 0.75])
    assert table["sigma_logit_share"].iloc[0] == pytest.approx(0.01, abs=0.004)
    assert table["sigma_logit_share"].iloc[1] == pytest.approx(0.75)


def test_only_the_studied_setting_is_read():
    emb = embedding(1.0, 0.1)
    other = classifiers([[1.0, 0.0, 0.0, 1.0]])
    other["fraction"] = 0.1  # another fraction's classifier is not the table's
    table = embedding_scale_table(
        {"kernel": emb}, {"raw": {"kernel": pd.concat([classifiers([[1.0, 1.0, 0.0, 0.0]]), other])}},
        latent_dim=2, fraction=1.0, language="en", negatives="pvdm",
    )  # fmt: skip
    assert table["n_classifiers"].tolist() == [1] and table["sigma_coef_share"].tolist() == [0.0]
