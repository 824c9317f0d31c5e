"""The sprayer's pump: on or off, sample by sample, like a real sprayer controller.

Rule ``"speed"`` follows ArduPilot's ``AC_Sprayer::update`` (libraries/AC_Sprayer): while the
mission asks for spray (a spray leg, its alignment, or a patch pass), the pump starts once the
ground speed has stayed at or above ``min_speed_mps`` (``SPRAY_SPEED_MIN``, 100 cm/s by default)
for longer than ``on_delay_s`` (``AC_SPRAYER_DEFAULT_TURN_ON_DELAY``, 100 ms), and stops once it
has stayed below it for longer than ``off_delay_s`` (``AC_SPRAYER_DEFAULT_SHUT_OFF_DELAY``,
1000 ms). Leaving a spray leg stops the pump at once (the mission's command). So a slow
avoidance sidestep or a stop at a corner sprays nothing once the off delay has run out, and the
first few decimetres after a standing start are dry.

Rule ``"legs"`` is the paper's assumption (docs/method.md §8): the pump follows the command alone.

>>> import numpy as np
>>> s = Sprayer("speed", min_speed_mps=1.0, on_delay_s=0.1, off_delay_s=1.0)
>>> t = np.arange(0.0, 3.0, 0.05)
>>> speed = np.where(t < 1.0, 2.0, 0.2)        # 2 m/s, then 0.2 m/s from t = 1 s
>>> on = s.update(t, speed, np.ones_like(t, dtype=bool))
>>> round(float(t[on.argmax()]), 3), round(float(t[len(on) - 1 - on[::-1].argmax()]), 3)  # first, last on
(0.15, 2.0)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .core import L_LEG, L_PHASE, L_T, L_VX, L_VY


class Sprayer:
    """Stateful pump model; feed it the samples of a flight in time order, in any chunks."""

    def __init__(self, rule: str = "speed", min_speed_mps: float = 1.0, on_delay_s: float = 0.1, off_delay_s: float = 1.0):
        if rule not in ("speed", "legs"):
            raise ValueError(f"sprayer rule must be 'speed' or 'legs', got {rule!r}")
        self.rule = rule
        self.min_speed_mps = float(min_speed_mps)
        self.on_delay_s = float(on_delay_s)
        self.off_delay_s = float(off_delay_s)
        self.on = False
        self._over_since: float | None = None  # first sample at or above the minimum speed (pump off)
        self._under_since: float | None = None  # first sample below the minimum speed (pump on)

    @classmethod
    def from_spec(cls, spec) -> Sprayer:
        """From a scenario's ``[sprayer]`` table (:class:`~sprayavoid.mission.scenario.SprayerSpec`)."""
        return cls(spec.rule, spec.min_speed_mps, spec.on_delay_s, spec.off_delay_s)

    def update(self, t: np.ndarray, ground_speed_mps: np.ndarray, command: np.ndarray) -> np.ndarray:
        """Pump state (bool per sample) for samples at times ``t`` with ground speeds and the
        mission's spray command."""
        command = np.asarray(command, dtype=bool)
        if self.rule == "legs":
            self.on = bool(command[-1]) if len(command) else self.on
            return command.copy()
        t = np.ascontiguousarray(t, dtype=np.float64)
        fast = np.ascontiguousarray(np.asarray(ground_speed_mps, dtype=float) >= self.min_speed_mps)
        out = np.zeros(len(t), dtype=np.bool_)
        state = self._state()
        pump_states(t, fast, np.ascontiguousarray(command), self.on_delay_s, self.off_delay_s, state, out)
        self._set_state(state)
        return out

    def _state(self) -> np.ndarray:
        """The rule's state as the compiled passes carry it: (on 1.0 / 0.0, first fast sample while
        off, first slow sample while on; NaN: none)."""
        return np.array([
            1.0 if self.on else 0.0,
            np.nan if self._over_since is None else self._over_since,
            np.nan if self._under_since is None else self._under_since,
        ])  # fmt: skip

    def _set_state(self, state: np.ndarray) -> None:
        self.on = bool(state[0])
        self._over_since = None if np.isnan(state[1]) else float(state[1])
        self._under_since = None if np.isnan(state[2]) else float(state[2])

    def update_log(self, rows: np.ndarray, table: np.ndarray, spray_phases: tuple[int, int]) -> tuple[np.ndarray, ...]:
        """:meth:`update` on dense-log rows (columns ``sim.core.LOG_COLUMNS``), with the mission's command
        of each row worked out too: its phase one of ``spray_phases`` and its leg's flag in ``table``
        (:func:`~sprayavoid.mission.waypoints.sprayer_on_log`). Returns (command, pump, the rows where
        the pump changes) from one compiled pass (:func:`log_pump`): per 10 Hz tick, the numpy
        version's dozen array operations cost more than the pass."""
        n = rows.shape[0]
        cmd, out, edges = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.int64)
        state = self._state()
        m = log_pump(np.ascontiguousarray(rows), table, int(spray_phases[0]), int(spray_phases[1]), self.rule == "speed",
                     self.min_speed_mps, self.on_delay_s, self.off_delay_s, state, cmd, out, edges)
        if self.rule == "legs":
            self.on = bool(cmd[-1]) if n else self.on
        else:
            self._set_state(state)
        return cmd, out, edges[:m]


