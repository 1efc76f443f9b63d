"""Text side of the pipeline: tokens, per-fold concept labels, PV-DM negatives."""
