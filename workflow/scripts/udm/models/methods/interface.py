"""Word-classifier methods behind one interface (docs/methods.md).

A method is a name in an experiment's `methods` list. It declares

* its input: ``features`` (every standardized feature column, as category-free
  LR), ``group`` (the feature group of the concept's category, as the
  predefined baseline; concepts without one are skipped) or ``embedding``
  (the VAE's [mu, sigma] of each latent size and VAE seed, as UDM);
* how it fits: one concept at a time (``fit(X, y, *, seed, **params)`` ->
  a model) or many concepts at once on their shared input (``fit_many(X, Y,
  W, *, seeds, **params)`` -> a list of models; ``Y[k]`` are concept k's
  labels over X's rows, ``W[k]`` which rows are in its training set,
  ``seeds[k]`` its own seed);
* how it gives probabilities: ``predict_proba(model, X)`` -> P(word), one per row;
* how it is saved and loaded for `models` and `predict`: ``save(model)`` ->
  bytes and ``load(bytes)`` -> model (default: pickle).

The paper's three (`LOGISTIC`) are many-concept L2 logistic regressions on
the batched Newton solver (`udm.models.solvers.logistic`) and are saved as
coefficients; `svm` and `mlp` are modules of the library written exactly as a
plug-in is; a plug-in is any module named in config (`methods.<name>.module`,
an import path: a module under the working directory or an installed
package). Every probability a method gives is checked (`check_probabilities`):
a bad one stops the job with one message naming the method, concept and fold.

Light at import (the workflow resolves the declarations at parse time): the
solver and scikit-learn load when a method fits.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pickle
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType

import numpy as np

from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.core.vocab import BUILTIN_INPUTS, METHODS

FEATURES, GROUP, EMBEDDING = "features", "group", "embedding"
INPUTS = (FEATURES, GROUP, EMBEDDING)
# the paper's methods: batched logistic regression on the compiled solver
LOGISTIC: dict[str, str] = {"predefined": GROUP, "lr": FEATURES, "udm": EMBEDDING}
# methods beyond the paper, modules of the library written as plug-ins are
BUILTIN_MODULES: dict[str, str] = {"svm": "udm.models.methods.svm", "mlp": "udm.models.methods.mlp"}
assert set(METHODS) == {*LOGISTIC, *BUILTIN_MODULES}, "udm.core.vocab.METHODS lists the built-in methods"


class MethodError(RuntimeError):
    """A method failed or gave bad probabilities: names the method, the
    concept(s) and the fold, so the user knows which fit to look at."""

    def __init__(self, method: str, where: str, problem: str):
        self.method, self.where, self.problem = method, where, problem
        super().__init__(f"method '{method}', {where}: {problem}")

    def __reduce__(self):
        return type(self), (self.method, self.where, self.problem)


@dataclass(frozen=True)
class Method:
    """A resolved method: its name, input, how it fits, and its parameters."""

    name: str
    input: str
    params: Mapping = field(default_factory=dict)
    module: ModuleType | None = None  # None: the paper's logistic regression
    source: str | None = None  # sha256 of the method's file(s) (a job parameter)
    # keep the cross-validation's models in classifiers.parquet (final models are always kept)
    save_fold_models: bool = True

    @property
    def logistic(self) -> bool:
        return self.module is None

    @property
    def many(self) -> bool:
        """Fits many concepts at once on their shared input."""
        return self.logistic or hasattr(self.module, "fit_many")

    def save(self, model) -> bytes:
        save = getattr(self.module, "save", None)
        return bytes(save(model)) if save else pickle.dumps(model, protocol=5)

    def load(self, data: bytes):
        load = getattr(self.module, "load", None)
        return load(data) if load else pickle.loads(data)

    def predict(self, model, X: np.ndarray, where: str) -> np.ndarray:
        """P(word) of one concept's `model` on the rows of X, checked."""
        try:
            probs = self.module.predict_proba(model, X)
        except Exception as err:
            raise MethodError(self.name, where, f"predict_proba raised {type(err).__name__}: {err}") from err
        return check_probabilities(probs, len(X), self.name, where)


