"""Avoidance profile files (docs/method.md §7): the result of system identification that missions load.

A profile is TOML, validated on load by :class:`Profile` (bad values → one
:class:`~sprayavoid.errors.ConfigError` naming the file and the field). It records the
vehicle's identity (:meth:`~sprayavoid.vehicle.params.Vehicle.dynamics_hash`), d_DR, the grid,
the drift table, the per-level v_A, the Eq 28 fit and its error, and provenance.

:func:`load_profile` also checks that the profile belongs to the vehicle: a stale profile
(the vehicle's dynamics or control parameters changed) raises
:class:`~sprayavoid.errors.StaleProfileError`, a missing file a ``ConfigError``; both say which
command to run. The paper vehicle's profile ships as ``data/profiles/paper.toml``.

A :class:`Profile` is itself an avoidance velocity (``profile(level) -> v_A``, with a
``source``), and :meth:`Profile.velocity` gives the avoidance module's
:class:`~sprayavoid.avoidance.velocity.TabulatedVelocity`.

>>> from sprayavoid.vehicle.params import default_vehicle
>>> p = default_profile(default_vehicle())
>>> 0.3 <= p.v_a(0.5) <= 2.5, abs(p.velocity()(0.5) - p(0.5)) < 1e-4
(True, True)

The file model is :mod:`~sprayavoid.sysid.profile_model`, writing
:mod:`~sprayavoid.sysid.profile_toml` and the loop hash :mod:`~sprayavoid.sysid.loop_hash`;
this module reads and loads profiles and re-exports the other modules' names.
"""

from __future__ import annotations

import warnings
from importlib import resources
from pathlib import Path

from ..config import read_toml, validate
from ..errors import ConfigError
from ..vehicle.params import Vehicle
from .loop_hash import _LOOP_MODULES, loop_code_hash  # noqa: F401 (re-exported)
from .profile_model import (  # noqa: F401 (re-exported: the file model)
    _TOL,
    FORMAT_VERSION,
    SYSID_HINT,
    DriftRow,
    FitParams,
    Profile,
    ProfileGrid,
    ProfileVehicle,
    Provenance,
    VaRow,
    double_exponential,
)
from .profile_toml import (  # noqa: F401 (re-exported: writing)
    _toml_table,
    drift_csv,
    drift_table_lines,
    to_toml,
    write_profile,
)


class ProfileWarning(UserWarning):
    """A profile that loads but may not describe the current code (see :func:`loop_code_hash`)."""


# --- reading ------------------------------------------------------------------------------------
def _missing(path: Path) -> ConfigError:
    return ConfigError(f"avoidance profile not found; run `{SYSID_HINT.format(path=path)}` to create it", file=path)


#: profiles read, by (path, modification time, size): a campaign reads one file thousands of times
_READ: dict[tuple[str, int, int], Profile] = {}


def read_profile(path: str | Path) -> Profile:
    """Read and validate a profile file, without checking which vehicle it belongs to.

    A file read before and unchanged since (same modification time and size) is not parsed
    again: profiles are frozen, the same object is returned."""
    p = Path(path)
    if not p.is_file():
        raise _missing(p)
    st = p.stat()
    key = (str(p.resolve()), st.st_mtime_ns, st.st_size)
    prof = _READ.get(key)
    if prof is None or prof._path != p:
        prof = validate(Profile, read_toml(p), file=p)
        prof._path = p
        if len(_READ) > 64:
            _READ.clear()
        _READ[key] = prof
    return prof


def load_profile(path: str | Path, vehicle: Vehicle) -> Profile:
    """Read a profile and check that it belongs to ``vehicle`` (docs/method.md §7).

    Raises
    ------
    ConfigError: the file is missing or invalid (names the file, the field and the fix).
    StaleProfileError: the profile was identified for other dynamics or control parameters.

    Warns
    -----
    ProfileWarning: the closed-loop code changed since identification (drift may differ).
    """
    prof = read_profile(path)
    prof.check_vehicle(vehicle, file=path)
    if prof.provenance.loop_hash and prof.provenance.loop_hash != loop_code_hash():
        warnings.warn(
            f"{path}: identified with a different version of the closed-loop code (loop hash "
            f"{prof.provenance.loop_hash}, now {loop_code_hash()}); drift may have changed: run "
            f"`{SYSID_HINT.format(path=path)}`",
            ProfileWarning,
            stacklevel=2,
        )
    return prof


DEFAULT_PROFILE_RESOURCE = "paper.toml"


def default_profile_path() -> Path:
    """Path of the shipped profile of the paper vehicle."""
    return Path(str(resources.files("sprayavoid") / "data" / "profiles" / DEFAULT_PROFILE_RESOURCE))


def default_profile(vehicle: Vehicle | None = None) -> Profile:
    """The shipped profile of the paper vehicle, checked against ``vehicle`` (default: the paper vehicle).

    Any other vehicle (different dynamics hash) raises :class:`StaleProfileError` telling the user
    to run ``sprayavoid sysid``.
    """
    if vehicle is None:
        from ..vehicle.params import default_vehicle

        vehicle = default_vehicle()
    return load_profile(default_profile_path(), vehicle)
