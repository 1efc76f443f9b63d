"""The paper's tables and figures, per experiment, and the dataset's contact sheet."""
