# Dataset stage: generate the embedded synthetic dataset, or ingest a real one
# from files, into the same artifacts; then assign cross-validation folds.


rule prepare_dataset:
    input:
        # a real dataset's description, feature and category files; ancient: their
        # bytes count (params source_digest), not their timestamps
        sources=lambda wc: [ancient(f) for f in source_files(config["datasets"][wc.dataset])],
    output:
        instances="results/{dataset}/dataset/instances.parquet",
        images="results/{dataset}/dataset/images.parquet",
        descriptions="results/{dataset}/dataset/descriptions.parquet",
        folds="results/{dataset}/dataset/folds.parquet",
        ground_truth="results/{dataset}/dataset/ground_truth.parquet",
        concept_categories="results/{dataset}/dataset/concept_categories.parquet",
        feature_table="results/{dataset}/dataset/feature_table.parquet",
        # what was read: kept / skipped / duplicate descriptions, unused files, conflicts
        summary="results/{dataset}/dataset/summary.json",
    log:
        "logs/{dataset}/prepare_dataset.log",
    benchmark:
        "logs/{dataset}/benchmarks/prepare_dataset.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        spec=lambda wc: stage_params(config["datasets"][wc.dataset]),
        n_folds=config["cv"]["n_folds"],
        seed=config["seed"],
        image_dir=lambda wc: f"results/{wc.dataset}/dataset/images",
        # digests of the files' bytes: they change when a file is edited, added or
        # removed, whatever its timestamps (a params change reruns the job)
        source_digest=lambda wc: source_digest(config["datasets"][wc.dataset]),
        image_manifest=lambda wc: image_manifest_digest(config["datasets"][wc.dataset]),
        code=code_digest("prepare_dataset"),
    script:
        "../scripts/prepare_dataset.py"


# The digest of what the instances and images tables are made of (the visual
# inputs and, where ids in the text can state a class, the text files), as a
# file rewritten exactly when it changes. The VAEs and the contact sheet read
# those tables (and the folds) as `ancient` inputs and rerun through this
# file, so a description edit, which rewrites every dataset table, leaves them.
rule record_instance_inputs:
    output:
        digest="results/{dataset}/dataset/instance_inputs.txt",
    log:
        "logs/{dataset}/record_instance_inputs.log",
    localrule: True
    params:
        digest=lambda wc: instance_inputs_digest(config["datasets"][wc.dataset], config["seed"]),
        # the dataset stage's code makes the tables and the folds: editing it reruns the VAEs
        code=code_digest("prepare_dataset"),
    shell:
        "echo {params.digest} > {output.digest} 2> {log}"


rule plot_contact_sheet:
    # str(): ancient() flags its argument in place, and the dataset rule's own output must stay plain
    input:
        images=ancient(str(rules.prepare_dataset.output.images)),
        instances=ancient(str(rules.prepare_dataset.output.instances)),
        instance_inputs=rules.record_instance_inputs.output.digest,
    output:
        sheet=report(
            "results/{dataset}/dataset/contact_sheet.png",
            caption="../report/contact_sheet.rst",
            category="Dataset",
            # the dataset first: a later label with two values would become a toggle
            labels={"dataset": "{dataset}", "shows": "contact sheet: one RGB and depth view of every object"},
        ),
    log:
        "logs/{dataset}/plot_contact_sheet.log",
    benchmark:
        "logs/{dataset}/benchmarks/plot_contact_sheet.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        code=code_digest("plot_contact_sheet"),
    script:
        "../scripts/plot_contact_sheet.py"


rule dataset:
    input:
        expand(rules.prepare_dataset.output, dataset=DATASETS),
        expand(rules.plot_contact_sheet.output.sheet, dataset=[d for d in DATASETS if has_images(d)]),
