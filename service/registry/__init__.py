"""The model registry: bundle layout and validation, the bundle store, the database, operations."""
