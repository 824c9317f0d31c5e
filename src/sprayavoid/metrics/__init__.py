"""Metrics of a flight (SPEC §9): coverage, lengths and times, altitude and cross-track errors, safety."""
