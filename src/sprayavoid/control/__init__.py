"""Cascaded flight control (SPEC §3): velocity → acceleration → attitude → rates → mixer."""
