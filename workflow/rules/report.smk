# Report stage: the HTML report of every table and figure with its caption.
# It runs `snakemake --report` on this same workflow and config (a report is
# built from Snakemake's own records of the finished jobs).


rule make_report:
    input:
        rules.dataset.input,
        rules.tables.input,
        rules.figures.input,
        rules.studies.input,
        rules.claims.input,
        rules.platform.input,
    output:
        report="results/report.html",
    log:
        "logs/make_report.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        config=config,
        snakefile=workflow.main_snakefile,
        code=code_digest("make_report"),
    script:
        "../scripts/make_report.py"


rule report:
    input:
        rules.make_report.output.report,
