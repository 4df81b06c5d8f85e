"""Random reachable targets, uniform in joint space (the paper's protocol)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccik.robot import Robot


def joint_space_samples(rng: np.random.Generator, count: int, n: int,
                        theta_range: tuple[float, float], phi_range: tuple[float, float],
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bending angles ``theta`` and planes ``phi`` (count, n), independent and uniform.

    Draws all thetas first, then all phis, from ``rng`` (the order is part of
    the protocol: the same generator state gives the same targets).
    """
    theta = rng.uniform(theta_range[0], theta_range[1], size=(count, n))
    phi = rng.uniform(phi_range[0], phi_range[1], size=(count, n))
    return theta, phi


def targets_from_joints(robot: Robot, theta: NDArray[np.float64],
                        phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Target poses (count, 4, 4): forward kinematics of ``kappa = theta / L``, ``phi``."""
    return robot.fk(theta / robot.lengths, phi)
