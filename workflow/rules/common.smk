# Shared helpers: config validation (the schema fills in every default), the
# experiment plan, input functions. No rules here. Parsing imports only the
# library's light modules (no torch, cv2, scipy).

import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

validate(config, schema="../schemas/config.schema.yaml")

# the library (workflow/scripts) is on sys.path: the Snakefile puts it there
from udm.core.code_digest import Library  # noqa: E402
from udm.core.deploy import Deploy  # noqa: E402
from udm.core.plan import Plan  # noqa: E402
from udm.core.shards import SHARD_PATTERN, shard_names, shard_size  # noqa: E402
from udm.core.studies import (  # noqa: E402
    base_dataset,
    embedding_scale_runs,
    format_value,
    method_display,
    predefined_runs,
    study_method,
)
from udm.core.figure_kinds import FIGURE_KINDS  # noqa: E402
from udm.core.vocab import FIGURE_TITLES, FIGURES, TABLE_KINDS, TrainingFraction, feature_set_bases  # noqa: E402
from udm.data.ingest.manifest import (  # noqa: E402
    check_image_folder,
    image_count_bound,
    image_manifest_digest,
    instance_inputs_digest,
    source_digest,
    source_files,
    visual_inputs_digest,
)
from udm.data.synthetic.params import check_synthetic_datasets  # noqa: E402
from udm.data.table_header import check_predict_table  # noqa: E402
from udm.models.methods.interface import job_params, resolve  # noqa: E402
from udm.models.methods.study_params import check_study_params, with_params  # noqa: E402
from udm.report.claim_sources import claim_inputs, claim_sources  # noqa: E402

# every method the config can name: built-ins and plug-ins (imported and checked here)
METHODS = resolve(config["methods"])
PLAN = Plan(config, {name: m.input for name, m in METHODS.items()})
# a study's values of a method's own parameters: each must be one the method accepts
check_study_params(config, METHODS)
check_synthetic_datasets(config["datasets"], config["cv"]["n_folds"])
DATASETS = PLAN.datasets()
# the cross-validation's folds; with `scale_out.fold_jobs` the VAE and
# classifier stages run a job per (feature set, fold), in these paths (a
# workstation's one job per feature set trains every fold: no start-up per fold)
FOLDS = list(range(config["cv"]["n_folds"]))
FOLD_JOBS = bool(config.get("scale_out", {}).get("fold_jobs", False))
FOLD_DIR = "fold{fold}/" if FOLD_JOBS else ""
# the experiments and the study each group of the paper's claims reads (config `claims`)
CLAIM_SOURCES = claim_sources(config)
# the final models (`models`) and what `predict` applies them to
DEPLOY = Deploy(config, PLAN)
if DEPLOY.predict:  # a prediction table the final models cannot read fails now, not after training them
    check_predict_table(config, DEPLOY.predict, DEPLOY.feature_sets(DEPLOY.predict["dataset"]))
# an empty image folder fails now, not after the final models are trained
if DEPLOY.predict and DEPLOY.predict.get("images"):
    check_image_folder(DEPLOY.predict["images"], "predict.images")


wildcard_constraints:
    # a dataset, or a study's variant run of it: <dataset>/variants/<key>_<value>
    dataset="[A-Za-z0-9_]+(/variants/[A-Za-z0-9_.+-]+)?",
    lang="[a-z]{2,3}",
    fs="[a-z]+(\\+[a-z]+)*",
    base="kernel|cnn|external",
    pct="p[0-9]+",
    latent="[0-9]+",
    fold="[0-9]+",
    # alternations of the known names, so "low_resource_low_resource_curves.png"
    # and "table1_all_concepts.csv" split into experiment and file unambiguously
    experiment="|".join(sorted(config["experiments"], key=len, reverse=True)),
    figure="|".join(FIGURES),
    study="|".join(sorted(config["studies"], key=len, reverse=True)) or "no_study",


# the rule scripts and the library they import
SCRIPTS = Path(workflow.basedir) / "workflow" / "scripts"
LIBRARY = Library(SCRIPTS)


