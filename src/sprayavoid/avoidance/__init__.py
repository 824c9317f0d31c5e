"""Avoidance: distance rules (Eqs 16–22, 29), threat corridor and the 11-state machine (SPEC §6)."""
