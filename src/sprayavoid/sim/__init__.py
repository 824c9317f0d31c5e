"""Simulation: the compiled 1 kHz flight core and the multi-rate closed loop."""
