"""Studies: one factor at a time around the default settings, or crossed.

A study (config `studies.<name>`, selected by `run_studies`) names a dataset, a
slice (language, feature sets, negative strategy, training fractions, a latent
size) and factors: a config key with the values to try, e.g. `classifier.C:
[0.01, 0.1, 1, 10, 100000]`. Every (factor, value) is one row of the study,
UDM against category-free LR on the same test images.

A value equal to the config's own setting is the default row: it reuses the
default experiments' jobs. Any other value is a *variant*: a run of the pipeline
under `results/<dataset>/variants/<key>_<value>/` with that one setting changed,
which reads every upstream artifact the change does not touch from the dataset
itself (a classifier setting reuses the labels and the VAEs; a VAE setting
reuses the labels and LR's predictions), so nothing is computed twice. The
factor `latent_dim` needs no variant: the dataset's own VAEs of that size serve.

A factor may instead be one *set* of settings changed together (`{set:
{classifier.C: 100000, classifier.class_weight: tile}, name: ...}`): one row,
whose variant run changes them all at once (named as a crossed study's,
`.../variants/C_100000+class_weight_tile`), with LR from that run unless every
setting is UDM's alone. A set names settings of the variant sections only.

A *crossed* study (`design: crossed`) has one row per combination of its
factors' values, to measure interactions (does raw Z's gain depend on C?). Its
variant runs change every non-default setting of a combination at once
(`.../variants/C_0.01+standardize_embedding_true`; a combination with a single
change shares the one-factor variant's run). Its UDM rows are compared with LR
at the dataset's own settings: a crossed study varies UDM's side only.

A study's `method` (default udm) is the method whose side it varies: any
method an experiment can name (svm, mlp, a plug-in). Its rows read that
method's scores (an embedding method's at the study's latent size) against
LR's. A factor `methods.<method>.params.<name>` varies one of the study's
method's own parameters around the config's value: its variant run
(`.../variants/<method>_<name>_<value>`) retrains that method only and reads
everything else, LR's predictions included, from the dataset.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from udm.core.errors import InputError
from udm.core.run_names import VARIANTS
from udm.core.vocab import BUILTIN_INPUTS

# the config sections a variant can change, and the stage that first reads each
VARIANT_SECTIONS = ("labels", "negatives", "vae", "classifier")
# settings that only UDM reads: a variant of these reuses LR's predictions
# (an embedding plug-in reads them too: "UDM's side" is every embedding method's)
UDM_ONLY = ("vae.", "classifier.embedding", "classifier.standardize_embedding")
LATENT_FACTOR = "latent_dim"
# a method's own parameter: methods.<method>.params.<name>
METHOD_PARAMS = "methods."


@dataclass(frozen=True)
class StudyRow:
    """One (factor, value) of a study: where its method's and LR's scores come from."""

    study: str
    factor: str
    value: object
    default: bool
    method_run: str  # the run (dataset or variant) whose scores of the study's method the row reads
    lr_run: str
    latent_dim: int | None  # None: the study's method reads no embedding
    # every factor's value of the row, in the study's factor order (crossed studies)
    settings: tuple[tuple[str, object], ...] = ()
    method: str = "udm"

    @property
    def label(self) -> str:
        if self.settings:
            return ", ".join(f"{k}={format_value(v)}" for k, v in self.settings)
        return f"{self.factor}={format_value(self.value)}"


def format_value(value: object) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def base_dataset(run: str) -> str:
    """The dataset a run belongs to: 'synthetic/variants/C_0.01' -> 'synthetic'."""
    return run.split(VARIANTS)[0]


def variant_run(dataset: str, key: str, value: object) -> str:
    return crossed_run(dataset, {key: value})


def crossed_run(dataset: str, changes: dict[str, object]) -> str:
    """The variant run of one or more changed settings, in the given order."""
    return dataset + VARIANTS + "+".join(f"{_run_part(key)}_{format_value(v)}" for key, v in changes.items())


def _run_part(key: str) -> str:
    # a method's parameter keeps the method's name: svm's C is not classifier.C
    method_param = split_method_param(key)
    return "_".join(method_param) if method_param else key.split(".")[-1]


def split_method_param(key: str) -> tuple[str, str] | None:
    """'methods.svm.params.C' -> ('svm', 'C'); None for any other key."""
    parts = key.split(".")
    if len(parts) == 4 and parts[0] + "." == METHOD_PARAMS and parts[2] == "params" and all(parts):
        return parts[1], parts[3]
    return None


def setting(config: dict, key: str) -> object:
    method_param = split_method_param(key)
    if method_param:
        method, name = method_param
        return config["methods"][method]["params"][name]
    section, name = key.split(".", 1)
    return config[section][name]


def _override(overrides: dict, run: str, key: str, value: object) -> None:
    """Record a variant run's changed setting: {section: {key: value}}, a
    method's parameter as {"methods": {method: {name: value}}}."""
    method_param = split_method_param(key)
    if method_param:
        method, name = method_param
        overrides.setdefault(run, {}).setdefault("methods", {}).setdefault(method, {})[name] = value
        return
    section, field = key.split(".", 1)
    overrides.setdefault(run, {}).setdefault(section, {})[field] = value


