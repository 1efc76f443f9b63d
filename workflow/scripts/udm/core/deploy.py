"""Using what was learned: which final models the `models` target trains
(config `models`) and what the `predict` target applies them to (config
`predict`). Cross-key checks live here, so a bad combination fails before any
job runs, naming the key. Light on purpose: the workflow reads it at parse time.

Final models are trained on every instance of a dataset - no held-out fold -
for each of its languages and feature sets; they are stored with fold
`FINAL_FOLD` in the ``classifiers`` and ``standardization`` artifacts.
"""

from __future__ import annotations

from udm.core.errors import InputError
from udm.core.run_names import VARIANTS
from udm.core.vocab import BASE_FEATURE_SETS, TrainingFraction, feature_set_bases

# the fold of a final model (trained on all instances; no fold is held out)
FINAL_FOLD = -1
# the bases a feature set computed from images may have
IMAGE_BASES = ("kernel", "cnn")


def _fail(key: str, problem: str) -> None:
    raise InputError(None, f"config key '{key}': {problem}")


def check_feature_set(spec: dict, dataset: str, fs: str, key: str) -> None:
    """A feature set the dataset can compute (as the experiments' check)."""
    for base in feature_set_bases(fs):
        if base not in BASE_FEATURE_SETS:
            _fail(key, f"'{fs}': unknown feature set '{base}' (known: {', '.join(BASE_FEATURE_SETS)})")
        if base == "external" and not spec.get("features"):
            _fail(key, f"'{fs}' needs 'datasets.{dataset}.features' (an external feature table)")
        if base in IMAGE_BASES and spec["source"] == "files" and not spec.get("images"):
            _fail(key, f"'{base}' features need images, and 'datasets.{dataset}.images' is not set")


def language_settings(settings: dict, languages, latent_dims: list[int]) -> list[dict]:
    """The fold driver's settings entries (`TrainingRequest.settings`) of a
    final-model job's `settings` (`Deploy.settings`, `Deploy.cv_settings`):
    one per language, sorted. Shared by the final models and their
    calibration's cross-validation, which must train the same settings."""
    return [
        {
            "language": lang,
            "negatives": settings["negatives"],
            "methods": settings["methods"],
            "latent_dims": list(latent_dims),
        }
        for lang in sorted(languages)
    ]


