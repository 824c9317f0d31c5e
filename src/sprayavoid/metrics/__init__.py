"""Metrics of a flight (docs/method.md §9): coverage, lengths and times, altitude and cross-track errors, safety."""
