"""Integer codes of one job's instances and concepts: the strings are hashed
once per job, and every fold's training sets are built from integers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pandas as pd

from udm.models.training.views import positions_by


def _split(columns: Mapping[str, np.ndarray], keys: Mapping[str, np.ndarray]) -> dict[tuple, dict[str, np.ndarray]]:
    """`columns` split by the values of the `keys` columns, row order kept."""
    return {k: {name: c[pos] for name, c in columns.items()} for k, pos in positions_by(keys).items()}


@dataclass
class Codes:
    """Integer codes of one job's instances and (per language) concepts: the
    strings are hashed once per job, and a fold's training sets are built from
    integers.  Codes are positions in sorted vocabularies, so sorting codes
    sorts the strings."""

    instances: np.ndarray  # sorted, unique
    concepts: dict[str, np.ndarray]  # per language, sorted, unique

    @cached_property
    def _instance_index(self) -> pd.Index:
        return pd.Index(self.instances)

    def instance(self, values: np.ndarray) -> np.ndarray:
        return self._instance_index.get_indexer(values)


def _factorized(parts: Sequence[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
    """The sorted vocabulary of the parts' strings and each part in its codes
    (one hash pass over all of them; only the distinct values are sorted)."""
    joined = np.concatenate([np.asarray(p, dtype=object) for p in parts]) if parts else np.empty(0, dtype=object)
    codes, vocabulary = pd.factorize(joined, sort=True)
    return np.asarray(vocabulary, dtype=object), np.split(codes, np.cumsum([len(p) for p in parts])[:-1])


def job_codes(
    labels: Mapping[str, pd.DataFrame], negatives: Mapping[str, pd.DataFrame], instances: np.ndarray
) -> tuple[Codes, dict, dict]:
    """The job's `Codes` (over `instances` and every labelled or negative one),
    and its training labels per (fold,) and selected negatives per (fold,
    strategy), per language, as arrays in those codes."""
    tables = [("labels", lang, t[t["split"].astype(str) == "train"]) for lang, t in labels.items()]
    tables += [("negatives", lang, t[t["selected"].astype(bool)]) for lang, t in negatives.items()]
    instance_vocabulary, instance_codes = _factorized(
        [instances, *(t["instance_id"].astype(str).to_numpy() for _, _, t in tables)]
    )
    concept_codes, concept_vocabulary = {}, {}
    for lang in dict.fromkeys(lang for _, lang, _ in tables):
        mine = [(kind, t) for kind, other, t in tables if other == lang]
        concept_vocabulary[lang], codes = _factorized([t["concept"].astype(str).to_numpy() for _, t in mine])
        concept_codes.update({(kind, lang): c for (kind, _), c in zip(mine, codes)})
    train_labels, selected = {}, {}
    for (kind, lang, t), instance in zip(tables, instance_codes[1:]):
        columns = {"concept": concept_codes[(kind, lang)], "instance": instance}
        if kind == "labels":
            columns["positive"] = t["label"].astype(int).to_numpy() == 1
            columns["mentions"] = t["n_mentions"].fillna(0).astype(int).to_numpy()
            train_labels[lang] = _split(columns, {"fold": t["fold"].astype(int).to_numpy()})
        else:
            keys = {"fold": t["fold"].astype(int).to_numpy(), "strategy": t["strategy"].astype(str).to_numpy()}
            selected[lang] = _split(columns, keys)
    return Codes(instance_vocabulary, concept_vocabulary), train_labels, selected


def no_rows(*names: str) -> dict[str, np.ndarray]:
    dtypes = {"positive": bool}
    return {name: np.empty(0, dtype=dtypes.get(name, np.int64)) for name in names}
