"""Missions: waypoints and legs, boustrophedon spray routes, scenario files (docs/method.md §8, §10)."""

from .boustrophedon import boustrophedon_mission, boustrophedon_waypoints, rectangle
from .coverage_plan import CoveragePlan, plan_coverage
from .waypoints import Leg, Mission

__all__ = ["CoveragePlan", "Leg", "Mission", "boustrophedon_mission", "boustrophedon_waypoints", "plan_coverage", "rectangle"]
