# Claims stage: the paper's quantitative claims, one row each, beside this run's
# figures and a verdict (docs/claims.md), read from the tables of the
# experiments and the study named by config `claims` (udm.report.claim_sources).


rule tabulate_claims:
    input:
        unpack(lambda wc: claim_inputs(CLAIM_SOURCES)),
    output:
        table="results/claims.csv",
        markdown="results/claims.md",
        html=report(
            "results/claims.html",
            caption="../report/claims.rst",
            category="Claims",
        ),
    log:
        "logs/tabulate_claims.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        sources=stage_params(CLAIM_SOURCES),
        code=code_digest("tabulate_claims"),
    script:
        "../scripts/tabulate_claims.py"


rule claims:
    input:
        rules.tabulate_claims.output,