@njit(cache=True)
def log_pump(rows, table, phase_a, phase_b, speed_rule, min_speed_mps, on_delay_s, off_delay_s, state, cmd, out, edges):
    """Compiled :meth:`Sprayer.update_log`: writes each row's command ``cmd`` and pump ``out``
    (the ``"speed"`` rule of :func:`pump_states` when ``speed_rule``, else the command), and into
    ``edges`` the rows i ≥ 1 where the pump differs from row i − 1; returns how many."""
    n = rows.shape[0]
    last = table.shape[0] - 1
    for i in range(n):
        ph = rows[i, L_PHASE]
        k = int(rows[i, L_LEG])
        k = 0 if k < 0 else (last if k > last else k)
        cmd[i] = (ph == phase_a or ph == phase_b) and table[k]  # noqa: SIM109 (compiled: no tuple built per row)
    if speed_rule:
        t = np.empty(n)
        fast = np.empty(n, dtype=np.bool_)
        for i in range(n):
            t[i] = rows[i, L_T]
            fast[i] = math.hypot(rows[i, L_VX], rows[i, L_VY]) >= min_speed_mps
        pump_states(t, fast, cmd, on_delay_s, off_delay_s, state, out)
    else:
        for i in range(n):
            out[i] = cmd[i]
    m = 0
    for i in range(1, n):
        if out[i] != out[i - 1]:
            edges[m] = i
            m += 1
    return m


@njit(cache=True)
def pump_states(t, fast, command, on_delay_s, off_delay_s, state, out):
    """The ``"speed"`` rule over samples (compiled; ``pump_states.py_func`` is its Python reference).

    Parameters
    ----------
    t : (n,) sample times, s
    fast : (n,) bool, ground speed at or above the minimum speed
    command : (n,) bool, the mission asks for spray
    on_delay_s, off_delay_s : the rule's delays, s
    state : (3,) in/out: pump on (1.0 / 0.0), first fast sample while off, first slow sample
        while on (NaN: none)
    out : (n,) bool, written: the pump per sample
    """
    on = state[0] != 0.0
    over, under = state[1], state[2]
    for i in range(t.shape[0]):
        if not command[i]:
            on, over, under = False, np.nan, np.nan
            out[i] = False
            continue
        if fast[i]:
            under = np.nan
            if not on:
                if np.isnan(over):
                    over = t[i]
                elif t[i] - over > on_delay_s + 1e-9:
                    on, over = True, np.nan
        else:
            over = np.nan
            if on:
                if np.isnan(under):
                    under = t[i]
                elif t[i] - under > off_delay_s + 1e-9:
                    on, under = False, np.nan
        out[i] = on
    state[0] = 1.0 if on else 0.0
    state[1] = over
    state[2] = under
