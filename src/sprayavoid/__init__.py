"""sprayavoid: data-driven dynamic obstacle avoidance for liquid-carrying sprayer quadrotors.

Implements the method of Agronomy 2022, 12(4), 873: a radar and four single-point lasers detect
an obstacle, an 11-state machine slows the vehicle to a liquid-level dependent avoidance speed,
sidesteps at fixed heading, passes and returns to the spray line; an obstacle memory and an
always-on collision shield guard every phase of flight.

The public API (``docs/api.md``)::

    import sprayavoid as sa
    res = sa.run(sa.load_scenario("paper/segment3_gap3", liquid=0.5))
    res.summary.coverage_pct, res.plot_top_view()

Names are resolved on first use, so ``import sprayavoid`` loads no compiled code.
"""

from .lazy import lazy_exports

__version__ = "0.1.0"

_EXPORTS = {
    "load_scenario": ".api",
    "run": ".api",
    "Result": ".api",
    "identify": ".api",
    "load_vehicle": ".api",
    "sweep": ".api",
    "shipped_scenarios": ".api",
    "simulator": ".api",
    "result_of": ".api",
    "PaperMachine": ".sim.policy",
    "ShieldOnly": ".sim.policy",
    "PolicyStep": ".sim.policy",
    "AvoidancePolicy": ".sim.policy",
    "Summary": ".results",
    "ExitStatus": ".results",
    "TransitionEvent": ".results",
    "state_sequence": ".results",
    "ConfigError": ".errors",
}
__all__ = ["__version__", *_EXPORTS]
__getattr__ = lazy_exports(__name__, _EXPORTS)


def __dir__() -> list[str]:
    return sorted(__all__)
