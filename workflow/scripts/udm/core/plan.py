"""From the config's experiments to the jobs the workflow needs.

An experiment is a named slice (dataset, languages, feature sets, negative
strategies, training fractions, latent sizes, methods).  The DAG is the union of
what the selected experiments need: a VAE or a classifier job shared by two
experiments is planned once.  Cross-key checks that JSON Schema cannot express
live here too, so a bad combination fails before any job runs, naming the key.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

from udm.core.errors import InputError
from udm.core.run_names import ALL_TRAINING, VARIANTS
from udm.core.studies import base_dataset, group_base, predefined_runs, study_method, study_rows
from udm.core.vocab import BASE_FEATURE_SETS, BUILTIN_INPUTS, FEATURE_GROUPS, TrainingFraction, feature_set_bases


@dataclass(frozen=True)
class Experiment:
    name: str
    dataset: str
    languages: tuple[str, ...]
    features: tuple[str, ...]
    negatives: tuple[str, ...]
    fractions: tuple[float, ...]
    latent_dims: tuple[int, ...]
    methods: tuple[str, ...]
    figures: tuple[str, ...] = field(default=())
    # the methods that read the VAE embedding (udm, plug-ins with input embedding)
    embedding_methods: tuple[str, ...] = field(default=())

    @property
    def udm_latents(self) -> tuple[int, ...]:
        """The latent sizes whose VAEs the experiment needs."""
        return self.latent_dims if self.embedding_methods else ()


def _fail(key: str, problem: str) -> None:
    raise InputError(None, f"config key '{key}': {problem}")


def load_experiments(config: dict, inputs: dict[str, str] | None = None) -> dict[str, Experiment]:
    """The experiments named in `run_experiments`, checked against the datasets
    and the methods: `inputs` maps every method the config can name to its
    input (`udm.models.methods.interface.method_inputs`; default: the built-ins)."""
    datasets = config["datasets"]
    inputs = dict(BUILTIN_INPUTS) if inputs is None else inputs
    selected = {}
    for name in config["run_experiments"]:
        if name not in config["experiments"]:
            _fail(
                "run_experiments",
                f"names experiment '{name}', which is not under 'experiments' "
                f"(known: {', '.join(sorted(config['experiments']))})",
            )
        raw = config["experiments"][name]
        key = f"experiments.{name}"
        dataset = raw["dataset"]
        if dataset not in datasets:
            _fail(
                f"{key}.dataset", f"dataset '{dataset}' is not under 'datasets' (known: {', '.join(sorted(datasets))})"
            )
        spec = datasets[dataset]
        for lang in raw["languages"]:
            if lang not in spec["languages"]:
                _fail(
                    f"{key}.languages",
                    f"language '{lang}' is not one of dataset '{dataset}''s languages {spec['languages']}",
                )
        for fs in raw["features"]:
            if len(set(feature_set_bases(fs))) < len(feature_set_bases(fs)):
                _fail(f"{key}.features", f"'{fs}' names a feature set twice; join different ones, e.g. kernel+cnn")
            for base in feature_set_bases(fs):
                if base not in BASE_FEATURE_SETS:
                    _fail(
                        f"{key}.features",
                        f"'{fs}': unknown feature set '{base}' (known: {', '.join(BASE_FEATURE_SETS)})",
                    )
                if base == "external" and not spec.get("features") and spec["source"] != "synthetic":
                    _fail(f"{key}.features", f"'{fs}' needs 'datasets.{dataset}.features' (an external feature table)")
                if base == "external" and spec["source"] == "synthetic":
                    _fail(
                        f"{key}.features",
                        f"the synthetic dataset '{dataset}' has no external feature table; use kernel or cnn",
                    )
                if base in ("kernel", "cnn") and spec["source"] == "files" and not spec.get("images"):
                    _fail(
                        f"{key}.features", f"'{base}' features need images, and 'datasets.{dataset}.images' is not set"
                    )
        latents = tuple(raw["latent_dims"])
        unknown = [m for m in raw["methods"] if m not in inputs]
        if unknown:
            _fail(
                f"{key}.methods",
                f"unknown method '{unknown[0]}' (known: {', '.join(sorted(inputs))}; "
                "declare your own under 'methods', see docs/methods.md)",
            )
        embedded = tuple(m for m in raw["methods"] if inputs[m] == "embedding")
        if embedded and not latents:
            _fail(f"{key}.latent_dims", f"method '{embedded[0]}' needs at least one latent size")
        fractions = _whole_percents(raw["fractions"], f"{key}.fractions")
        if "predefined" in raw["methods"]:
            _check_category_groups(config, name, raw["features"], dataset, spec)
        selected[name] = Experiment(
            name=name,
            dataset=dataset,
            languages=tuple(raw["languages"]),
            features=tuple(raw["features"]),
            negatives=tuple(raw["negatives"]),
            fractions=fractions,
            latent_dims=latents,
            methods=tuple(raw["methods"]),
            figures=tuple(raw["figures"]),
            embedding_methods=embedded,
        )
    for which in ("positives", "negatives"):
        lo, hi = config["evaluation"][which]
        if lo > hi:
            _fail(f"evaluation.{which}", f"range [{lo}, {hi}] has its minimum above its maximum")
    return selected


def _whole_percents(values, key: str) -> tuple[float, ...]:
    """Training fractions as exact whole percents (n / 100). A fraction that is
    not one would be rounded in its folder label ("p62" for 0.625) and lose its
    results; two that share a label would be mixed up."""
    out: dict[int, float] = {}
    for value in values:
        try:
            pct = TrainingFraction.of(value).percent
        except ValueError:
            _fail(
                key,
                f"{value} is not a whole percent: training fractions name result folders ('p10') and "
                "table columns ('10%'), so give them in steps of 0.01 (e.g. 0.1, 0.25, 1.0)",
            )
        if pct in out:
            _fail(key, f"{out[pct]} and {value} are both {pct}%: give each training fraction once")
        out[pct] = value
    return tuple(pct / 100.0 for pct in out)


def feature_set_groups(spec: dict, feature_set: str) -> list[str]:
    """The feature groups of a feature set on a dataset: the built-in extractors'
    (`FEATURE_GROUPS`) or the external table's (`datasets.<d>.features.groups`)."""
    groups: list[str] = []
    for base in feature_set_bases(feature_set):
        if base == "external":
            groups += list((spec.get("features") or {}).get("groups") or {})
        else:
            groups += list(FEATURE_GROUPS[base])
    return groups


