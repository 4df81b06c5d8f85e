"""The paper's 4-segment validation case (section "Validation of the VVL method")."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccik.robot import Robot

LENGTHS = np.ones(4)
"""Segment lengths l = 1."""
KAPPA = np.pi / np.array([2.0, 3.0, 4.0, 5.0])
"""Target curvatures [pi/2, pi/3, pi/4, pi/5]."""
PHI = np.array([np.pi / 5, np.pi / 4, np.pi / 2, 3 * np.pi / 4])
"""Target bending-plane angles [pi/5, pi/4, pi/2, 3pi/4]."""


def robot() -> Robot:
    """The 4-segment robot with unit lengths."""
    return Robot(LENGTHS)


def target() -> NDArray[np.float64]:
    """The target pose: forward kinematics of (KAPPA, PHI)."""
    return robot().fk(KAPPA, PHI)


OPPOSITE_KAPPA0 = KAPPA / 2
"""A start bending the other way (the paper's Fig. "mechanism" (c): "the initial guess
is oriented in the opposite direction to the target pose"): half the target
curvatures ..."""
OPPOSITE_PHI0 = PHI + np.pi
"""... in the opposite planes."""
