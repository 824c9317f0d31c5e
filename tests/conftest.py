"""Shared fixtures."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from sprayavoid.vehicle.params import default_vehicle, default_vehicle_path


@pytest.fixture(scope="session")
def vehicle():
    """The paper's vehicle (Table 2)."""
    return default_vehicle()


@pytest.fixture(scope="session")
def vehicle_text() -> str:
    """Text of the shipped vehicle file, for writing modified copies."""
    return Path(default_vehicle_path()).read_text()


@pytest.fixture
def no_flight(monkeypatch):
    """Make every simulation entry point fail loudly: the errors must come before any work."""

    def boom(*a, **k):
        raise AssertionError("the work started before the input was checked")

    monkeypatch.setattr("sprayavoid.cli.run.run_scenario", boom)
    monkeypatch.setattr("sprayavoid.experiments.sweep.run_all", boom)
    monkeypatch.setattr(importlib.import_module("sprayavoid.experiments.reproduce"), "run_all", boom)
    monkeypatch.setattr("sprayavoid.cli.sysid.identify", boom)
