"""Which tables of a run each group of the paper's claims reads (config `claims`).

Light (no pandas): the workflow calls it while it parses, to name the claims
rule's inputs. A group whose experiment or study the run does not run is kept,
with the reason, so the claims table says why it has no figure.
"""

from __future__ import annotations

# group -> the experiment's tables it reads (suffixes of results/<d>/tables/<experiment>)
EXPERIMENT_TABLES: dict[str, tuple[str, ...]] = {
    "table1": ("", "_paired", "_per_category"),
    "low_resource": ("", "_paired"),
    "multilingual": ("_paired",),
    "larger": ("_paired",),
    "cnn_minimum": ("",),
}
# group -> a study's table (results/<d>/tables/<study>.csv)
STUDY_GROUPS: tuple[str, ...] = ("sensitivity",)
SPEC_KEYS = ("languages", "features", "negatives", "fractions", "latent_dims", "methods")


def claim_sources(config: dict) -> dict[str, dict]:
    """group -> {name, dataset, run, reason, tables: {suffix: path}, spec}."""
    chosen = config["claims"]
    sources = {}
    for group, suffixes in EXPERIMENT_TABLES.items():
        sources[group] = _experiment_source(config, group, chosen.get(group), suffixes)
    for group in STUDY_GROUPS:
        sources[group] = _study_source(config, group, chosen.get(group))
    return sources


def _absent(name, reason: str) -> dict:
    return {"name": name, "dataset": None, "run": False, "reason": reason, "tables": {}, "spec": {}}


def _experiment_source(config: dict, group: str, name, suffixes) -> dict:
    if name is None:
        return _absent(None, f"config claims.{group} is null")
    if name not in config["experiments"]:
        raise ValueError(
            f"config claims.{group}: {name!r} is not an experiment of config `experiments` "
            f"(known: {', '.join(sorted(config['experiments']))}); null leaves the group out"
        )
    if name not in config["run_experiments"]:
        return _absent(name, f"experiment {name} was not run (config run_experiments)")
    exp = config["experiments"][name]
    d = exp["dataset"]
    return {
        "name": name,
        "dataset": d,
        "run": True,
        "reason": None,
        "tables": {s: f"results/{d}/tables/{name}{s}.csv" for s in suffixes},
        "spec": {k: exp[k] for k in SPEC_KEYS if k in exp},
    }


def _study_source(config: dict, group: str, name) -> dict:
    if name is None:
        return _absent(None, f"config claims.{group} is null")
    if name not in config.get("studies", {}) or name not in config["run_studies"]:
        return _absent(name, f"study {name} was not run (e.g. --configfile config/studies/{name}.yaml)")
    study = config["studies"][name]
    d = study["dataset"]
    spec = {"languages": [study["language"]], "features": study["features"], "fractions": study["fractions"]}
    return {
        "name": name,
        "dataset": d,
        "run": True,
        "reason": None,
        "tables": {"": f"results/{d}/tables/{name}.csv"},
        "spec": spec,
    }


def claim_inputs(sources: dict[str, dict]) -> dict[str, str]:
    """The claims rule's named inputs: '<group><suffix>' -> table path."""
    return {f"{group}{suffix}": path for group, s in sources.items() for suffix, path in s["tables"].items()}
