"""Vehicle files: the parameters of a tank-carrying quadrotor (docs/method.md §2, paper Table 2).

A vehicle file is TOML validated on load by :class:`Vehicle`. The paper's vehicle ships as
``data/vehicles/paper.toml`` and is what :func:`default_vehicle` returns.
"""

from __future__ import annotations

import hashlib
import json
import math
from importlib import resources
from pathlib import Path

from pydantic import Field, model_validator

from ..config import StrictModel, load_model
from ..errors import ConfigError
from .gains import ControlGains
from .sensor_specs import SensorsConfig


class Frame(StrictModel):
    """The drone without its liquid (paper: M_D, I_xD, I_yD, I_zD, l_DA)."""

    mass_kg: float = Field(gt=0.0, le=1000.0, description="M_D, dry mass incl. empty tank, kg")
    inertia_kgm2: tuple[float, float, float] = Field(
        description="[I_xD, I_yD, I_zD] about the drone centre, kg m²"
    )
    arm_length_m: float = Field(gt=0.0, le=10.0, description="l_DA, centre to rotor, m")
    arm_angle_deg: float = Field(45.0, gt=0.0, lt=90.0, description="α, arm angle from body x, deg")

    @model_validator(mode="after")
    def _positive_inertia(self) -> Frame:
        if any(not (0.0 < i <= 1e4) for i in self.inertia_kgm2):
            raise ValueError(f"each inertia must be in (0, 1e4] kg m², got {list(self.inertia_kgm2)}")
        return self


class Rotors(StrictModel):
    """Four identical rotors in X configuration."""

    max_thrust_n: float = Field(
        gt=0.0, le=1e5, description="u_max per rotor, N (paper: 13.5 kgf × 9.8 = 132.3 N)"
    )
    time_constant_s: float = Field(0.05, gt=0.0, le=2.0, description="first-order thrust lag, s")
    drag_torque_ratio_m: float = Field(0.02, ge=0.0, le=1.0, description="k_m/k_f, yaw torque per thrust, m")


class Tank(StrictModel):
    """Rectangular tank below the drone centre; liquid modelled as a rigid block (no slosh)."""

    length_m: float = Field(gt=0.0, le=10.0, description="l_T, along body x, m")
    width_m: float = Field(gt=0.0, le=10.0, description="w_T, along body y, m")
    height_m: float = Field(gt=0.0, le=10.0, description="h_T, m")
    capacity_kg: float = Field(ge=0.0, le=1e4, description="M_LQmax, liquid mass when full, kg")
    offset_m: float = Field(ge=0.0, le=10.0, description="d_DT, tank centre below drone centre, m")


class Limits(StrictModel):
    """Hard limits the controller enforces on top of θ_max(P_LQ) (Eq 18)."""

    tilt_cap_deg: float = Field(45.0, gt=0.0, le=80.0, description="hard tilt cap, deg")


class Drag(StrictModel):
    """Optional body drag (off for paper reproduction): F = −c1 v − c2 |v| v per world axis."""

    linear_ns_per_m: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="c1, N s/m")
    quadratic_ns2_per_m2: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="c2, N s²/m²"
    )

    @model_validator(mode="after")
    def _non_negative(self) -> Drag:
        if any(c < 0.0 for c in (*self.linear_ns_per_m, *self.quadratic_ns2_per_m2)):
            raise ValueError("drag coefficients must be >= 0")
        return self


class BodyBox(StrictModel):
    """A box fixed to the body, its edges along the body axes (FLU), for contact and clearance only."""

    center_m: tuple[float, float, float] = Field(
        description="box centre in the body frame (x forward, y left, z up) from the drone centre, m"
    )
    size_m: tuple[float, float, float] = Field(description="edge lengths along body x, y, z, m")

    @model_validator(mode="after")
    def _ranges(self) -> BodyBox:
        if any(not (math.isfinite(c) and abs(c) <= 10.0) for c in self.center_m):
            raise ValueError(f"center_m must be 3 finite values in [-10, 10] m, got {list(self.center_m)}")
        if any(not (math.isfinite(d) and 0.0 < d <= 10.0) for d in self.size_m):
            raise ValueError(f"size_m must be 3 values in (0, 10] m, got {list(self.size_m)}")
        return self