class Deploy:
    """The final model sets (dataset, feature set) and the prediction input.

    `plan` is the experiments' `udm.core.plan.Plan`: by default the final
    models cover the datasets, and per dataset the feature sets, that the
    experiments use."""

    def __init__(self, config: dict, plan):
        self.config = config
        self.models = config["models"]
        datasets = config["datasets"]
        self.datasets = list(self.models["datasets"] or plan.datasets())
        for d in self.datasets:
            if d not in datasets:
                _fail(
                    "models.datasets", f"dataset '{d}' is not under 'datasets' (known: {', '.join(sorted(datasets))})"
                )
        self._features = {}
        for d in self.datasets:
            sets = self.models["features"] or plan.feature_sets(d) or self._default_features(d)
            for fs in sets:
                check_feature_set(datasets[d], d, fs, "models.features")
            self._features[d] = list(sets)
            self.languages(d)  # fails early when none of models.languages fits
        unknown = [m for m in self.models["methods"] if m not in plan.inputs]
        if unknown:
            _fail("models.methods", f"unknown method '{unknown[0]}' (known: {', '.join(sorted(plan.inputs))})")
        self._inputs = plan.inputs
        self._plan = plan
        self.predict = self._check_predict(config.get("predict"))

    def _default_features(self, dataset: str) -> list[str]:
        spec = self.config["datasets"][dataset]
        return ["kernel"] if spec["source"] == "synthetic" or spec.get("images") else ["external"]

    def languages(self, dataset: str) -> list[str]:
        """The languages a dataset's final models learn words in."""
        own = list(self.config["datasets"][dataset]["languages"])
        wanted = self.models["languages"]
        if not wanted:
            return own
        kept = [lang for lang in wanted if lang in own]
        if not kept:
            _fail("models.languages", f"none of {wanted} is a language of dataset '{dataset}' ({own})")
        return kept

    def feature_sets(self, dataset: str) -> list[str]:
        if dataset in self._features:
            return self._features[dataset]
        return self._default_features(dataset)

    def jobs(self) -> list[tuple[str, str]]:
        """(dataset, feature set): one final-model job each, the `models` target."""
        return sorted((d, fs) for d in self.datasets for fs in self._features[d])

    def label_jobs(self) -> list[tuple[str, str]]:
        return sorted({(d, lang) for d, _ in self.jobs() + self.predict_jobs() for lang in self.languages(d)})

    def predict_jobs(self) -> list[tuple[str, str]]:
        return [(self.predict["dataset"], self.predict["feature_set"])] if self.predict else []

    def settings(self) -> dict:
        """What a final-model job trains, besides the dataset's languages."""
        m = self.models
        return {
            # the methods that read the VAE embedding: the job trains VAEs for them
            "embedding_methods": sorted(k for k in m["methods"] if self._inputs[k] == "embedding"),
            "methods": sorted(m["methods"]),
            "latent_dim": int(m["latent_dim"]),
            "negatives": m["negatives"],
            "n_seeds": int(m["n_seeds"]),
        }

    def vae_subset(self, dataset: str) -> str:
        """The experiments' fold-wise VAEs at full data (`Plan.vae_subset`):
        the folder the calibration's cross-validation reads UDM's embedding from."""
        return self._plan.vae_subset(dataset, TrainingFraction.of(1.0).path)

    def cv_settings(self, dataset: str, fs: str) -> dict | None:
        """`settings` as the calibration's cross-validation of (dataset, fs)
        trains them: a method that reads the VAE embedding only where the
        experiments pretrain fold-wise VAEs of the latent size at full data
        (nothing else trains VAEs per fold); None when no method is left, and
        every map is then the identity."""
        s = self.settings()
        has_vaes = s["latent_dim"] in self._plan.latents(dataset, fs, self.vae_subset(dataset))
        embedded = s["embedding_methods"] if has_vaes else []
        methods = [m for m in s["methods"] if m in embedded or m not in s["embedding_methods"]]
        return {**s, "methods": methods, "embedding_methods": embedded} if methods else None

    def _check_predict(self, raw: dict | None) -> dict | None:
        if not raw or not raw.get("name"):  # the schema fills in defaults; a name says it is set
            return None
        datasets = self.config["datasets"]
        d = raw["dataset"]
        if VARIANTS in d or d not in datasets:
            _fail("predict.dataset", f"'{d}' is not a dataset under 'datasets' (known: {', '.join(sorted(datasets))})")
        images, table = raw.get("images"), raw.get("features")
        if bool(images) == bool(table):
            _fail("predict", "give exactly one of 'images' (a folder of RGB-D images) and 'features' (a feature table)")
        sets = self.feature_sets(d)
        fs = raw.get("feature_set")
        if fs is None:
            if images:
                usable = [s for s in sets if all(b in IMAGE_BASES for b in feature_set_bases(s))]
            else:
                usable = [s for s in sets if s == "external"] or sets
            if not usable:
                _fail("predict.feature_set", f"none of dataset '{d}''s model feature sets {sets} can be computed")
            fs = next((s for s in raw.get("preferred_features", ()) if s in usable), usable[0])
        check_feature_set(datasets[d], d, fs, "predict.feature_set")
        if images and "external" in feature_set_bases(fs):
            _fail("predict.feature_set", f"'{fs}' reads an external feature table; new images give kernel or cnn")
        languages = self.languages(d)
        language = raw.get("language") or languages[0]
        if language not in languages:
            _fail("predict.language", f"'{language}' is not among the final models' languages {languages}")
        methods = list(self.models["methods"])
        method = raw.get("method") or ("udm" if "udm" in methods else methods[0])
        if method not in methods:
            _fail("predict.method", f"'{method}' is not among models.methods {methods}")
        return {**raw, "feature_set": fs, "language": language, "method": method}
