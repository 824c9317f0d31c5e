"""Cascaded flight control (docs/method.md §3): velocity → acceleration → attitude → rates → mixer."""
