"""Shared fixtures."""

from __future__ import annotations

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
