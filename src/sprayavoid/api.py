"""The public Python API: load a scenario, fly it, look at the result — in a notebook or a script.

>>> import sprayavoid as sa
>>> sc = sa.load_scenario("paper/segment1", liquid=0.5, overrides={"time_limit_s": 120.0})
>>> res = sa.run(sc)
>>> res.summary.status, res.summary.collisions
(<ExitStatus.COMPLETED: 'completed'>, 0)
>>> res.ticks.num_rows > 0 and "state" in res.ticks.column_names
True

Everything here is a thin layer over the packages below (:mod:`sprayavoid.mission.scenario`,
:mod:`sprayavoid.app.run`, :mod:`sprayavoid.sysid`, :mod:`sprayavoid.experiments.sweep`);
errors in a user's input are :class:`~sprayavoid.errors.ConfigError` naming the file and field.
``docs/api.md`` has a worked example.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ConfigError
from .results import Summary

if TYPE_CHECKING:
    import pyarrow as pa
    from matplotlib.figure import Figure

    from .app.run import RunOutcome
    from .mission.scenario import Scenario
    from .sim.loop import Simulator
    from .sim.policy import AvoidancePolicy
    from .sysid.profile import Profile
    from .vehicle.params import Vehicle

__all__ = [
    "Result", "identify", "load_scenario", "load_vehicle", "result_of", "run", "shipped_scenarios", "simulator", "sweep",
]


def _toml_literal(value: Any, key: str) -> str:
    """A Python value as the TOML literal of a ``--set`` override."""
    from .io.toml_text import toml_value

    try:
        return toml_value(value)
    except ValueError:
        raise ConfigError(f"override {key}: not a finite number ({value!r})", field=key) from None
    except TypeError:
        raise ConfigError(f"override {key}: cannot use a {type(value).__name__} value", field=key) from None


def shipped_scenarios() -> list[str]:
    """Names of the scenarios that ship with the package (``"demo"``, ``"paper/segment1"``, …)."""
    from .mission.scenario import list_shipped_scenarios

    return list_shipped_scenarios()


def load_scenario(
    path_or_name: str | Path,
    liquid: float | None = None,
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
) -> Scenario:
    """Read, override, validate and resolve a scenario.

    Parameters
    ----------
    path_or_name: a scenario ``.toml`` file, or the name of a shipped one (:func:`shipped_scenarios`)
    liquid: tank level P_LQ in [0, 1] (default: the file's)
    overrides: ``{"avoidance.shield": False, "obstacles[0].center_m": [1.0, 0.0]}`` or the command
        line's ``["avoidance.shield=false"]`` form (``sprayavoid run --set``)

    Returns
    -------
    The resolved :class:`~sprayavoid.mission.scenario.Scenario`.
    """
    from .mission.scenario import load_scenario as load_file
    from .mission.scenario import shipped_scenario_path

    p = Path(path_or_name)
    if not p.exists():  # a folder or other non-file is an error about it, not "no shipped scenario"
        p = shipped_scenario_path(str(path_or_name))
    if overrides is None:
        items: list[str] = []
    elif isinstance(overrides, Mapping):
        items = [f"{k}={_toml_literal(v, k)}" for k, v in overrides.items()]
    else:
        items = list(overrides)
    return load_file(p, overrides=items, liquid=liquid)


@dataclass
class Result:
    """A flown scenario: its typed :attr:`summary`, the logs as Arrow tables, figures in memory.

    ``ticks`` is the 10 Hz tick log (``log.parquet``: pose, state, commands, sensors, shield),
    ``trajectory`` the 200 Hz physics log (``trajectory.parquet``); both convert with
    ``.to_pandas()`` when pandas is installed.
    """

    scenario: Scenario
    outcome: RunOutcome = field(repr=False)

    @cached_property
    def summary(self) -> Summary:
        """The run's figures (``summary.json``), typed."""
        return Summary.from_dict(self.outcome.summary)

    @cached_property
    def ticks(self) -> pa.Table:
        from .io.tables import table_from_columns

        return table_from_columns(self.outcome.result.ticks)

    @cached_property
    def trajectory(self) -> pa.Table:
        from .app.run import dense_columns
        from .io.tables import table_from_columns

        return table_from_columns(dense_columns(self.outcome.result))

    def _columns(self, table: pa.Table) -> dict[str, np.ndarray]:
        return {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}

    def plot_top_view(self) -> Figure:
        """The top view (path, obstacles and d_s rings, sprayed and uncovered areas) as a figure."""
        from .report.run_figures import top_view_figure

        return top_view_figure(self.scenario, self._columns(self.trajectory))

    def plot_timeseries(self) -> Figure:
        """Sensors, commands and states over time as a figure."""
        from .report.run_figures import timeseries_figure

        return timeseries_figure(self.scenario, self._columns(self.ticks))

    def save(self, out_dir: str | Path, csv: bool = False, figures: bool = True) -> dict[str, Path]:
        """Write the run like ``sprayavoid run --out``: ``summary.json``, ``log.parquet``,
        ``trajectory.parquet`` (``csv``: also ``log.csv``) and the figures; returns the paths."""
        from .app.run import write_outcome

        return write_outcome(self.outcome, Path(out_dir), csv=csv, figures=figures)


def run(
    scenario: Scenario | str | Path,
    progress: Callable[[float, float, str], None] | None = None,
    policy: AvoidancePolicy | None = None,
) -> Result:
    """Fly a scenario (a loaded one, or a file / shipped name to load) in closed loop and compute
    its metrics; nothing is written (:meth:`Result.save` writes). ``progress(t, t_max, state)`` is
    called once per 10 Hz tick. ``policy``: an avoidance policy of your own
    (:class:`~sprayavoid.sim.policy.AvoidancePolicy`; default: the paper's machine)."""
    from .app.run import run_scenario

    sc = _scenario(scenario)
    return Result(sc, run_scenario(sc, progress=progress, policy=policy))


def simulator(scenario: Scenario | str | Path, policy: AvoidancePolicy | None = None) -> Simulator:
    """The step-wise closed loop of a scenario (:class:`~sprayavoid.sim.loop.Simulator`):
    ``step()`` flies one 10 Hz tick and returns False once the flight stopped; ``observation``
    (navigation estimate, phase, leg and what the policy was shown) and ``action`` (what the
    policy answered) are the last tick's; :func:`result_of` computes the metrics of what it flew.

    >>> import sprayavoid as sa
    >>> sim = sa.simulator("paper/segment1", policy=sa.ShieldOnly())
    >>> while sim.step() and sim.t < 12.0:
    ...     pass
    >>> round(sim.t, 1), sim.observation.phase >= 0, sim.status
    (12.0, True, 'timeout')
    """
    from .app.run import simulator as make

    return make(_scenario(scenario), policy)


def result_of(sim: Simulator) -> Result:
    """The :class:`Result` (summary, logs, figures) of what a :func:`simulator` has flown so far."""
    from .app.run import outcome

    return Result(sim.scenario, outcome(sim.scenario, sim))


def _scenario(scenario: Scenario | str | Path) -> Scenario:
    from .mission.scenario import Scenario as ScenarioType

    return scenario if isinstance(scenario, ScenarioType) else load_scenario(scenario)


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """A vehicle file (default: the shipped paper vehicle), validated."""
    from .vehicle.params import load_vehicle as load

    return load(path)


def identify(vehicle: Vehicle | str | Path | None = None, **options: Any) -> Profile:
    """Identify a vehicle's avoidance profile (drift table and v_A(P_LQ), docs/method.md §7) by flying the
    drift test over the speed × level grid; ``options`` are those of
    :func:`sprayavoid.sysid.identify.identify` (``speeds``, ``levels``, ``d_dr_m``, ``workers``, …).
    Save it with :func:`sprayavoid.sysid.profile.write_profile` or ``sprayavoid sysid``."""
    from .sysid.identify import identify as run_identify
    from .vehicle.params import Vehicle as VehicleType

    v = vehicle if isinstance(vehicle, VehicleType) else load_vehicle(vehicle)
    return run_identify(v, **options)


def sweep(
    sweep_file: str | Path, out_dir: str | Path, workers: int | None = None, fresh: bool = False
) -> pa.Table:
    """Run (or resume) a sweep file on all cores (``sprayavoid sweep``) and return its results
    table (one row per run: the swept values, status and every summary figure)."""
    import pyarrow.parquet as pq

    from .experiments.sweep import run_sweep

    summary = run_sweep(sweep_file, out_dir, workers=workers, fresh=fresh)
    return pq.read_table(summary["results"])
