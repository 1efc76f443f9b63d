"""The classifier settings of a training job, checked: the config's `classifier`
section and the job's (language, negatives, methods) settings."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from udm.core.errors import InputError
from udm.models.methods import interface as mth

SOLVERS = ("batched", "sklearn")
# balanced (scikit-learn's), tile (the minority class repeated: the original research code) or none
CLASS_WEIGHTS = ("balanced", "tile", None)


def check_params(params: Mapping) -> dict:
    """The classifier settings of the validated config (config schema,
    `classifier`), checked; bad values raise InputError. `tol` is optional and
    not a config key: the solver benchmark sets it for the reference solver."""
    required = (
        "solver",
        "C",
        "class_weight",
        "max_iter",
        "category_groups",
        "embedding",
        "standardize_embedding",
        "standardize_features",
    )
    missing = [k for k in required if k not in params]
    if missing:
        raise InputError(None, f"classifier settings lack {missing} (pass the validated config's classifier section)")
    out = {
        "solver": params["solver"],
        "C": params["C"],
        "class_weight": params["class_weight"],
        "max_iter": params["max_iter"],
        "tol": params.get("tol"),
        "category_groups": dict(params["category_groups"]),
        "embedding": params["embedding"],
        "standardize_embedding": bool(params["standardize_embedding"]),
        "standardize_features": params["standardize_features"],
    }
    if out["embedding"] not in ("mu_sigma", "mu"):
        raise InputError(None, f"classifier.embedding must be mu_sigma or mu, got {out['embedding']!r}")
    if out["solver"] not in SOLVERS:
        raise InputError(None, f"classifier.solver must be one of {SOLVERS}, got {out['solver']!r}")
    if not isinstance(out["C"], (int, float)) or not out["C"] > 0:
        raise InputError(None, f"classifier.C must be a number > 0, got {out['C']!r}")
    if out["class_weight"] not in CLASS_WEIGHTS:
        raise InputError(
            None, f"classifier.class_weight must be 'balanced', 'tile' or null, got {out['class_weight']!r}"
        )
    if not isinstance(out["standardize_features"], bool):
        raise InputError(
            None, f"classifier.standardize_features must be true or false, got {out['standardize_features']!r}"
        )
    if out["max_iter"] is not None and (not isinstance(out["max_iter"], int) or out["max_iter"] < 1):
        raise InputError(None, f"classifier.max_iter must be a positive integer or null, got {out['max_iter']!r}")
    if out["tol"] is not None and (not isinstance(out["tol"], (int, float)) or not out["tol"] > 0):
        raise InputError(
            None,
            f"the classifier settings' tol (no config key: the solver benchmark's) must be a number > 0 or null, got {out['tol']!r}",
        )
    return out


def check_settings(settings: Sequence[Mapping], methods: Mapping[str, mth.Method] | None = None) -> list[dict]:
    """The settings, checked against the job's `methods` (default: the paper's three)."""
    known = dict(methods) if methods is not None else mth.from_job_params(None)
    out = []
    for i, s in enumerate(settings):
        names = list(s.get("methods", mth.LOGISTIC))
        bad = [m for m in names if m not in known]
        if bad:
            raise InputError(None, f"unknown methods {bad}; allowed: {sorted(known)}", where=f"settings[{i}]")
        embedded = [m for m in names if known[m].input == mth.EMBEDDING]
        dims = [int(x) for x in s.get("latent_dims", [])] if embedded else []
        if embedded and not dims:
            raise InputError(
                None, f"method '{embedded[0]}' needs at least one latent_dims entry", where=f"settings[{i}]"
            )
        if len(set(names)) < len(names) or len(set(dims)) < len(dims):
            raise InputError(None, "a method or latent_dims entry is listed twice", where=f"settings[{i}]")
        out.append(
            {"language": str(s["language"]), "negatives": str(s["negatives"]), "methods": names, "latent_dims": dims}
        )
    # a classifier's key must be unique: the predictions are laid out per classifier
    pairs = [(s["language"], s["negatives"]) for s in out]
    if len(set(pairs)) < len(pairs):
        raise InputError(None, "a (language, negatives) setting is listed twice")
    return out
