"""The avoidance profile's file model (docs/method.md §7): what a profile file holds, validated.

:class:`Profile` and its tables (vehicle identity, grid, drift rows, per-level v_A, the Eq 28
fit, provenance) as pydantic models: bad values give one
:class:`~sprayavoid.errors.ConfigError` naming the file and the field. A profile gives
v_A(P_LQ) (:meth:`Profile.v_a`, :meth:`Profile.velocity`) and checks which vehicle it belongs
to (:meth:`Profile.check_vehicle`). Reading, loading and the shipped profile are in
:mod:`sprayavoid.sysid.profile`, writing in :mod:`sprayavoid.sysid.profile_toml`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict, Field, PrivateAttr, StrictBool, field_validator, model_validator

from ..avoidance.velocity import TabulatedVelocity
from ..config import StrictModel
from ..errors import StaleProfileError
from ..vehicle.params import Vehicle
from .drift import DriftSettings

FORMAT_VERSION = 1
SYSID_HINT = "sprayavoid sysid VEHICLE_FILE --out {path}"
_TOL = 1e-9


def double_exponential(P: Any, a: float, b: float, c: float, d: float) -> Any:
    """Eq 28: v_A(P) = a e^{bP} + c e^{dP} (scalar or array ``P``)."""
    return a * np.exp(b * P) + c * np.exp(d * P)


# --- file model -------------------------------------------------------------------------------
class ProfileVehicle(StrictModel):
    """Which vehicle the profile belongs to."""

    name: str = Field(min_length=1, max_length=200)
    dynamics_hash: str = Field(pattern=r"^[0-9a-f]{16}$", description="Vehicle.dynamics_hash() at identification")


class ProfileGrid(StrictModel):
    """The identification grid."""

    speeds_mps: list[float] = Field(min_length=1, description="lateral test speeds, m/s, increasing, in (0, 20]")
    levels: list[float] = Field(min_length=1, description="liquid levels, increasing, in [0, 1]")

    @field_validator("speeds_mps")
    @classmethod
    def _speeds(cls, v: list[float]) -> list[float]:
        if any(not (math.isfinite(s) and 0.0 < s <= 20.0) for s in v):
            raise ValueError(f"each speed must be in (0, 20] m/s, got {v}")
        if any(b <= a for a, b in zip(v, v[1:], strict=False)):
            raise ValueError(f"speeds must be strictly increasing, got {v}")
        return v

    @field_validator("levels")
    @classmethod
    def _levels(cls, v: list[float]) -> list[float]:
        if any(not (math.isfinite(p) and 0.0 <= p <= 1.0) for p in v):
            raise ValueError(f"each level must be in [0, 1], got {v}")
        if any(b <= a for a, b in zip(v, v[1:], strict=False)):
            raise ValueError(f"levels must be strictly increasing, got {v}")
        return v


class DriftRow(StrictModel):
    """One drift test (one cell of the paper's Table 3)."""

    level: float = Field(ge=0.0, le=1.0)
    speed_mps: float = Field(gt=0.0, le=20.0)
    drift_m: float = Field(ge=0.0, le=1000.0, allow_inf_nan=False, description="drift after the stop command, m")
    stop_time_s: float = Field(ge=0.0, le=1000.0, allow_inf_nan=False, description="stop command → stopped, s")
    steady_speed_mps: float = Field(ge=0.0, le=40.0, allow_inf_nan=False, description="lateral speed at the command, m/s")
    overshoot_m: float = Field(ge=0.0, le=1000.0, allow_inf_nan=False, description="excursion beyond the stop point, m")
    status: Literal["ok", "not_settled"] = "ok"


class VaRow(StrictModel):
    """v_A of one level (Rule 2)."""

    level: float = Field(ge=0.0, le=1.0)
    v_a_mps: float = Field(gt=0.0, le=20.0, allow_inf_nan=False, description="avoidance velocity after clipping, m/s")
    v_raw_mps: float = Field(gt=0.0, le=20.0, allow_inf_nan=False, description="Rule 2 before clipping, m/s")
    clipped: StrictBool = False
    clip_reason: Literal["", "v_min", "v_max", "grid"] = ""
    monotone: StrictBool = True


class FitParams(StrictModel):
    """Eq 28 fit v_A(P) = a e^{bP} + c e^{dP}; NaN parameters when no fit was found."""

    # NaN is this model's "no fit" value (checked by _usable), unlike the other file models
    model_config = ConfigDict(**{**StrictModel.model_config, "allow_inf_nan": True})

    a: float
    b: float
    c: float
    d: float
    rmse: float = Field(description="RMSE of the fit over the identified levels, m/s")
    fallback: StrictBool = Field(description="the fit is poor: v_A is interpolated (PCHIP) from the per-level table")
    reason: str = Field("", max_length=500, description="why the fit is poor (empty when it is used)")
    rmse_limit: float = Field(0.02, gt=0.0, description="RMSE above this is poor, m/s")

    @model_validator(mode="after")
    def _usable(self) -> FitParams:
        if not self.fallback:
            vals = {"a": self.a, "b": self.b, "c": self.c, "d": self.d, "rmse": self.rmse}
            bad = [k for k, v in vals.items() if not math.isfinite(v)]
            if bad:
                raise ValueError(f"fit.{bad[0]} must be finite when fit.fallback = false, got {vals[bad[0]]!r}")
            if self.rmse < 0.0:
                raise ValueError(f"fit.rmse must be >= 0, got {self.rmse!r}")
        return self


class Provenance(StrictModel):
    """Where the profile comes from."""

    sprayavoid_version: str = Field(max_length=50)
    created: str = Field(max_length=50, description="UTC date and time, ISO 8601")
    command: str = Field("", max_length=2000)
    loop_hash: str = Field("", max_length=64, description="loop_code_hash() at identification")


class Profile(StrictModel):
    """An avoidance profile file.

    Besides the stored fields it gives v_A(P_LQ): :meth:`v_a` (the Eq 28 fit, or PCHIP of the
    per-level table when ``fit.fallback``), clamped to the grid's levels and clipped to
    [v_min, v_max].
    """

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, populate_by_name=True)

    format_version: Literal[1] = FORMAT_VERSION
    vehicle: ProfileVehicle
    d_dr_m: float = Field(gt=0.0, le=10.0, description="d_DR, the constant allowed drift, m")
    d_dr_max_m: float = Field(gt=0.0, le=20.0, description="d_DRmax = d_s − l_DA cos α (Rule 1), m")
    safe_distance_multiplier: float = Field(gt=0.0, le=20.0, description="x in d_s = x l_DA (Eq 16)")
    v_min_mps: float = Field(gt=0.0, le=20.0, description="lowest allowed v_A, m/s")
    v_max_mps: float = Field(gt=0.0, le=20.0, description="highest allowed v_A, m/s")
    drift_test: DriftSettings = DriftSettings()
    grid: ProfileGrid
    drift: list[DriftRow] = Field(min_length=1)
    v_a_rows: list[VaRow] = Field(alias="v_a", min_length=1)
    fit: FitParams
    provenance: Provenance

    _path: Path | None = PrivateAttr(default=None)
    _table: TabulatedVelocity | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _consistent(self) -> Profile:
        if not self.d_dr_m < self.d_dr_max_m:
            raise ValueError(f"d_dr_m = {self.d_dr_m!r} must be < d_dr_max_m = {self.d_dr_max_m!r} (Rule 1)")
        if not self.v_min_mps < self.v_max_mps:
            raise ValueError(f"v_min_mps = {self.v_min_mps!r} must be < v_max_mps = {self.v_max_mps!r}")
        speeds, levels = self.grid.speeds_mps, self.grid.levels
        expected = [(p, s) for p in levels for s in speeds]
        got = [(r.level, r.speed_mps) for r in self.drift]
        if got != expected:
            missing = [e for e in expected if e not in got]
            extra = [g for g in got if g not in expected]
            if missing:
                what = f"missing (level, speed) {missing[0]}"
            else:
                what = f"unexpected (level, speed) {extra[0]}" if extra else "out of order"
            raise ValueError(f"drift: needs one row per grid point, level-major in grid order; {what}")
        if [r.level for r in self.v_a_rows] != levels:
            raise ValueError(f"v_a: needs one row per grid level in order {levels}, got {[r.level for r in self.v_a_rows]}")
        for i, r in enumerate(self.v_a_rows):
            if not (self.v_min_mps - _TOL <= r.v_a_mps <= self.v_max_mps + _TOL):
                raise ValueError(
                    f"v_a[{i}].v_a_mps = {r.v_a_mps!r} must be in [v_min_mps, v_max_mps] = [{self.v_min_mps}, {self.v_max_mps}]"
                )
        return self

    # --- v_A(P) ---------------------------------------------------------------------------
    @property
    def levels(self) -> tuple[float, ...]:
        return tuple(self.grid.levels)

    @property
    def v_a_table(self) -> tuple[float, ...]:
        """Per-level v_A (Rule 2, clipped), m/s, at :attr:`levels`."""
        return tuple(r.v_a_mps for r in self.v_a_rows)

    @property
    def source(self) -> str:
        where = str(self._path) if self._path is not None else f"vehicle '{self.vehicle.name}'"
        how = "PCHIP of the per-level table" if self.fit.fallback else "Eq 28 fit"
        return f"sysid profile {where} ({how}, d_DR = {self.d_dr_m:g} m)"

    @property
    def path(self) -> Path | None:
        """The file this profile was read from, if any."""
        return self._path

    def _tabulated(self) -> TabulatedVelocity:
        if self._table is None:
            self._table = TabulatedVelocity(self.levels, self.v_a_table, source=self.source, drift_m=self.d_dr_m, field="v_a")
        return self._table

    def v_a(self, level: float) -> float:
        """v_A at liquid level ``level``, m/s (NaN level → the smallest tabulated v_A)."""
        if level != level:
            return min(self.v_a_table)
        P = min(max(float(level), self.levels[0]), self.levels[-1])
        if self.fit.fallback:
            v = self._tabulated()(P)
        else:
            f = self.fit
            v = float(double_exponential(P, f.a, f.b, f.c, f.d))
        return min(max(v, self.v_min_mps), self.v_max_mps)

    def __call__(self, level: float) -> float:
        return self.v_a(level)

    def velocity(self) -> TabulatedVelocity:
        """v_A(P) as the avoidance module's :class:`TabulatedVelocity`.

        With a good fit the table samples :meth:`v_a` every 0.02 in level (PCHIP of a smooth
        curve on that grid is within ~1e-5 m/s of it); with the fallback it is the per-level
        table itself.
        """
        if self.fit.fallback or len(self.levels) == 1:
            return TabulatedVelocity(self.levels, self.v_a_table, source=self.source, drift_m=self.d_dr_m, field="v_a")
        lo, hi = self.levels[0], self.levels[-1]
        n = max(2, int(round((hi - lo) / 0.02)) + 1)
        xs = [lo + (hi - lo) * i / (n - 1) for i in range(n)]
        return TabulatedVelocity(xs, [self.v_a(x) for x in xs], source=self.source, drift_m=self.d_dr_m, field="v_a")

    def drift_matrix(self) -> np.ndarray:
        """Drift table as an array [level index, speed index], m."""
        return np.array([r.drift_m for r in self.drift]).reshape(len(self.grid.levels), len(self.grid.speeds_mps))

    # --- identity -----------------------------------------------------------------------
    def check_vehicle(self, vehicle: Vehicle, file: str | Path | None = None) -> None:
        """Raise :class:`StaleProfileError` unless the profile was identified for ``vehicle``."""
        want = vehicle.dynamics_hash()
        if self.vehicle.dynamics_hash != want:
            where = file if file is not None else self._path
            raise StaleProfileError(
                f"stale avoidance profile: identified for vehicle '{self.vehicle.name}' (dynamics hash "
                f"{self.vehicle.dynamics_hash}), but vehicle '{vehicle.name}' has dynamics hash {want} (its dynamics or "
                f"control parameters differ); run `{SYSID_HINT.format(path=where if where is not None else 'PROFILE.toml')}` "
                "to identify it",
                file=where,
            )
