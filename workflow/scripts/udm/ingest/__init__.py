"""Ingestion of real datasets laid out as config describes (no code per dataset).

Entry point: `ingest_dataset(spec, languages, base_dir)`; see `dataset` for the spec.
"""

from .dataset import check_spec, ingest_dataset

__all__ = ["ingest_dataset", "check_spec"]
