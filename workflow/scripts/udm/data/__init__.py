"""The dataset: the embedded synthetic generator, ingestion of real files,
cross-validation folds and training-fraction subsets."""