def code_digest(script):
    """Params: a digest of a rule script and of the library modules it imports,
    at any depth (udm.core.code_digest). Editing one reruns exactly the jobs
    whose stage imports it, and what follows; comments and formatting do not
    count. This is the workflow's code trigger: the profiles leave out
    Snakemake's own, which reruns a script rule whenever the script's mtime is
    newer than its outputs (a touch, a fresh clone, a branch switched back)."""
    path = SCRIPTS / f"{script}.py"
    return f"{LIBRARY.parse(path)[1]}:{LIBRARY.digest(path)}"


def stage_params(value):
    """A config section as a job parameter, keys sorted at every level: Snakemake
    reruns a job when its params change, and the order keys were written in
    (two config files, a reformatted YAML) is not a change."""
    if isinstance(value, dict):
        return {k: stage_params(value[k]) for k in sorted(value)}
    if isinstance(value, list):
        return [stage_params(v) for v in value]
    return value


def dataset_file(dataset, name):
    """One of the dataset stage's outputs (prepare_dataset), for a dataset or
    one of its variant runs (which share the dataset's)."""
    return expand(getattr(rules.prepare_dataset.output, name), dataset=base_dataset(dataset))[0]


def from_dataset(pattern):
    """Input function: `pattern` for the job's wildcards, with a variant run
    reading its dataset's file (stages upstream of every study setting)."""
    return lambda wc: expand(pattern, **{**dict(wc.items()), "dataset": base_dataset(wc.dataset)})[0]


def ancient_from_dataset(pattern):
    """from_dataset, as an `ancient` input: its timestamp does not count."""
    find = from_dataset(pattern)
    return lambda wc: ancient(find(wc))


def section(name):
    """Params function: a config section as the job's run sees it."""
    return lambda wc: stage_params(PLAN.section(wc.dataset, name))


def method_params(names, run=None):
    """The declarations of `names` beyond the paper's methods as a job
    parameter (module, parameters, a plug-in's source digest): editing a
    plug-in reruns exactly the jobs that use it. A study's variant `run` gives
    its method the parameters it varies (udm.core.studies)."""
    changes = PLAN.method_params(run) if run else {}
    return stage_params(
        job_params({m: with_params(METHODS[m], changes.get(m, {}), f"methods.{m}.params") for m in names})
    )


def has_images(dataset):
    spec = config["datasets"][dataset]
    return spec["source"] == "synthetic" or bool(spec.get("images"))


_IMAGE_BOUNDS = {}


def image_shards(dataset, batch=1):
    """The shard names of a dataset's images (udm.core.shards): config
    scale_out.shard_images images each, rounded up to whole batches of `batch`."""
    if dataset not in _IMAGE_BOUNDS:  # a files dataset's folder is walked once a parse
        _IMAGE_BOUNDS[dataset] = image_count_bound(config["datasets"][dataset])
    return shard_names(_IMAGE_BOUNDS[dataset], shard_size(config["scale_out"]["shard_images"], batch))


def feature_shards(wc):
    """The shard files merge_features joins; a CNN shard holds whole batches,
    and the external table, which reads no image, is one shard."""
    if wc.base == "external":
        names = shard_names(0, 1)
    else:
        names = image_shards(wc.dataset, config["features"]["cnn"]["batch_size"] if wc.base == "cnn" else 1)
    return expand(rules.extract_features.output.table, dataset=wc.dataset, base=wc.base, shard=names)


def per_language(rule_output, dataset, languages):
    return expand(rule_output, dataset=dataset, lang=languages)


def feature_inputs(wc):
    return expand(rules.merge_features.output.table, dataset=base_dataset(wc.dataset), base=feature_set_bases(wc.fs))


def classifier_inputs(wc):
    d = wc.dataset
    languages = PLAN.classifier_languages(d, wc.fs)
    labels_run = PLAN.labels_run(d)
    inputs = {
        "solver": rules.compile_solver.output.marker,
        "features": feature_inputs(wc),
        "labels": per_language(rules.select_negatives.output.labels, labels_run, languages),
        "negatives": per_language(rules.select_negatives.output.negatives, labels_run, languages),
        "images": dataset_file(d, "images"),
        "folds": dataset_file(d, "folds"),
        "categories": dataset_file(d, "concept_categories"),
    }
    if wc.fs in PLAN.vae_feature_sets(d):
        # a fold job reads its fold's own VAEs: it waits for no other fold
        folds = {"fold": wc.fold} if FOLD_JOBS else {}
        inputs["embeddings"] = expand(rules.pretrain_vae.output.embeddings, dataset=PLAN.vae_run(d), fs=wc.fs, **folds)[
            0
        ]
    return inputs


