"""Random reachable targets, uniform in joint space (the paper's protocol)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccik.robot import Robot


def joint_space_samples(rng: np.random.Generator, count: int, n: int,
                        theta_range: tuple[float, float], phi_range: tuple[float, float],
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bending angles ``theta`` and planes ``phi`` (count, n), independent and uniform.

    Draws one row of 2n uniforms per trial, ``[theta_1..theta_n, phi_1..phi_n]``,
    so trial t's values depend only on the generator state and t (a longer
    draw extends a shorter one).
    """
    u = rng.random((count, 2 * n))
    theta = theta_range[0] + (theta_range[1] - theta_range[0]) * u[:, :n]
    phi = phi_range[0] + (phi_range[1] - phi_range[0]) * u[:, n:]
    return theta, phi


def targets_from_joints(robot: Robot, theta: NDArray[np.float64],
                        phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Target poses (count, 4, 4): forward kinematics of ``kappa = theta / L``, ``phi``."""
    return robot.fk(theta / robot.lengths, phi)