def reads_lr_of_dataset(key: str) -> bool:
    """A setting LR does not read: its variant's rows compare with the dataset's LR."""
    return key.startswith(UDM_ONLY) or split_method_param(key) is not None


def _fail(key: str, problem: str) -> None:
    raise InputError(None, f"config key '{key}': {problem}")


def group_base(spec: str) -> str:
    """The feature group a `classifier.category_groups` entry names: 'color[0:3]' -> 'color'."""
    return spec.split("[", 1)[0]


def predefined_runs(config: dict, name: str) -> dict[str, dict]:
    """The variant runs behind a study's predefined-baseline table: per feature
    group G, every category mapped to G ("each concept gets a colour, a shape and
    an object classifier"), and the colour category on the study's plain mean-RGB
    slice of its colour group. {run: {"overrides": ..., "group": label}}."""
    study = config["studies"][name]
    spec = study.get("predefined")
    if not spec:
        return {}
    groups = config["classifier"]["category_groups"]
    out = {}
    for group in dict.fromkeys(groups.values()):
        run = f"{study['dataset']}{VARIANTS}predefined_{group_base(group)}"
        out[run] = {"overrides": {"classifier": {"category_groups": {c: group for c in groups}}}, "group": group}
    run = f"{study['dataset']}{VARIANTS}predefined_mean_rgb"
    mean_rgb = {**groups, "colour": spec["mean_rgb_group"]}
    out[run] = {"overrides": {"classifier": {"category_groups": mean_rgb}}, "group": "mean_rgb"}
    return out


def study_method(config: dict, name: str) -> str:
    return config["studies"][name].get("method", "udm")


def method_display(method: str) -> str:
    """How titles and notes name a study's method: 'UDM', else as configured."""
    return "UDM" if method == "udm" else method


def study_rows(config: dict, inputs: dict[str, str] | None = None) -> tuple[list[StudyRow], dict[str, dict[str, dict]]]:
    """The rows of every study in `run_studies`, and each variant run's
    overrides ({run: {section: {key: value}}}), the predefined-baseline runs
    included. `inputs`: every method the config can name and its input
    (default: the built-ins)."""
    inputs = dict(BUILTIN_INPUTS) if inputs is None else inputs
    rows: list[StudyRow] = []
    overrides: dict[str, dict[str, dict]] = {}
    for name in config["run_studies"]:
        if name not in config["studies"]:
            _fail("run_studies", f"names study '{name}', which is not under 'studies'")
        study = config["studies"][name]
        dataset, method = study["dataset"], study_method(config, name)
        if dataset not in config["datasets"]:
            _fail(f"studies.{name}.dataset", f"dataset '{dataset}' is not under 'datasets'")
        _check_method(config, name, inputs)
        # a method that reads no embedding has no latent size
        latent = int(study["latent_dim"]) if inputs[method] == "embedding" else None
        for factor in study["factors"]:
            for key in factor_keys(factor):
                _check_factor(config, name, key, inputs)
        if study.get("design", "one_at_a_time") == "crossed":
            rows += _crossed_rows(config, name, overrides, latent)
            continue
        for factor in study["factors"]:
            if "set" in factor:
                rows.append(_set_row(config, name, factor, overrides, latent))
                continue
            key = factor["key"]
            for value in factor["values"]:
                if key == LATENT_FACTOR:
                    rows.append(
                        StudyRow(name, key, value, value == latent, dataset, dataset, int(value), method=method)
                    )
                    continue
                if value == setting(config, key):
                    rows.append(StudyRow(name, key, value, True, dataset, dataset, latent, method=method))
                    continue
                run = variant_run(dataset, key, value)
                _override(overrides, run, key, value)
                lr_run = dataset if reads_lr_of_dataset(key) else run
                rows.append(StudyRow(name, key, value, False, run, lr_run, latent, method=method))
        for run, entry in predefined_runs(config, name).items():
            overrides[run] = entry["overrides"]
    return rows, overrides