def check_probabilities(probs, n_rows: int, method: str, where: str) -> np.ndarray:
    """`probs` as float64, one per row, every one in [0, 1]; else a MethodError."""
    try:
        out = np.asarray(probs, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise MethodError(method, where, f"predict_proba gave no numbers ({err})") from err
    if out.ndim == 2 and out.shape[1] == 2 and out.shape[0] == n_rows:
        raise MethodError(method, where, "predict_proba gave 2 columns; return P(word) only, one value per row")
    if out.shape != (n_rows,):
        raise MethodError(
            method, where, f"predict_proba gave shape {out.shape} for {n_rows} rows; expected ({n_rows},)"
        )
    bad = ~np.isfinite(out) | (out < 0) | (out > 1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MethodError(
            method,
            where,
            f"probability {float(out[i])!r} (row {i}) is not in [0, 1]; {int(bad.sum())} such of {n_rows}",
        )
    return out


def where_of(row: tuple, fold: int) -> str:
    """'concept 'red' (en, pvdm negatives), fold 2' of a classifier's (language, negatives, concept)."""
    lang, strategy, concept = row
    return f"concept '{concept}' ({lang}, {strategy} negatives), fold {fold}"


# ---------------------------------------------------------------- fitting


def fit_predict(
    method: Method,
    Xtr: np.ndarray,
    Xte: np.ndarray,
    pos: np.ndarray,
    neg: np.ndarray,
    *,
    rows: Sequence[tuple],
    fold: int,
    seed: int,
    classifier: Mapping,
) -> tuple[np.ndarray, tuple]:
    """Probabilities (K x n_test) of K concepts that share Xtr / Xte (their
    positive and negative masks over the training rows, K x n_train) and the
    fitted state: (coef, intercept, None) for the logistic methods, (empty
    coef, NaN intercepts, the K saved models) for the others. `classifier` is
    the checked `classifier` config section (the logistic methods' settings);
    `seed` the job's, from which every concept's own seed is derived."""
    if method.logistic:
        coef, intercept = fit_logistic(Xtr, pos, neg, classifier)
        from udm.models.solvers.logistic import predict_proba

        return predict_proba(Xte, coef, intercept), (coef, intercept, None)
    models = fit_models(method, Xtr, pos, neg, rows=rows, fold=fold, seed=seed)
    probs = np.empty((len(models), len(Xte)))
    for k, model in enumerate(models):
        probs[k] = method.predict(model, Xte, where_of(rows[k], fold))
    states = [method.save(m) for m in models]
    return probs, (np.zeros((len(models), 0)), np.full(len(models), np.nan), states)


def fit_logistic(Xtr: np.ndarray, pos: np.ndarray, neg: np.ndarray, classifier: Mapping) -> tuple[np.ndarray, ...]:
    """The paper's classifiers: L2 logistic regressions of K concepts on one
    shared matrix, batched (or scikit-learn's, `classifier.solver`)."""
    from udm.models.solvers.logistic import class_weights, fit_logistic_batched, fit_logistic_sklearn

    included = pos | neg
    Y = pos.astype(np.float64)
    S = class_weights(Y, included, classifier["class_weight"])
    extra = {k: classifier[k] for k in ("max_iter", "tol") if classifier[k] is not None}
    fit = fit_logistic_batched if classifier["solver"] == "batched" else fit_logistic_sklearn
    return fit(Xtr, Y, S, C=float(classifier["C"]), **extra)


def concept_seed(seed: int, method: str, row: tuple, fold: int) -> int:
    """A concept's own seed (32 bits: scikit-learn's limit), independent of the
    order and batching of the fits."""
    return derive_seed(seed, "method", method, *row, fold) % (2**32)


def many_takes_seeds(fit_many: Callable) -> bool:
    """`fit_many` takes one seed per concept (``seeds``), not one for the call
    (``seed``, the interface before per-concept seeds; still accepted)."""
    return "seeds" in inspect.signature(fit_many).parameters


def fit_models(method: Method, Xtr: np.ndarray, pos: np.ndarray, neg: np.ndarray, *, rows, fold: int, seed: int):
    """A plug-in's K models (one per concept): `fit` on each concept's training
    rows, or one `fit_many` call on the shared matrix."""
    params = dict(method.params)
    if method.many:
        shown = ", ".join(repr(r[2]) for r in rows[:3]) + (" ..." if len(rows) > 3 else "")
        where = f"concepts {shown} ({len(rows)} of them), fold {fold}"
        if many_takes_seeds(method.module.fit_many):
            # each concept its own seed, so its model does not depend on the others of the call
            seeds = {"seeds": np.array([concept_seed(seed, method.name, row, fold) for row in rows], dtype=np.int64)}
        else:  # the older interface: one seed for the call, from its first concept
            seeds = {"seed": concept_seed(seed, method.name, rows[0], fold)}
        try:
            models = list(method.module.fit_many(Xtr, pos.astype(np.int64), pos | neg, **seeds, **params))
        except Exception as err:
            raise MethodError(method.name, where, f"fit_many raised {type(err).__name__}: {err}") from err
        if len(models) != len(rows):
            raise MethodError(method.name, where, f"fit_many gave {len(models)} models for {len(rows)} concepts")
        return models
    models = []
    for k, row in enumerate(rows):
        keep = pos[k] | neg[k]
        try:
            models.append(
                method.module.fit(
                    Xtr[keep], pos[k][keep].astype(np.int64), seed=concept_seed(seed, method.name, row, fold), **params
                )
            )
        except Exception as err:
            raise MethodError(method.name, where_of(row, fold), f"fit raised {type(err).__name__}: {err}") from err
    return models


# ---------------------------------------------------------------- declarations


def builtin(name: str) -> Method:
    """A method the library knows by name (the paper's three, svm, mlp), with
    its default parameters (`resolve` with the config's are the ones used)."""
    if name in LOGISTIC:
        return Method(name, LOGISTIC[name])
    if name in BUILTIN_MODULES:
        return _from_module(name, BUILTIN_MODULES[name], {}, f"methods.{name}")
    raise InputError(None, f"unknown method '{name}'")


def _fail(key: str, problem: str) -> None:
    raise InputError(None, f"config key '{key}': {problem}")


def _import(name: str, module: str, key: str) -> ModuleType:
    # a plug-in under the working directory imports as from a script there, and
    # first: before the Snakefile's folder, which Snakemake puts on the path too
    cwd = os.getcwd()
    if sys.path[:1] != [cwd]:
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        _fail(
            f"{key}.module",
            f"method '{name}': cannot import '{module}' ({err}); give an import path such as "
            "'my_methods.centroid' (my_methods/centroid.py under the working directory) or an installed package's",
        )
    except Exception as err:  # the plug-in's own import failed
        _fail(f"{key}.module", f"method '{name}': importing '{module}' raised {type(err).__name__}: {err}")


def _from_module(name: str, module_path: str, params: Mapping, key: str) -> Method:
    module = _import(name, module_path, key)
    inp = getattr(module, "INPUT", None)
    if inp not in INPUTS:
        _fail(
            f"{key}.module", f"method '{name}': module '{module_path}' must set INPUT to one of {INPUTS}, got {inp!r}"
        )
    fit = getattr(module, "fit_many", None) or getattr(module, "fit", None)
    if not callable(fit):
        _fail(f"{key}.module", f"method '{name}': module '{module_path}' has no function 'fit' (or 'fit_many')")
    if not callable(getattr(module, "predict_proba", None)):
        _fail(f"{key}.module", f"method '{name}': module '{module_path}' has no function 'predict_proba'")
    for hook in ("save", "load"):
        if hasattr(module, hook) and not callable(getattr(module, hook)):
            _fail(f"{key}.module", f"method '{name}': '{module_path}.{hook}' is not a function")
    params = dict(params or {})
    check_method_params(name, module, fit, params, f"{key}.params")
    builtin = module_path in BUILTIN_MODULES.values()
    if builtin and inp != BUILTIN_INPUTS[name]:
        raise AssertionError(f"udm.core.vocab.BUILTIN_INPUTS[{name!r}] must be {inp!r}, the module's INPUT")
    # a built-in's own file (udm modules it imports are the rules' code digests'); a plug-in's and its helpers'
    source = _file_digest(module) if builtin else _digest(module)
    return Method(name, inp, params, module, source)


def check_method_params(name: str, module: ModuleType, fit: Callable, params: dict, key: str) -> None:
    """The parameters bind to fit's keyword arguments, and pass the module's
    own `check_params` if it has one."""
    many = fit.__name__ == "fit_many"
    seeds = {"seeds": np.zeros(1, np.int64)} if many and many_takes_seeds(fit) else {"seed": 0}
    try:
        inspect.signature(fit).bind(*([None] * (3 if many else 2)), **seeds, **params)
    except TypeError as err:
        accepted = [
            p.name
            for p in inspect.signature(fit).parameters.values()
            if p.kind == p.KEYWORD_ONLY and p.name not in ("seed", "seeds")
        ]
        _fail(key, f"method '{name}': {err} (its parameters: {', '.join(accepted) or 'none'})")
    check = getattr(module, "check_params", None)
    if check is not None:
        try:
            check(dict(params))
        except (TypeError, ValueError) as err:
            _fail(key, f"method '{name}': {err}")


def _file_digest(module: ModuleType) -> str:
    from udm.models.methods.plugin_source import file_sha256

    return file_sha256(Path(module.__file__))


def _digest(module: ModuleType) -> str:
    """sha256 of the plug-in's file and of the user's modules it imports
    (udm.models.methods.plugin_source): a job parameter, so editing the plug-in or
    a helper of it reruns its jobs."""
    from udm.models.methods.plugin_source import source_digest

    return source_digest(module)


def resolve(config_methods: Mapping | None, names: Sequence[str] | None = None) -> dict[str, Method]:
    """The methods `names` (default: every declared one and the built-ins) from
    the config's `methods` section ({name: {module, params}}; svm and mlp need
    no module). A bad declaration is an InputError naming its config key."""
    declared = dict(config_methods or {})
    wanted = list(names) if names is not None else [*LOGISTIC, *BUILTIN_MODULES, *declared]
    out = {}
    for name in dict.fromkeys(wanted):
        key = f"methods.{name}"
        decl = declared.get(name) or {}
        if name in LOGISTIC:
            if decl:
                _fail(key, f"'{name}' is the paper's method; its settings are under 'classifier'")
            out[name] = Method(name, LOGISTIC[name])
        elif name in BUILTIN_MODULES:
            if decl.get("module") not in (None, BUILTIN_MODULES[name]):
                _fail(f"{key}.module", f"'{name}' is a built-in method; name your own method differently")
            out[name] = _with_saving(_from_module(name, BUILTIN_MODULES[name], decl.get("params") or {}, key), decl)
        elif decl.get("module"):
            out[name] = _with_saving(_from_module(name, decl["module"], decl.get("params") or {}, key), decl)
        else:
            known = sorted({*LOGISTIC, *BUILTIN_MODULES, *declared})
            raise InputError(
                None, f"unknown method '{name}' (known: {', '.join(known)}; declare your own under 'methods')"
            )
    return out


def _with_saving(method: Method, decl: Mapping) -> Method:
    """The method with `save_fold_models` from its declaration, else from its
    module's SAVE_FOLD_MODELS (default true)."""
    default = bool(getattr(method.module, "SAVE_FOLD_MODELS", True))
    chosen = decl.get("save_fold_models")
    return replace(method, save_fold_models=default if chosen is None else bool(chosen))


def method_inputs(config_methods: Mapping | None) -> dict[str, str]:
    """Every method the config can name and its input (`udm.core.plan.Plan`'s
    `inputs`); a bad declaration is an InputError naming its key."""
    return {name: m.input for name, m in resolve(config_methods).items()}


def job_params(methods: Mapping[str, Method]) -> dict:
    """What a job's params hold of its methods beyond the paper's: the module,
    the parameters and (plug-ins) the source digest, so that editing a
    plug-in or its parameters reruns exactly the jobs that use it."""
    out = {}
    for name, m in sorted(methods.items()):
        if m.logistic:
            continue
        out[name] = {"module": m.module.__name__, "params": dict(m.params), "source": m.source}
        if not m.save_fold_models:  # only when off: the other jobs' params stay as they were
            out[name]["save_fold_models"] = False
    return out


def from_job_params(params: Mapping | None) -> dict[str, Method]:
    """The methods of a job (`job_params`), resolved again in the job; the
    paper's three need no entry."""
    out = {name: Method(name, inp) for name, inp in LOGISTIC.items()}
    for name, entry in (params or {}).items():
        method = _from_module(name, entry["module"], entry.get("params") or {}, f"methods.{name}")
        out[name] = replace(method, save_fold_models=bool(entry.get("save_fold_models", True)))
    return out
