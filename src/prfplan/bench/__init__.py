"""Benchmarks: speed and quality figures, returned as dicts (no timing assertions)."""
