"""Metrics over episode records and the indexed test-case runner."""