def _check_category_groups(config: dict, name: str, feature_sets, dataset: str, spec: dict) -> None:
    """With categories to score, the predefined baseline needs every category's
    feature group (`classifier.category_groups`) in every feature set of the
    experiment; else it would silently cover only some categories' concepts.
    A files dataset without categories has no predefined concepts at all (the
    tables say "not available"), so there is nothing to check."""
    if spec["source"] != "synthetic" and not spec.get("categories"):
        return
    for fs in feature_sets:
        groups = feature_set_groups(spec, fs)
        for category, group in sorted(config["classifier"]["category_groups"].items()):
            if group_base(group) not in groups:
                _fail(
                    f"classifier.category_groups.{category}",
                    f"names feature group '{group}', which feature set '{fs}' of dataset '{dataset}' does not "
                    f"have (its groups: {', '.join(groups)}); experiment '{name}' runs the predefined baseline, "
                    f"which would skip every {category} concept. Map the category to one of those groups, or "
                    f"drop 'predefined' from experiments.{name}.methods",
                )


def study_experiments(config: dict, overrides: dict[str, dict], rows: list, inputs: dict[str, str]) -> list[Experiment]:
    """The slices the selected studies need: per study, one on its dataset (the
    default row and the latent sizes) and one per variant run of its rows (the
    study's method, at the latent sizes its rows read, and lr where a row reads
    the variant's LR)."""
    raws, runs = {}, {}
    for name in config["run_studies"]:
        study = config["studies"][name]
        method = study_method(config, name)
        own = [r for r in rows if r.study == name]
        latents = {int(study["latent_dim"])} | {
            r.latent_dim for r in own if r.method_run == study["dataset"] and r.latent_dim is not None
        }
        raw = {
            "dataset": study["dataset"],
            "languages": [study["language"]],
            "features": list(study["features"]),
            "negatives": [study["negatives"]],
            "fractions": list(study["fractions"]),
            "latent_dims": sorted(latents),
            "methods": ["lr", method],
            "figures": [],
        }
        raws[name], runs[name] = raw, study["dataset"]
        predefined = predefined_runs(config, name)
        for run in predefined:  # the predefined baseline on one feature set, category-matched groups remapped
            key = f"{name}{VARIANTS}{run.split(VARIANTS)[1]}"
            raws[key] = {**raw, "features": [study["predefined"]["features"]], "methods": ["predefined"]}
            runs[key] = run
        if predefined:  # the default run's category-matched predefined baseline on that feature set
            raws[f"{name}/predefined"] = {
                **raw,
                "features": [study["predefined"]["features"]],
                "methods": ["predefined"],
            }
            runs[f"{name}/predefined"] = study["dataset"]
        for run in overrides:
            if run in predefined or not any(r.method_run == run for r in own):
                continue
            variant_latents = sorted({r.latent_dim for r in own if r.method_run == run and r.latent_dim is not None})
            methods = ["lr", method] if any(r.lr_run == run for r in own) else [method]
            key = f"{name}{VARIANTS}{run.split(VARIANTS)[1]}"
            raws[key] = {**raw, "latent_dims": variant_latents, "methods": methods}
            runs[key] = run
    checked = load_experiments({**config, "experiments": raws, "run_experiments": list(raws)}, inputs)
    return [replace(e, dataset=runs[key]) for key, e in checked.items()]


