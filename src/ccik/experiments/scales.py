"""lm in other length units: the study's targets with the robot scaled."""

from __future__ import annotations

import ccik
from ccik.experiments.outcome import Outcome, solve_outcome
from ccik.study.data import StudyData
from ccik.study.sampling import targets_from_joints

SCALES = (1e-3, 0.04, 1.0, 1e3)
"""Factors applied to the study's segment lengths."""


def by_scale(data: StudyData, count: int) -> dict[tuple[float, int], Outcome]:
    """lm on the first ``count`` stored targets of group 0 per n, the robot and targets
    scaled by each of :data:`SCALES` (the protocol's options, so at scale 1 it is the
    study)."""
    p = data.protocol
    options = p.options.replace(tol=min(p.tolerances), tols=())
    out = {}
    for n in p.segments:
        base = p.robot(n)
        runs = data.runs(n, p.methods[0])
        pick = (runs.group == 0).nonzero()[0][:count]
        for s in SCALES:
            robot = ccik.Robot(base.lengths * s)
            targets = targets_from_joints(robot, runs.theta[pick], runs.phi[pick])
            out[(s, n)] = solve_outcome(robot, targets, "lm", options)
    return out
