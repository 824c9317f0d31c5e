"""Missions: waypoints and legs, boustrophedon spray routes, scenario files (SPEC §8, §10)."""

from .boustrophedon import boustrophedon_mission, boustrophedon_waypoints, rectangle
from .waypoints import Leg, Mission

__all__ = ["Leg", "Mission", "boustrophedon_mission", "boustrophedon_waypoints", "rectangle"]