def factor_keys(factor: dict) -> list[str]:
    """The settings a factor names: its key, or the keys of its set."""
    return list(factor["set"]) if "set" in factor else [factor["key"]]


def _set_row(config: dict, name: str, factor: dict, overrides: dict[str, dict[str, dict]], latent) -> StudyRow:
    """The row of a factor that changes a set of settings at once; adds its
    variant run's overrides to `overrides`."""
    study = config["studies"][name]
    dataset, method = study["dataset"], study_method(config, name)
    chosen = dict(factor["set"])
    bad = [k for k in chosen if k == LATENT_FACTOR or k.startswith(METHOD_PARAMS)]
    if bad:
        _fail(f"studies.{name}.factors", f"'{bad[0]}': a set names settings of {', '.join(VARIANT_SECTIONS)} only")
    changed = {k: v for k, v in chosen.items() if v != setting(config, k)}
    run = crossed_run(dataset, changed) if changed else dataset
    for key, value in changed.items():
        _override(overrides, run, key, value)
    # LR from the variant when any of its settings reaches LR (C, class weights, features, labels)
    lr_run = dataset if all(reads_lr_of_dataset(k) for k in changed) else run
    value = ", ".join(f"{k.split('.')[-1]}={format_value(v)}" for k, v in chosen.items())
    label = factor.get("name") or " + ".join(chosen)
    return StudyRow(name, label, value, not changed, run, lr_run, latent, tuple(chosen.items()), method)


def _check_method(config: dict, name: str, inputs: dict[str, str]) -> None:
    method = study_method(config, name)
    if method not in inputs:
        _fail(
            f"studies.{name}.method",
            f"unknown method '{method}' (known: {', '.join(sorted(inputs))}; declare your own under 'methods')",
        )
    if method == "lr":
        _fail(f"studies.{name}.method", "a study compares its method with LR; name another method")
    if method != "udm" and config["studies"][name].get("predefined"):
        _fail(
            f"studies.{name}.predefined",
            f"the predefined-baseline table compares with UDM; a study of method '{method}' has none (drop the key)",
        )


def _check_factor(config: dict, name: str, key: str, inputs: dict[str, str]) -> None:
    method = study_method(config, name)
    embedding = inputs[method] == "embedding"
    factors = f"studies.{name}.factors"
    method_param = split_method_param(key)
    if key.startswith(METHOD_PARAMS):
        if method_param is None:
            _fail(factors, f"'{key}': a method's parameter is 'methods.<method>.params.<name>'")
        other, param = method_param
        if other != method:
            _fail(
                factors,
                f"'{key}' varies method '{other}', but study '{name}' compares method '{method}' with LR; "
                f"set studies.{name}.method: {other} (a study varies one method's side)",
            )
        params = (config.get("methods", {}).get(method) or {}).get("params") or {}
        if param not in params:
            _fail(
                factors,
                f"'{key}': the config gives method '{method}' no value of '{param}' (it gives: "
                f"{', '.join(sorted(params)) or 'none'}); a study varies a parameter around the config's own value, "
                f"so set it under methods.{method}.params",
            )
        return
    if key == LATENT_FACTOR or key.startswith(UDM_ONLY):
        if not embedding:
            _fail(factors, f"'{key}' is an embedding setting; method '{method}' reads no embedding")
        if key == LATENT_FACTOR:
            return
    section = key.split(".", 1)[0]
    if section not in VARIANT_SECTIONS or "." not in key or key.split(".", 1)[1] not in config[section]:
        _fail(factors, f"'{key}' is not a setting a study can vary")
    if section == "classifier" and method not in ("udm", "predefined") and not key.startswith(UDM_ONLY):
        _fail(
            factors,
            f"'{key}' is a setting of the paper's logistic regressions, which method '{method}' does not read; "
            f"vary its own parameters (methods.{method}.params.<name>)",
        )


