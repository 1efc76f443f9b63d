# Cluster execution: the light rules run in the Snakemake process itself, not
# as cluster jobs (each would otherwise wait in the queue for seconds of work).
# The tables, figures, claims table, study tables and plots, contact sheet,
# prediction figures and report are made from finished artifacts in seconds, the
# fold jobs' tables joined (merge_*_folds, localrules in their own rules, which
# exist with `scale_out.fold_jobs` only) likewise, and the visual inputs'
# digest from cached file digests; the feature shards' merge joins finished
# tables; the named targets only collect files.
# Memory, runtime, retries and job groups for SLURM are set in
# profiles/slurm/config.yaml, not here.


localrules:
    make_tables,
    plot_figure,
    plot_contact_sheet,
    make_report,
    make_study_tables,
    plot_study,
    plot_study_heatmap,
    measure_embedding_scale,
    record_visual_inputs,
    merge_features,
    record_instance_inputs,
    plot_predictions,
    tabulate_calibration,
    tabulate_claims,
    all,
    dataset,
    tokens,
    negatives,
    features,
    embeddings,
    predictions,
    metrics,
    tables,
    figures,
    report,
    studies,
    models,
    predict,
    claims,