# at most this many solver calls of one classifier job at once (memory: mem_mb)
MAX_CLASSIFIER_THREADS = 4


def run_cores():
    """The run's --cores; None under an executor that sets none (SLURM: each
    job's resources come from the profile)."""
    try:
        return workflow.cores
    except WorkflowError:
        return None


def job_threads():
    """The threads of the run's jobs, as the platform record gives them."""
    cores = run_cores()
    return {
        "run_cores": cores if cores is not None else "set by the executor's profile",
        "classifier_job_threads": classifier_threads(None) if cores is not None else "set by the executor's profile",
        "torch_threads": "1 per VAE and per CNN batch (fixed by the library)",
    }


def classifier_threads(wc):
    """The cores each classifier job can use without taking them from another:
    1 when the configured classifier jobs (one per feature set and fold)
    outnumber the cores (one-thread jobs pack better, docs/performance.md),
    else the cores shared among them."""
    n_jobs = (len(FOLDS) if FOLD_JOBS else 1) * sum(len(PLAN.feature_sets(run)) for run in PLAN.runs())
    return max(1, min(MAX_CLASSIFIER_THREADS, workflow.cores // max(n_jobs, 1)))


def evaluation_labels(wc):
    run = PLAN.labels_run(wc.dataset)
    return per_language(rules.select_negatives.output.labels, run, PLAN.label_languages(wc.dataset))


def vae_tables():
    """The rule that writes a feature set's VAE tables (every fold's)."""
    return rules.merge_vae_folds if FOLD_JOBS else rules.pretrain_vae


def classifier_tables():
    """The rule that writes a feature set's prediction and classifier tables."""
    return rules.merge_classifier_folds if FOLD_JOBS else rules.train_classifiers


def prediction_files(dataset, output="predictions"):
    return expand(getattr(classifier_tables().output, output), dataset=dataset, fs=PLAN.feature_sets(dataset))


def table_outputs(dataset, experiment):
    return [
        f"results/{dataset}/tables/{experiment}{suffix}.{ext}"
        for suffix in TABLE_KINDS
        for ext in ("csv", "md", "html")
    ]


def table_output_patterns():
    """Named outputs: CSV and Markdown, and an HTML page of each table for the
    HTML report (a browser shows it inline; a CSV it could only download)."""
    outputs = {}
    for suffix in TABLE_KINDS:
        path = f"results/{{dataset}}/tables/{{experiment}}{suffix}"
        name = f"table{suffix}"
        outputs[f"{name}_csv"] = f"{path}.csv"
        outputs[f"{name}_md"] = f"{path}.md"
        outputs[f"{name}_html"] = report(
            f"{path}.html",
            caption=f"../report/table{suffix}.rst",
            category="Tables",
            subcategory="{experiment}",
            labels={"table": TABLE_KINDS[suffix], "experiment": "{experiment}", "dataset": "{dataset}"},
        )
    return outputs


def table_params(wc):
    """What make_tables reads of an experiment (not its figures)."""
    exp = PLAN.experiments[wc.experiment].__dict__
    return {k: v for k, v in exp.items() if k != "figures"}


def figure_params(wc):
    """What plot_figure reads of an experiment."""
    exp = PLAN.experiments[wc.experiment].__dict__
    params = {k: v for k, v in exp.items() if k not in ("figures", "name", "dataset")}
    if "losses" in FIGURE_KINDS[wc.figure].reads:  # the folders of the VAEs behind the experiment's fractions
        params["vae_subsets"] = sorted(
            {PLAN.vae_subset(wc.dataset, TrainingFraction.of(f).path) for f in exp["fractions"]}
        )
    return params


def figure_inputs(wc):
    """What a figure job reads: the inputs its kind names (udm.core.figure_kinds)."""
    d = wc.dataset
    exp = PLAN.experiments[wc.experiment]
    reads = FIGURE_KINDS[wc.figure].reads
    inputs = {}
    if "losses" in reads:  # the losses alone: drawn once the VAEs are trained, not after the evaluation
        inputs["losses"] = expand(vae_tables().output.embeddings, dataset=d, fs=exp.features if exp.udm_latents else [])
    if "scores" in reads:
        inputs["scores"] = expand(rules.evaluate_predictions.output.scores, dataset=d)[0]
    if "predictions" in reads:
        inputs["predictions"] = expand(classifier_tables().output.predictions, dataset=d, fs=exp.features)
        inputs["labels"] = per_language(rules.select_negatives.output.labels, d, exp.languages)
        inputs["images"] = dataset_file(d, "images")
        inputs["instances"] = dataset_file(d, "instances")  # objects grouped by class
    return inputs


def study_runs(study):
    """The runs whose metrics a study reads: its dataset and its variant runs."""
    rows = [r for r in PLAN.study_rows if r.study == study]
    predefined = predefined_runs(config, study)
    return sorted({r.method_run for r in rows} | {r.lr_run for r in rows} | set(predefined))


def predefined_run_params(study):
    """Which run holds each predefined-baseline variant of a study's table."""
    runs = {entry["group"]: run for run, entry in predefined_runs(config, study).items()}
    return {"matched": config["studies"][study]["dataset"], **runs} if runs else {}


def study_display(study):
    """How a study's titles name its method ('UDM', 'centroid')."""
    return method_display(study_method(config, study))


def study_row_params(study):
    return [
        {
            "factor": r.factor,
            "value_label": format_value(r.value),
            "label": r.label,
            "default": r.default,
            "method": r.method,
            "method_run": r.method_run,
            "lr_run": r.lr_run,
            "latent_dim": r.latent_dim,
            "settings": [[key, format_value(value)] for key, value in r.settings],
        }
        for r in PLAN.study_rows
        if r.study == study
    ]


def embedding_scale_inputs(wc):
    """What measure_embedding_scale reads: the study's dataset's embeddings and
    the classifiers of the runs that read them raw and rescaled."""
    study = config["studies"][wc.study]
    runs = embedding_scale_runs(config, wc.study)
    return {
        "embeddings": [
            expand(vae_tables().output.embeddings, dataset=PLAN.vae_run(wc.dataset), fs=fs)[0]
            for fs in study["features"]
        ],
        **{
            label: [expand(classifier_tables().output.classifiers, dataset=run, fs=fs)[0] for fs in study["features"]]
            for label, run in runs.items()
        },
    }


def study_outputs(study):
    """A study's table and figure: a forest plot of its rows, or for a crossed
    study a heat map of its cells."""
    d = config["studies"][study]["dataset"]
    tables = [f"results/{d}/tables/{study}.{ext}" for ext in ("csv", "md")]
    if embedding_scale_runs(config, study):
        tables += [f"results/{d}/tables/{study}_scale.{ext}" for ext in ("csv", "md")]
    if config["studies"][study]["design"] == "crossed":
        return tables + [f"results/{d}/figures/{study}_heatmap.{ext}" for ext in ("png", "pdf")]
    tables += [f"results/{d}/tables/{study}_predefined.{ext}" for ext in ("csv", "md")]
    return tables + [f"results/{d}/figures/{study}_forest.{ext}" for ext in ("png", "pdf")]


def final_cv_inputs(wc):
    """What cross_validate_final_models reads: the final models' features and
    the dataset's folds, the labels and negatives of each fold under their
    label rule, and for UDM the experiments' fold-wise VAEs."""
    d, fs = wc.dataset, wc.fs
    inputs = {
        "solver": rules.compile_solver.output.marker,
        "features": feature_inputs(wc),
        "images": dataset_file(d, "images"),
        "folds": dataset_file(d, "folds"),
        "categories": dataset_file(d, "concept_categories"),
        "labels": per_language(rules.select_calibration_negatives.output.labels, d, DEPLOY.languages(d)),
        "negatives": per_language(rules.select_calibration_negatives.output.negatives, d, DEPLOY.languages(d)),
    }
    if (DEPLOY.cv_settings(d, fs) or {}).get("embedding_methods"):
        inputs["embeddings"] = expand(vae_tables().output.embeddings, dataset=PLAN.vae_run(d), fs=fs)[0]
    return inputs


def calibration_inputs(wc):
    """What calibrate_final_models reads: the final labels (base rates) and,
    where the final models' setting is cross-validated, its out-of-fold
    probabilities with the folds' labels under the same label rule (without
    them every map is the identity)."""
    d, fs = wc.dataset, wc.fs
    languages = DEPLOY.languages(d)
    inputs = {
        "final_labels": per_language(rules.select_final_negatives.output.labels, d, languages),
        "images": dataset_file(d, "images"),
    }
    if DEPLOY.cv_settings(d, fs):
        inputs["predictions"] = expand(rules.cross_validate_final_models.output.predictions, dataset=d, fs=fs)
        inputs["labels"] = per_language(rules.select_calibration_negatives.output.labels, d, languages)
    return inputs


def calibration_outputs(kind):
    """The calibration table (kind "tables") or figure ("figures") of every
    dataset with final models."""
    if kind == "tables":
        return [f"results/{d}/tables/calibration.{ext}" for d in DEPLOY.datasets for ext in ("csv", "md")]
    return [f"results/{d}/figures/calibration.{ext}" for d in DEPLOY.datasets for ext in ("png", "pdf")]


def predict_inputs(wc):
    """What predict_words reads: the final models of the prediction's dataset
    and feature set, the dataset's images table (did training have depth?), the
    training feature table (external features) and the new feature table."""
    spec = DEPLOY.predict
    d, fs = spec["dataset"], spec["feature_set"]
    models = {k: expand(v, dataset=d, fs=fs)[0] for k, v in rules.train_final_models.output.items()}
    calibration = expand(rules.calibrate_final_models.output.calibration, dataset=d, fs=fs)[0]
    inputs = {**models, "calibration": calibration, "train_images": dataset_file(d, "images")}
    if spec.get("images"):
        inputs["new_feature_shards"] = expand(
            rules.extract_new_features.output.table, dataset=d, name=spec["name"], shard=new_image_shards(spec)
        )
    if spec.get("features"):
        inputs["new_features"] = spec["features"]["path"]
        if "external" in feature_set_bases(fs):
            inputs["train_feature_table"] = config["datasets"][d]["features"]["path"]
    return inputs


# the keys of config `predict` the new images' features depend on
NEW_IMAGE_KEYS = ("images", "instance_regex", "feature_set")


def new_image_shards(spec):
    """The shard names of the new images (a CNN shard: whole batches)."""
    key = f"predict:{spec['name']}"
    if key not in _IMAGE_BOUNDS:
        _IMAGE_BOUNDS[key] = image_count_bound({"source": "files", "images": spec["images"]})
    batch = config["features"]["cnn"]["batch_size"] if "cnn" in feature_set_bases(spec["feature_set"]) else 1
    return shard_names(_IMAGE_BOUNDS[key], shard_size(config["scale_out"]["shard_images"], batch))


def predict_outputs(wc=None):
    """The predict target's files; an error when config `predict` names nothing."""
    spec = DEPLOY.predict
    if not spec:
        raise ValueError(
            "the predict target needs config key 'predict' (name, dataset, images or features): "
            "see config/README.md, e.g. snakemake --cores 2 predict --configfile my_objects.yaml"
        )
    files = expand(rules.predict_words.output, dataset=spec["dataset"], name=spec["name"])
    if spec.get("images"):
        files += expand(rules.plot_predictions.output, dataset=spec["dataset"], name=spec["name"])
    return files


# --- numeric platform (config `numerics`, udm.core.platform) ---
# Set here, at parse time, so every job inherits it before torch, OpenBLAS or
# numba load: local jobs are children of this process, and a SLURM job parses
# this file again on its node before it runs its script.
import os  # noqa: E402

from udm.core.platform import cpu_info, parse_identity, portable_env, portable_problem  # noqa: E402

NUMERICS = stage_params(config["numerics"])
if NUMERICS["portable"]:
    # a CPU without the pinned path runs unpinned (the platform record says so)
    # rather than fail: its tables then match others within seed noise
    if portable_problem(cpu_info()):
        print(f"WARNING: {portable_problem(cpu_info())}", file=sys.stderr)
    else:
        os.environ.update(portable_env(cpu_info()))
# the platform as the DAG sees it (a change reruns the platform record)
PLATFORM = parse_identity(NUMERICS["portable"])