def _crossed_rows(config: dict, name: str, overrides: dict[str, dict[str, dict]], latent: int | None) -> list[StudyRow]:
    """One row per combination of a crossed study's factor values; adds the
    variant runs' overrides to `overrides`."""
    study = config["studies"][name]
    dataset, method = study["dataset"], study_method(config, name)
    if any("set" in f for f in study["factors"]):
        _fail(
            f"studies.{name}.factors", "a crossed study crosses {key, values} factors; a set belongs to one_at_a_time"
        )
    keys = [f["key"] for f in study["factors"]]
    if len(set(keys)) != len(keys):
        _fail(f"studies.{name}.factors", "a crossed study names each key once")
    own = ("classifier.C",) if method == "udm" else ()  # UDM's C; LR keeps the dataset's
    bad = [k for k in keys if not (reads_lr_of_dataset(k) or k in (*own, LATENT_FACTOR))]
    if bad:
        _fail(
            f"studies.{name}.factors",
            f"'{bad[0]}': a crossed study varies UDM's side only (its rows are compared with LR at the dataset's "
            "settings), so it crosses VAE and embedding settings, classifier.C and latent_dim"
            if method == "udm"
            else f"'{bad[0]}': a crossed study varies method '{method}''s side only (its rows are compared with LR "
            "at the dataset's settings), so it crosses the method's own parameters and, for an embedding method, "
            "VAE and embedding settings and latent_dim",
        )
    rows = []
    for combo in itertools.product(*(f["values"] for f in study["factors"])):
        chosen = dict(zip(keys, combo))
        latent_dim = int(chosen[LATENT_FACTOR]) if LATENT_FACTOR in chosen else latent
        changed = {k: v for k, v in chosen.items() if k != LATENT_FACTOR and v != setting(config, k)}
        run = crossed_run(dataset, changed) if changed else dataset
        for key, value in changed.items():
            _override(overrides, run, key, value)
        default = not changed and latent_dim == latent
        label = ", ".join(format_value(v) for v in combo)
        rows.append(
            StudyRow(name, " x ".join(keys), label, default, run, dataset, latent_dim, tuple(chosen.items()), method)
        )
    return rows


SCALE_FACTOR = "classifier.standardize_embedding"


def embedding_scale_runs(config: dict, name: str) -> dict[str, str]:
    """For a crossed study that varies `classifier.standardize_embedding`: the
    runs whose UDM classifiers read the raw and the rescaled embedding, every
    other setting at the config's own ({} for any other study)."""
    study = config["studies"][name]
    # the measure reads UDM's logistic-regression weights
    if study.get("design") != "crossed" or study_method(config, name) != "udm":
        return {}
    factor = next((f for f in study["factors"] if f["key"] == SCALE_FACTOR), None)
    if factor is None or set(factor["values"]) != {True, False}:
        return {}
    others = [f for f in study["factors"] if f["key"] not in (SCALE_FACTOR, LATENT_FACTOR)]
    missing = [f["key"] for f in others if setting(config, f["key"]) not in f["values"]]
    if missing:
        _fail(
            f"studies.{name}.factors",
            f"'{missing[0]}' does not include the config's own value, so no run reads the embedding both ways "
            "with every other setting at its default",
        )
    default = bool(setting(config, SCALE_FACTOR))
    other = variant_run(study["dataset"], SCALE_FACTOR, not default)
    return {"raw": other if default else study["dataset"], "standardized": study["dataset"] if default else other}
