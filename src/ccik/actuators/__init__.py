"""Actuators of a robot: tendons and bellows routed at a radius (:mod:`.routing`)."""

from ccik.actuators.routing import Bellows, Routing, Tendons

__all__ = ["Bellows", "Routing", "Tendons"]
