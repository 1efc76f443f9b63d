# Features stage: one table per base feature set (kernel, cnn, external); sets
# like kernel+cnn are joined by the stages that read them.


# The digest of what the images and feature-table artifacts are made of (image
# bytes, feature table bytes, the dataset's image settings), as a file: it is
# rewritten, and the features rerun, exactly when that digest changes. The
# features read those artifacts as `ancient` inputs, so a dataset-stage rerun for
# a description edit (same images) does not recompute them.
rule record_visual_inputs:
    output:
        digest="results/{dataset}/dataset/visual_inputs.txt",
    log:
        "logs/{dataset}/record_visual_inputs.log",
    localrule: True
    params:
        digest=lambda wc: visual_inputs_digest(config["datasets"][wc.dataset], config["seed"]),
        # the dataset stage's code makes the images table: editing it reruns the features
        code=code_digest("prepare_dataset"),
    shell:
        "echo {params.digest} > {output.digest} 2> {log}"


# One shard of a base feature set: the rows of the images table its name gives
# (udm.core.shards), config scale_out.shard_images images a shard. Its rows come
# from the wildcard, not from params: a new shard size plans new shard files
# and a merge, never a rerun of the shards it keeps.
rule extract_features:
    # str(): ancient() flags its argument in place, and the dataset rule's own output must stay plain
    input:
        images=ancient(str(rules.prepare_dataset.output.images)),
        feature_table=ancient(str(rules.prepare_dataset.output.feature_table)),
        visual_inputs=rules.record_visual_inputs.output.digest,
    output:
        table="results/{dataset}/features/shards/{base}/{shard}.parquet",
    log:
        "logs/{dataset}/extract_features/{base}/{shard}.log",
    benchmark:
        "logs/{dataset}/benchmarks/extract_features/{base}/{shard}.tsv"
    wildcard_constraints:
        shard=SHARD_PATTERN,
    # features gate the longest chain (VAE -> classifiers): start them first, on
    # one core each (the CNN runs on one thread for reproducibility anyway), so
    # that a 2-core machine never waits for both cores to free up
    priority: 2
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        options=lambda wc: stage_params(config["features"].get(wc.base, {})),
        code=code_digest("extract_features"),
    script:
        "../scripts/extract_features.py"


# The shards of a base feature set joined in row order: the table one job over
# every image would write, byte for byte. Cheap (no torch): a localrule.
rule merge_features:
    input:
        shards=feature_shards,
    output:
        table="results/{dataset}/features/{base}.parquet",
    log:
        "logs/{dataset}/merge_features/{base}.log",
    priority: 2
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        code=code_digest("merge_features"),
    script:
        "../scripts/merge_features.py"


rule features:
    input:
        [expand(rules.merge_features.output.table, dataset=d, base=PLAN.base_feature_sets(d)) for d in DATASETS],
