"""sprayavoid: data-driven dynamic obstacle avoidance for liquid-carrying sprayer quadrotors.

Implements the method of Agronomy 2022, 12(4), 873 (see ``SPEC.md`` in the project docs):
a radar and four single-point lasers detect an obstacle, an 11-state machine slows the
vehicle to a liquid-level dependent avoidance speed, sidesteps at fixed heading, passes and
returns to the spray line.
"""

__version__ = "0.1.0"
