"""Readers and writers at the edge: firing files (CSV, Parquet) and design files; SI inside."""
