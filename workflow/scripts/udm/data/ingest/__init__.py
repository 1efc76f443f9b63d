"""Ingestion of real datasets laid out as config describes (no code per dataset).
Entry point: `udm.data.ingest.assemble.ingest_dataset(spec, languages, base_dir)`."""
