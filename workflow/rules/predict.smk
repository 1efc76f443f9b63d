# Predict stage (`predict`): a dataset's final models applied to new objects
# (config `predict`: a folder of RGB-D images or a feature table). Writes every
# concept's probability per new image, the top words per image, the new images
# ranked for chosen words, and (for images) a contact sheet and a retrieval figure.


# One shard of the new images (config predict.images): the rows of their table,
# sorted by image id, that its name gives (udm.core.shards), scale_out.shard_images
# a shard; each file checked as the dataset stage checks it, then the prediction's
# feature set extracted. predict_words joins the shards and scores them.
rule extract_new_features:
    input:
        # did training have depth? (the kernel features of RGB-D models need it)
        train_images=lambda wc: dataset_file(wc.dataset, "images"),
    output:
        table="results/{dataset}/predict/shards/{name}/{shard}.parquet",
    log:
        "logs/{dataset}/extract_new_features/{name}/{shard}.log",
    benchmark:
        "logs/{dataset}/benchmarks/extract_new_features/{name}/{shard}.tsv"
    wildcard_constraints:
        name=DEPLOY.predict["name"] if DEPLOY.predict else "no_prediction",
        shard=SHARD_PATTERN,
    threads: 1
    resources:
        mem_mb=3000,
        runtime=15,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        # what the features of the new images depend on: not the words asked for
        predict=stage_params({k: v for k, v in (DEPLOY.predict or {}).items() if k in NEW_IMAGE_KEYS}),
        features=lambda wc: stage_params(
            {b: o for b, o in config["features"].items() if b in feature_set_bases(DEPLOY.predict["feature_set"])}
        ),
        # changes when a new image is edited, added or removed (a params change reruns the job)
        image_manifest=image_manifest_digest({"source": "files", "images": (DEPLOY.predict or {}).get("images")}),
        code=code_digest("extract_new_features"),
    script:
        "../scripts/extract_new_features.py"


rule predict_words:
    input:
        unpack(predict_inputs),
    output:
        probabilities="results/{dataset}/predict/{name}.parquet",
        top_words="results/{dataset}/predict/{name}.csv",
        retrieval="results/{dataset}/predict/{name}_retrieval.csv",
        images="results/{dataset}/predict/{name}_images.parquet",
    log:
        "logs/{dataset}/predict_words/{name}.log",
    benchmark:
        "logs/{dataset}/benchmarks/predict_words/{name}.tsv"
    wildcard_constraints:
        name=DEPLOY.predict["name"] if DEPLOY.predict else "no_prediction",
    threads: 1
    resources:
        mem_mb=3000,
        runtime=15,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        predict=stage_params(DEPLOY.predict),
        # the final models' methods beyond the paper's (a saved model is loaded by its method)
        methods=method_params(config["models"]["methods"]),
        # the options of the prediction's own feature extractors: another's (cnn for kernel) reruns nothing
        features=lambda wc: stage_params(
            {b: o for b, o in config["features"].items() if b in feature_set_bases(DEPLOY.predict["feature_set"])}
        ),
        dataset_features=lambda wc: stage_params(config["datasets"][wc.dataset].get("features") or {}),
        # changes when a new image is edited, added or removed (a params change reruns the job)
        image_manifest=image_manifest_digest({"source": "files", "images": (DEPLOY.predict or {}).get("images")}),
        code=code_digest("predict_words"),
    script:
        "../scripts/predict_words.py"


rule plot_predictions:
    input:
        probabilities=rules.predict_words.output.probabilities,
        retrieval=rules.predict_words.output.retrieval,
        images=rules.predict_words.output.images,
    output:
        contact_sheet="results/{dataset}/predict/{name}_contact_sheet.png",
        retrieval="results/{dataset}/predict/{name}_retrieval.png",
    log:
        "logs/{dataset}/plot_predictions/{name}.log",
    benchmark:
        "logs/{dataset}/benchmarks/plot_predictions/{name}.tsv"
    wildcard_constraints:
        name=DEPLOY.predict["name"] if DEPLOY.predict else "no_prediction",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        predict=stage_params(DEPLOY.predict),
        code=code_digest("plot_predictions"),
    script:
        "../scripts/plot_predictions.py"


rule predict:
    input:
        predict_outputs,
