"""Sensors: millimetre-wave radar S0 and single-point lasers S1–S4 (SPEC §4)."""
