"""Readers: one module per file format, each returning an `analysis.Snapshot`."""
