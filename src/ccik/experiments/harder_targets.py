"""Every study method on fresh targets with bending angles up to pi."""

from __future__ import annotations

import math

import numpy as np

from ccik.experiments.outcome import Outcome, solve_outcome
from ccik.study.protocol import Protocol
from ccik.study.sampling import joint_space_samples, targets_from_joints

THETA_RANGE = (0.0, math.pi)


def harder_targets(protocol: Protocol, count: int,
                   theta_range: tuple[float, float] = THETA_RANGE,
                   ) -> dict[tuple[str, int], Outcome]:
    """``count`` fresh seeded targets per n with theta ~ U(theta_range), the protocol's
    options at its smallest tolerance."""
    options = protocol.options.replace(tol=min(protocol.tolerances), tols=())
    out = {}
    for n in protocol.segments:
        robot = protocol.robot(n)
        rng = np.random.default_rng(np.random.SeedSequence(protocol.seed, spawn_key=(n, 9999)))
        theta, phi = joint_space_samples(rng, count, n, theta_range, protocol.phi_range)
        targets = targets_from_joints(robot, theta, phi)
        for method in protocol.methods:
            out[(method, n)] = solve_outcome(robot, targets, method, options)
    return out
