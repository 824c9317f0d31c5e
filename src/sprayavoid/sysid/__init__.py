"""System identification of a vehicle's avoidance profile (docs/method.md §7, paper Section 2.3).

- :mod:`.drift` — the drift test in the real closed loop (steady lateral flight, stop command,
  distance until the speed is below 0.05 m/s), and the sidestep check;
- :mod:`.identify` — the speeds × levels grid on a process pool, v_A per level (Rule 2), the
  Eq 28 fit and its fallback, ``identify.identify`` (not re-exported here: it would shadow the
  module);
- :mod:`.profile` — the profile file (TOML): write, read, staleness check, the shipped profile;
- :mod:`.figures` — drift vs speed and v_A vs level, drawn from a saved profile.
"""

from .drift import DriftResult, DriftSettings, DriftStatus, drift_test, sidestep_test
from .identify import run_grid
from .profile import Profile, default_profile, default_profile_path, load_profile, read_profile, write_profile

__all__ = [
    "DriftResult", "DriftSettings", "DriftStatus", "Profile", "default_profile", "default_profile_path", "drift_test",
    "load_profile", "read_profile", "run_grid", "sidestep_test", "write_profile",
]
