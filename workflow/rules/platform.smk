# Platform record: per dataset, the numeric platform of the run (CPU, the code
# paths MKL, oneDNN, OpenBLAS and numba take, library versions, threads, the
# `numerics` settings) beside its tables, so it is committed with them and
# .ci/compare_results.py knows whether two sets of tables came from the same one.
# A cluster job, not a local rule: it records the nodes the jobs run on.


rule record_platform:
    output:
        json="results/{dataset}/tables/platform.json",
        md="results/{dataset}/tables/platform.md",
        html=report(
            "results/{dataset}/tables/platform.html",
            caption="../report/platform.rst",
            category="Platform",
            labels={"dataset": "{dataset}"},
        ),
    log:
        "logs/{dataset}/record_platform.log",
    benchmark:
        "logs/{dataset}/benchmarks/record_platform.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        numerics=NUMERICS,
        # what the parse sees of the platform: a new CPU, library or setting reruns the record
        identity=PLATFORM,
        threads=job_threads(),
        code=code_digest("record_platform"),
    script:
        "../scripts/record_platform.py"


rule platform:
    input:
        expand(rules.record_platform.output, dataset=DATASETS),
