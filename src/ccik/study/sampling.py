"""Random reachable targets, uniform in joint space (the paper's protocol)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccik.errors import InvalidOptionError
from ccik.robot import Robot
from ccik.scene import Scene

CLEAR_ROUNDS = 10_000
"""Rounds of draws at most for the configurations clear of a scene."""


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


def configurations_within(rng: np.random.Generator, count: int, robot: Robot,
                          theta_range: tuple[float, float], phi_range: tuple[float, float],
                          scene: Scene | None = None, margin: float = 0.0,
                          ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                     NDArray[np.float64]]:
    """Bending angles, planes and lengths (count, n) uniform within the robot's limits
    (and, with a scene, among the configurations at least ``margin`` clear of it: rows
    that are not are drawn again).

    For a robot without limits these are :func:`joint_space_samples` (the same draws)
    at the nominal lengths. Otherwise each row draws ``[theta, phi]`` as there and,
    for extensible segments, n more uniforms for the lengths (uniform in their
    ranges); each bending angle is uniform in ``theta_range`` cut to the segment's
    bending and curvature bounds; rows outside the actuator limits are drawn again
    (rejection, so the accepted rows are uniform within the limits).
    """
    if scene is not None and len(scene):
        return _clear_of(rng, count, robot, theta_range, phi_range, scene, margin)
    n = robot.n_segments
    if not robot.has_limits:
        theta, phi = joint_space_samples(rng, count, n, theta_range, phi_range)
        return theta, phi, np.broadcast_to(robot.lengths, theta.shape).copy()
    lim = robot.limits
    parts: list[tuple[NDArray[np.float64], ...]] = []
    have = 0
    for _ in range(10_000):
        u = rng.random((count, 3 * n if lim.extensible.any() else 2 * n))
        lo, hi = lim.length_limits[:, 0], lim.length_limits[:, 1]
        ell = lo + (hi - lo) * u[:, 2 * n:] if lim.extensible.any() \
            else np.broadcast_to(robot.lengths, (count, n)).copy()
        top = np.minimum(np.minimum(theta_range[1], lim.max_bending), lim.max_curvature * ell)
        theta = theta_range[0] + (np.maximum(top, theta_range[0]) - theta_range[0]) * u[:, :n]
        phi = phi_range[0] + (phi_range[1] - phi_range[0]) * u[:, n:2 * n]
        keep = robot.within_limits(theta / ell, phi, ell)
        parts.append((theta[keep], phi[keep], ell[keep]))
        have += int(keep.sum())
        if have >= count:
            break
    else:  # limits leaving almost nothing
        raise InvalidOptionError(
            f"the robot's limits (its bending, curvature and actuator limits) accept almost "
            f"no configuration with bending angles in theta_range {tuple(theta_range)}: "
            f"{have} of {count} in 10,000 rounds of draws; check the robot's limits (e.g. "
            f"tendon radius and displacement limits) or the study's theta_range")
    theta, phi, ell = (np.concatenate([p[i] for p in parts])[:count] for i in range(3))
    return theta, phi, ell


def _clear_of(rng: np.random.Generator, count: int, robot: Robot,
              theta_range: tuple[float, float], phi_range: tuple[float, float], scene: Scene,
              margin: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                      NDArray[np.float64]]:
    """:func:`configurations_within` drawn again until ``count`` rows keep ``margin``
    from the scene (the exact clearance)."""
    parts: list[tuple[NDArray[np.float64], ...]] = []
    have = 0
    for _ in range(CLEAR_ROUNDS):
        theta, phi, ell = configurations_within(rng, count, robot, theta_range, phi_range)
        keep = robot.clearance(theta / ell, phi, ell, scene=scene).min(axis=-1) >= margin
        parts.append((theta[keep], phi[keep], ell[keep]))
        have += int(keep.sum())
        if have >= count:
            break
    else:
        raise InvalidOptionError(
            f"the scene leaves almost no configuration clear: {have} of {count} clear by "
            f"{margin:g} in {CLEAR_ROUNDS:,} rounds of draws; check where its obstacles are "
            f"(the body includes its base: an obstacle through the base collides always)")
    theta, phi, ell = (np.concatenate([p[i] for p in parts])[:count] for i in range(3))
    return theta, phi, ell


def targets_from_joints(robot: Robot, theta: NDArray[np.float64], phi: NDArray[np.float64],
                        lengths: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Target poses (count, 4, 4): forward kinematics of ``kappa = theta / l``, ``phi``
    (lengths ``l``, default the nominal ones)."""
    ell = robot.lengths if lengths is None else lengths
    return robot.fk(theta / ell, phi, None if lengths is None else lengths)