class Plan:
    """What the selected experiments and studies need, keyed the way the rules'
    wildcards are. A *run* is a dataset or one of its study variants
    (``<dataset>/variants/<name>``, see `udm.core.studies`)."""

    def __init__(self, config: dict, inputs: dict[str, str] | None = None):
        """`inputs`: every method the config can name and its input
        (`udm.models.methods.interface.method_inputs`, which imports and checks the
        plug-ins); default: the built-in methods only."""
        self.config = config
        self.inputs = dict(BUILTIN_INPUTS) if inputs is None else dict(inputs)
        inputs = self.inputs
        self.experiments = load_experiments(config, inputs)
        self.study_rows, self.variant_overrides = study_rows(config, inputs)
        self.internal = study_experiments(config, self.variant_overrides, self.study_rows, inputs)

    def datasets(self) -> list[str]:
        """The datasets (no variant runs): the dataset-level stages' targets."""
        named = {e.dataset for e in self.experiments.values()}
        return sorted(named | {base_dataset(e.dataset) for e in self.internal})

    def runs(self) -> list[str]:
        """Every dataset and variant run with classifiers to train."""
        return sorted({e.dataset for e in [*self.experiments.values(), *self.internal]})

    def _of(self, dataset: str) -> list[Experiment]:
        return [e for e in [*self.experiments.values(), *self.internal] if e.dataset == dataset]

    def section(self, run: str, name: str) -> dict:
        """A config section as the run sees it (a variant's override merged in)."""
        # a copy of that section only: building the DAG asks this hundreds of times
        return {**copy.deepcopy(self.config[name]), **self.variant_overrides.get(run, {}).get(name, {})}

    def method_params(self, run: str) -> dict[str, dict]:
        """The parameters a variant run changes of methods beyond the paper's:
        {method: {name: value}} (a study of `methods.<method>.params.<name>`)."""
        return self.variant_overrides.get(run, {}).get("methods", {})

    def labels_run(self, run: str) -> str:
        """The run whose labels and negatives `run` reads (its own if it changes them)."""
        changes = self.variant_overrides.get(run, {})
        return run if ("labels" in changes or "negatives" in changes) else base_dataset(run)

    def vae_run(self, run: str) -> str:
        """The run whose VAEs `run` reads (its own if it changes a VAE setting)."""
        return run if "vae" in self.variant_overrides.get(run, {}) else base_dataset(run)

    def experiment_names(self, dataset: str) -> list[str]:
        """The named experiments of a dataset (each has tables; studies have their own)."""
        return sorted(e.name for e in self.experiments.values() if e.dataset == dataset)

    def languages(self, dataset: str) -> list[str]:
        """Languages whose descriptions are tokenized: all of the dataset's."""
        return list(self.config["datasets"][base_dataset(dataset)]["languages"])

    def label_languages(self, dataset: str) -> list[str]:
        return sorted({lang for e in self._of(dataset) for lang in e.languages})

    def fractions(self, dataset: str, language: str | None = None) -> list[float]:
        return sorted(
            {f for e in self._of(dataset) if language is None or language in e.languages for f in e.fractions}
        )

    def strategies(self, dataset: str, language: str) -> list[str]:
        return sorted({s for e in self._of(dataset) if language in e.languages for s in e.negatives})

    def feature_sets(self, dataset: str) -> list[str]:
        return sorted({fs for e in self._of(dataset) for fs in e.features})

    def base_feature_sets(self, dataset: str) -> list[str]:
        return sorted({b for fs in self.feature_sets(dataset) for b in feature_set_bases(fs)})

    def classifier_jobs(self, dataset: str) -> list[tuple[str, str]]:
        """(feature set, fraction label) pairs, one classifier job each."""
        return sorted(
            {(fs, TrainingFraction.of(f).path) for e in self._of(dataset) for fs in e.features for f in e.fractions}
        )

    def vae_subset(self, dataset: str, pct: str) -> str:
        """The images a VAE is pretrained on, as the label of its embeddings'
        folder: "all" (every training-fold image, the paper's protocol,
        `vae.pretrain_on: all_training`) or the fraction's label ("p10": the
        labelled images only, `vae.pretrain_on: labelled`)."""
        return ALL_TRAINING if self.section(dataset, "vae")["pretrain_on"] == "all_training" else pct

    def vae_jobs(self, dataset: str) -> list[tuple[str, str, int]]:
        """(feature set, VAE subset, latent size): one set of VAEs (a VAE per fold
        and seed) each. With the paper's protocol one serves every fraction."""
        return sorted(
            {
                (fs, self.vae_subset(dataset, TrainingFraction.of(f).path), L)
                for e in self._of(dataset)
                for fs in e.features
                for f in e.fractions
                for L in e.udm_latents
            }
        )

    def vae_feature_sets(self, dataset: str) -> list[str]:
        """Feature sets with at least one VAE: one pretraining job each."""
        return sorted({fs for (fs, _, _) in self.vae_jobs(dataset)})

    def vae_runs(self, dataset: str, feature_set: str) -> list[dict]:
        """What one pretraining job trains: per VAE subset, the latent sizes."""
        subsets = sorted({p for (fs, p, _) in self.vae_jobs(dataset) if fs == feature_set})
        return [{"subset": p, "latent_dims": self.latents(dataset, feature_set, p)} for p in subsets]

    def classifier_runs(self, dataset: str, feature_set: str) -> list[dict]:
        """What one classifier job trains: per training fraction, its settings and
        the VAE subset whose embeddings its UDM classifiers read."""
        pcts = sorted({p for (fs, p) in self.classifier_jobs(dataset) if fs == feature_set})
        return [
            {"pct": p, "vae_subset": self.vae_subset(dataset, p), "settings": self.settings(dataset, feature_set, p)}
            for p in pcts
        ]

    def classifier_methods(self, dataset: str, feature_set: str) -> list[str]:
        """The methods one classifier job trains (their declarations are its
        parameters: `udm.models.methods.interface.job_params`)."""
        return sorted(
            {m for run in self.classifier_runs(dataset, feature_set) for s in run["settings"] for m in s["methods"]}
        )

    def classifier_languages(self, dataset: str, feature_set: str) -> list[str]:
        return sorted({s["language"] for run in self.classifier_runs(dataset, feature_set) for s in run["settings"]})

    def latents(self, dataset: str, feature_set: str, subset: str) -> list[int]:
        return sorted({L for (fs, p, L) in self.vae_jobs(dataset) if fs == feature_set and p == subset})

    def settings(self, dataset: str, feature_set: str, pct: str) -> list[dict]:
        """What one classifier job trains: per (language, negatives), the methods and latent sizes."""
        merged: dict[tuple[str, str], dict] = {}
        for e in self._of(dataset):
            if feature_set not in e.features or pct not in {TrainingFraction.of(f).path for f in e.fractions}:
                continue
            for lang in e.languages:
                for neg in e.negatives:
                    entry = merged.setdefault((lang, neg), {"methods": set(), "latent_dims": set()})
                    entry["methods"].update(e.methods)
                    entry["latent_dims"].update(e.udm_latents)
        return [
            {
                "language": lang,
                "negatives": neg,
                "methods": sorted(v["methods"]),
                "latent_dims": sorted(v["latent_dims"]),
            }
            for (lang, neg), v in sorted(merged.items())
        ]

    def figures(self, dataset: str) -> list[tuple[str, str]]:
        return sorted({(e.name, fig) for e in self.experiments.values() if e.dataset == dataset for fig in e.figures})