class Body(StrictModel):
    """The vehicle's solid parts for contact and clearance (docs/method.md §9; docs/vehicles.md).

    The arms (centre to rotor, from ``frame``) and the tank (``tank`` size at ``tank.offset_m``
    below the centre) are always part of the body; this table adds the rotor discs and the
    optional landing gear and spray boom. Geometry only: it does not change the dynamics, so it
    is not part of :meth:`Vehicle.dynamics_hash`.
    """

    rotor_radius_m: float | None = Field(
        None, gt=0.0, le=5.0,
        description="propeller radius, m: a disc in the rotor plane at each arm tip (default 0.38 l_DA)",
    )
    gear: tuple[BodyBox, ...] = Field((), max_length=64, description="landing-gear boxes (skids, legs), body frame")
    boom: tuple[BodyBox, ...] = Field((), max_length=64, description="spray-boom boxes (bar, nozzles), body frame")


#: default rotor radius as a fraction of the arm length (a 0.19 m propeller on a 0.5 m arm)
DEFAULT_ROTOR_RADIUS_PER_ARM = 0.38


class Vehicle(StrictModel):
    """A complete vehicle file."""

    name: str = Field("vehicle", min_length=1, max_length=200)
    gravity_mps2: float = Field(9.8, gt=0.0, le=30.0, description="g, m/s² (paper: 9.8)")
    frame: Frame
    rotors: Rotors
    tank: Tank
    limits: Limits = Limits()
    drag: Drag = Drag()
    control: ControlGains = ControlGains()
    sensors: SensorsConfig = SensorsConfig()
    body: Body = Body()

    @model_validator(mode="after")
    def _rotors_do_not_overlap(self) -> Vehicle:
        if self.body.rotor_radius_m is None:
            return self
        a = math.radians(self.frame.arm_angle_deg)
        gap = 2.0 * self.frame.arm_length_m * min(math.sin(a), math.cos(a))  # adjacent rotor centres
        if self.body.rotor_radius_m > gap / 2.0:
            raise ValueError(
                f"body.rotor_radius_m = {self.body.rotor_radius_m:g} m: adjacent rotors would overlap (their "
                f"centres are {gap:.3f} m apart at frame.arm_length_m = {self.frame.arm_length_m:g} m, "
                f"arm_angle_deg = {self.frame.arm_angle_deg:g}); allowed range (0, {gap / 2.0:.3f}] m"
            )
        return self

    @model_validator(mode="after")
    def _can_hover_full(self) -> Vehicle:
        total = 4.0 * self.rotors.max_thrust_n
        weight = (self.frame.mass_kg + self.tank.capacity_kg) * self.gravity_mps2
        if weight >= total:
            need = weight / 4.0
            raise ValueError(
                f"rotors.max_thrust_n = {self.rotors.max_thrust_n:g} N cannot hover at full tank: "
                f"weight {weight:.1f} N >= 4 × max thrust {total:.1f} N; allowed range "
                f"> {need:.2f} N per rotor"
            )
        return self

    # --- derived constants --------------------------------------------------------------
    @property
    def arm_angle_rad(self) -> float:
        return math.radians(self.frame.arm_angle_deg)

    @property
    def rotor_radius_m(self) -> float:
        """Propeller radius, m (``body.rotor_radius_m``, default 0.38 l_DA)."""
        r = self.body.rotor_radius_m
        return DEFAULT_ROTOR_RADIUS_PER_ARM * self.frame.arm_length_m if r is None else r

    @property
    def max_total_thrust_n(self) -> float:
        """u_Tmax = 4 u_max, N."""
        return 4.0 * self.rotors.max_thrust_n

    def dynamics_hash(self) -> str:
        """Identity of everything that affects the vehicle's dynamics and control.

        Used by avoidance profiles to detect that they are stale (docs/method.md §7). The name and the
        sensors do not change the drift, so they are excluded, and so is the body geometry
        (``body``: rotor discs, gear, boom — used for contact and clearance only). Changes to the loop's *code* are
        detected separately by the profile's loop hash (:func:`sprayavoid.sysid.profile.loop_code_hash`).
        """
        payload = self.model_dump(include={"gravity_mps2", "frame", "rotors", "tank", "limits", "drag", "control"})
        blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


DEFAULT_VEHICLE_RESOURCE = "paper.toml"


def default_vehicle_path() -> Path:
    """Path of the shipped paper vehicle (Table 2)."""
    return Path(str(resources.files("sprayavoid") / "data" / "vehicles" / DEFAULT_VEHICLE_RESOURCE))


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Load and validate a vehicle file; ``None`` gives the shipped paper vehicle."""
    p = default_vehicle_path() if path is None else Path(path)
    if p.is_dir():
        raise ConfigError("is a folder, expected a vehicle .toml file", file=p)
    if not p.is_file():
        raise ConfigError("vehicle file not found", file=p)
    return load_model(Vehicle, p)


def default_vehicle() -> Vehicle:
    """The paper's vehicle (docs/method.md §2, Table 2)."""
    return load_vehicle(None)
