"""The paper's evaluation protocol (trials of distinct test images, F1) and the
statistics over concepts (paired comparisons, bootstrap intervals)."""
