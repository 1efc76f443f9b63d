# Predictions stage: per feature set, the classifiers of every training
# fraction, language, negative strategy, fold and concept (udm per latent size
# and VAE seed, on that fold's VAE's [mu, sigma]; lr; predefined) - all concepts
# of a fold that share an input solved together - on the fraction's labelled
# training images, each scoring its fold's test images. One job per feature set
# fits every fold, or with `scale_out.fold_jobs` one job per (feature set, fold),
# reading its fold's VAEs only, and merge_classifier_folds writes the feature
# set's tables from the folds'. Every fit's seed derives from its fold and
# concept: the same tables either way, byte for byte.


rule compile_solver:
    # no file inputs: an edit of the solver's modules reruns it through params
    # code (their syntax trees), and a checkout moved to another path, whose
    # absolute source paths would differ, reruns nothing
    output:
        marker="results/.cache/solver_compiled.txt",
    log:
        "logs/compile_solver.log",
    # first thing in a run: it then compiles while the dataset and VAE jobs run
    priority: 10
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        code=code_digest("compile_solver"),
        # numba compiles for this target (numerics.portable pins it)
        numerics=NUMERICS,
    script:
        "../scripts/compile_solver.py"


rule train_classifiers:
    input:
        unpack(classifier_inputs),
    output:
        predictions=f"results/{{dataset}}/predictions/{FOLD_DIR}{{fs}}.parquet",
        summary=f"results/{{dataset}}/predictions/{FOLD_DIR}{{fs}}_summary.parquet",
        # the fitted classifiers (coefficients, intercept) and their inputs' standardization
        classifiers=f"results/{{dataset}}/classifiers/{FOLD_DIR}{{fs}}.parquet",
        standardization=f"results/{{dataset}}/classifiers/{FOLD_DIR}{{fs}}_standardization.parquet",
    log:
        f"logs/{{dataset}}/train_classifiers/{FOLD_DIR}{{fs}}.log",
    benchmark:
        f"logs/{{dataset}}/benchmarks/train_classifiers/{FOLD_DIR}{{fs}}.tsv"
    # threads > 1 fit several solver calls at once, with the same results: the
    # cores that no other classifier job needs (common.smk); 2 in the SLURM profile
    threads: classifier_threads
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        runs=lambda wc: PLAN.classifier_runs(wc.dataset, wc.fs),
        classifier=section("classifier"),
        # methods beyond the paper's: module, parameters (a study variant's own), a plug-in's source digest
        methods=lambda wc: method_params(PLAN.classifier_methods(wc.dataset, wc.fs), wc.dataset),
        tokenize=stage_params(config["tokenize"]),
        seed=config["seed"],
        code=code_digest("train_classifiers"),
    script:
        "../scripts/train_classifiers.py"


if FOLD_JOBS:

    rule merge_classifier_folds:
        input:
            predictions=expand(rules.train_classifiers.output.predictions, fold=FOLDS, allow_missing=True),
            summary=expand(rules.train_classifiers.output.summary, fold=FOLDS, allow_missing=True),
            classifiers=expand(rules.train_classifiers.output.classifiers, fold=FOLDS, allow_missing=True),
            standardization=expand(rules.train_classifiers.output.standardization, fold=FOLDS, allow_missing=True),
        output:
            predictions="results/{dataset}/predictions/{fs}.parquet",
            summary="results/{dataset}/predictions/{fs}_summary.parquet",
            classifiers="results/{dataset}/classifiers/{fs}.parquet",
            standardization="results/{dataset}/classifiers/{fs}_standardization.parquet",
        log:
            "logs/{dataset}/merge_classifier_folds/{fs}.log",
        # seconds of Arrow reading, ordering and writing: on the submitting machine
        localrule: True
        params:
            # the training fractions in the order the tables list them
            pcts=lambda wc: [run["pct"] for run in PLAN.classifier_runs(wc.dataset, wc.fs)],
            code=code_digest("merge_classifier_folds"),
        script:
            "../scripts/merge_classifier_folds.py"


rule predictions:
    input:
        [prediction_files(run) for run in PLAN.runs()],
