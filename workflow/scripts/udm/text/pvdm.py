"""PV-DM paragraph vectors (gensim Doc2Vec, dm=1) of training instances.

One document per training instance: the tokens of all its (kept) descriptions,
concatenated in description_id order.  The model sees these documents and nothing
else, so no test description can shape a training vector.

Determinism: ``workers=1`` and a fixed seed make gensim reproducible within a
process; `stable_hash` replaces gensim's default ``hashfxn`` (the builtin, salted
``hash``) so the vectors do not depend on PYTHONHASHSEED either.
"""

from __future__ import annotations

import logging
import zlib

import numpy as np
import pandas as pd

from udm.core.errors import InputError


def stable_hash(text: str) -> int:
    """A process-independent replacement for ``hash`` (gensim's ``hashfxn``)."""
    return zlib.crc32(str(text).encode("utf-8"))


def instance_documents(tokens: pd.DataFrame, instance_ids: list[str]) -> list[tuple[str, list[str]]]:
    """(instance_id, concatenated tokens) for each id, ids sorted."""
    rows = tokens[tokens["instance_id"].isin(instance_ids)].sort_values("description_id", kind="mergesort")
    words: dict[str, list[str]] = {i: [] for i in sorted(instance_ids)}
    seen: set[str] = set()
    for instance, toks in zip(rows["instance_id"], rows["tokens"]):
        words[instance].extend(str(t) for t in toks)
        seen.add(instance)
    missing = sorted(set(words) - seen)
    if missing:
        raise InputError(None, f"no description for training instance {missing[0]!r}")
    return list(words.items())


def train_paragraph_vectors(
    tokens: pd.DataFrame,
    instance_ids: list[str],
    *,
    seed: int,
    vector_size: int = 50,
    window: int = 5,
    epochs: int = 40,
    min_count: int = 1,
    negative: int = 5,
    hs: int = 0,
    sample: float = 0.0,
    alpha: float = 0.025,
    min_alpha: float = 0.0001,
) -> pd.DataFrame:
    """Train Doc2Vec (dm=1) on the given training instances' documents and return
    one row per instance: instance_id, vector (float32 array).

    `tokens` should already be restricted to the kept training descriptions; an
    instance whose documents hold no in-vocabulary word keeps its seeded initial
    vector.
    """
    from gensim.models.doc2vec import Doc2Vec, TaggedDocument

    docs = instance_documents(tokens, list(instance_ids))
    corpus = [TaggedDocument(words, [instance]) for instance, words in docs]
    if not any(words for _, words in docs):
        raise InputError(None, "PV-DM: every training document is empty")
    logging.getLogger("gensim").setLevel(logging.WARNING)
    model = Doc2Vec(
        documents=corpus,
        dm=1,
        vector_size=int(vector_size),
        window=int(window),
        epochs=int(epochs),
        min_count=int(min_count),
        negative=int(negative),
        hs=int(hs),
        sample=float(sample),
        alpha=float(alpha),
        min_alpha=float(min_alpha),
        seed=int(seed) % (2**32),
        workers=1,
        hashfxn=stable_hash,
    )
    vectors = [np.asarray(model.dv[instance], dtype=np.float32).copy() for instance, _ in docs]
    return pd.DataFrame({"instance_id": [i for i, _ in docs], "vector": pd.Series(vectors, dtype=object).to_numpy()})
