# Dataset stage: generate the embedded synthetic dataset, or ingest a real one
# from files, into the same artifacts; then assign cross-validation folds.


rule prepare_dataset:
    output:
        **dataset_artifacts("{dataset}"),
    params:
        spec=lambda wc: config["datasets"][wc.dataset],
        n_folds=config["cv"]["n_folds"],
        seed=config["seed"],
        image_dir=lambda wc: f"{dataset_dir(wc.dataset)}/images",
    log:
        "logs/{dataset}/prepare_dataset.log",
    benchmark:
        "benchmarks/{dataset}/prepare_dataset.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/prepare_dataset.py"


rule plot_contact_sheet:
    input:
        images=f"{dataset_dir('{dataset}')}/images.parquet",
        instances=f"{dataset_dir('{dataset}')}/instances.parquet",
    output:
        sheet=report(
            f"{dataset_dir('{dataset}')}/contact_sheet.png",
            caption="../report/contact_sheet.rst",
            category="Dataset",
        ),
    log:
        "logs/{dataset}/plot_contact_sheet.log",
    benchmark:
        "benchmarks/{dataset}/plot_contact_sheet.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/plot_contact_sheet.py"


rule dataset:
    input:
        [list(dataset_artifacts(d).values()) for d in DATASETS],
        [f"{dataset_dir(d)}/contact_sheet.png" for d in DATASETS if has_images(d)],
