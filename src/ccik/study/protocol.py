"""The study's protocol: a typed, validated, JSON-serialisable configuration.

Every field is stored with the results (``protocol.json``); a results
directory only ever holds data of one protocol.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ccik._json import dataclass_fields, plain
from ccik._validation import int_option, real_option
from ccik.errors import InputTypeError, InvalidOptionError
from ccik.limits import MAX_BENDING
from ccik.robot import Robot
from ccik.scene import Scene
from ccik.solvers.methods import get_method
from ccik.solvers.options import SolveOptions

MAX_SEGMENTS = 127
"""Largest n of a study (the ``n_segments`` column is int8)."""
MAX_GROUPS = 32767
"""Largest number of groups (the ``group`` column is int16)."""
MAX_TRIALS = 10**9
"""Most trials per group (the ``trial`` column is int32)."""

THETA_BOUND = (MAX_BENDING, "two turns, as a robot's max_bending")
"""Largest ``|theta|`` of ``theta_range`` [rad], and why."""
PHI_BOUND = (2 * math.pi, "a turn either way")
"""Largest ``|phi|`` of ``phi_range`` [rad], and why."""

RNG_BLOCK = 1000
"""Trials per random stream: block b of (n, group) draws from
``SeedSequence(seed, spawn_key=(n, group, b))``, so targets do not depend on
how the trials are chunked for execution or storage."""


@dataclass(frozen=True)
class Protocol:
    """The paper's numerical experiment (section "VVL Computational Performance").

    For each number of segments n, ``groups`` groups of ``trials`` random
    targets are drawn uniformly in joint space (bending angle
    ``theta_i = kappa_i L_i`` in ``theta_range``, plane ``phi_i`` in
    ``phi_range``; target = forward kinematics) and solved by every method
    from the straight start, once, up to the largest iteration limit; the
    first iteration meeting each tolerance gives the success at every
    (iteration limit, tolerance) without rerunning.
    """

    segments: tuple[int, ...] = (2, 3, 4, 5, 6, 7)
    """Numbers of segments n."""
    segment_lengths: tuple[float, ...] = (1.0,)
    """Nominal segment lengths: one value for every segment (the paper's 1), or one per
    segment, at least ``max(segments)`` of them (the n-segment robot takes the first n).
    Any unit: the targets scale with the robot."""
    methods: tuple[str, ...] = ("jacobian", "dls", "vvl", "lm")
    """Registered IK methods to compare: the paper's three and ccik's lm (aliases such as
    ``auto`` are stored as the method they name)."""
    iteration_limits: tuple[int, ...] = (30, 60, 100, 160, 500)
    """Iteration limits N_iter; the largest must equal ``options.max_iter`` (every run
    goes that far)."""
    groups: int = 15
    """Independent groups per n (the paper's 15)."""
    trials: int = 10_000
    """Random targets per group (the paper's 10,000)."""
    theta_range: tuple[float, float] = (0.0, math.pi / 2)
    """Range of the uniform bending angles [rad]; the paper does not state it."""
    phi_range: tuple[float, float] = (-math.pi, math.pi)
    """Range of the uniform bending-plane angles [rad]."""
    options: SolveOptions = field(default_factory=lambda: SolveOptions.paper(tols=(1e-4, 1e-6)))
    """How every target is solved: the paper's conventions (success by e_V < tol, raw
    last iterates), ``options.recorded_tols`` = the tolerances (1e-4, 1e-6, 1e-8),
    ``options.tol`` the success column's, beta 0.5 (ccik's choice; the paper gives
    none), DLS's 0.01, VVL's 1/3, lm's defaults."""
    robot_description: dict[str, Any] | None = None
    """A robot of one's own (the content of a robot file, :meth:`ccik.Robot.to_dict`):
    its lengths, limits and actuators replace ``segment_lengths``; ``segments`` must be
    its n, and targets are drawn within its limits. None: the paper's robots."""
    seed: int = 0
    """Root of every random stream of targets."""
    rng_block: int = field(default=RNG_BLOCK)
    """Trials per random stream (see :data:`RNG_BLOCK`)."""
    scene_description: dict[str, Any] | None = None
    """A scene (:meth:`ccik.Scene.to_dict`) the robot works in: targets are drawn from
    configurations at least ``options.margin`` clear of it (the body's radius is the
    robot's), lm solves with it, the other methods (which take no scene) without, and a
    run counts as a success, at any iteration limit and tolerance, only when its answer
    keeps the margin. None: free space (left out of the JSON, so studies stored before
    scenes still match)."""

    def __post_init__(self) -> None:
        _check(self)
        for name, kind in _SEQUENCES.items():  # canonical: 1 and 1.0 give the same JSON
            object.__setattr__(self, name, tuple(kind(v) for v in getattr(self, name)))
        for name in ("groups", "trials", "seed", "rng_block"):
            object.__setattr__(self, name, int(getattr(self, name)))
        resolved = tuple(get_method(m).name for m in self.methods)
        if len(set(resolved)) != len(resolved):
            raise InvalidOptionError(
                f"methods name the same method twice; got {list(self.methods)}")
        object.__setattr__(self, "methods", resolved)

    @property
    def tolerances(self) -> tuple[float, ...]:
        """Tolerances epsilon recorded for every trial (the columns of ``first_hit``)."""
        return self.options.recorded_tols

    def robot(self, n: int) -> Robot:
        """The n-segment robot of the study."""
        if self.robot_description is not None:
            return Robot.from_dict(self.robot_description)
        lengths = self.segment_lengths
        return Robot(np.full(n, lengths[0]) if len(lengths) == 1 else np.array(lengths[:n]))

    @property
    def max_iter(self) -> int:
        """The largest iteration limit: every run goes this far."""
        return self.options.max_iter

    @property
    def solves(self) -> int:
        """Total number of IK runs (trials x groups x segments x methods)."""
        return self.trials * self.groups * len(self.segments) * len(self.methods)

    @property
    def scene(self) -> Scene | None:
        """The study's :class:`ccik.Scene`, or None in free space."""
        return None if self.scene_description is None else Scene.from_dict(
            self.scene_description)

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (tuples as lists, the options as :meth:`SolveOptions.to_json`)."""
        out: dict[str, Any] = plain(self)
        if out["scene_description"] is None:  # added later: stored studies still match
            del out["scene_description"]
        return out

    @classmethod
    def from_json(cls, data: Any) -> Protocol:
        """Inverse of :meth:`to_json`; unknown or missing fields are errors."""
        if isinstance(data, dict) and "scene_description" not in data:
            data = {**data, "scene_description": None}
        values = dataclass_fields(data, cls, "protocol", required=True)
        values["options"] = SolveOptions.from_json(values["options"])
        return cls(**values)

    def replace(self, **changes: Any) -> Protocol:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)


_SEQUENCES: dict[str, type] = {"segments": int, "segment_lengths": float, "methods": str,
                               "iteration_limits": int, "theta_range": float,
                               "phi_range": float}
"""The list fields and the type of their entries (stored as tuples of that type)."""


def _sequence(value: Any, name: str) -> None:
    if not isinstance(value, tuple | list):
        raise InputTypeError(f"{name} must be a list; got {value!r}")


def _positive_ints(values: tuple[int, ...], name: str, low: int, high: int | None = None,
                   why: str = "") -> None:
    if not values:
        raise InvalidOptionError(f"{name} must not be empty")
    for v in values:
        int_option(v, f"{name} entry", low=low, high=high, why=why)
    if len(set(values)) != len(values):
        raise InvalidOptionError(f"{name} must not repeat values; got {list(values)}")


def _range(values: tuple[float, float], name: str, bound: float, why: str) -> None:
    if len(values) != 2:
        raise InvalidOptionError(f"{name} must be (low, high); got {values!r}")
    lo = real_option(values[0], f"{name} low", low=None)
    hi = real_option(values[1], f"{name} high", low=None)
    if max(abs(lo), abs(hi)) > bound:
        raise InvalidOptionError(f"{name} must lie within [-{bound:.6g}, {bound:.6g}] rad "
                                 f"({why}); got ({lo:g}, {hi:g})")
    if not lo < hi:
        raise InvalidOptionError(f"{name} must have low < high; got ({lo:g}, {hi:g})")


def _theta_reachable(theta_range: tuple[float, float], robot: Robot) -> None:
    """Refuse a ``theta_range`` starting beyond a segment's bending limit (no target could
    be drawn within the robot's limits)."""
    _range(theta_range, "theta_range", *THETA_BOUND)
    lim = robot.limits
    top = np.minimum(lim.max_bending, lim.max_curvature * lim.length_limits[:, 1])
    beyond = np.flatnonzero(theta_range[0] > top)
    if beyond.size:
        i = int(beyond[0])
        raise InvalidOptionError(
            f"theta_range starts at {theta_range[0]:g} rad, beyond the bending limit of "
            f"segment {i + 1} of the robot ({top[i]:.4g} rad): no target lies within its "
            f"limits; give a theta_range starting below it")


def _check(p: Protocol) -> None:
    for name in _SEQUENCES:
        _sequence(getattr(p, name), name)
    _positive_ints(p.segments, "segments", low=1, high=MAX_SEGMENTS,
                   why=" (the results store n as int8)")
    if p.robot_description is not None:
        if not isinstance(p.robot_description, dict):
            raise InvalidOptionError(f"robot_description must be a robot's to_dict(); got "
                                     f"{p.robot_description!r}")
        robot = Robot.from_dict(p.robot_description)
        if tuple(p.segments) != (robot.n_segments,):
            raise InvalidOptionError(
                f"a study of the robot {robot.name or '(unnamed)'} runs its n = "
                f"{robot.n_segments} segments only; got segments {list(p.segments)}")
        _theta_reachable(p.theta_range, robot)
        refused = [m for m in p.methods if not get_method(m).supports(robot)]
        if refused:
            raise InvalidOptionError(f"{', '.join(refused)} cannot solve this robot (extensible "
                                     f"segments); leave it out of methods")
    if p.scene_description is not None:
        if not isinstance(p.scene_description, dict):
            raise InvalidOptionError(f"scene_description must be a scene's to_dict(); got "
                                     f"{p.scene_description!r}")
        Scene.from_dict(p.scene_description)
    if not p.segment_lengths:
        raise InvalidOptionError("segment_lengths must not be empty")
    for v in p.segment_lengths:
        real_option(v, "segment_lengths entry", low=0.0)
    if len(p.segment_lengths) > 1 and len(p.segment_lengths) < max(p.segments):
        raise InvalidOptionError(
            f"segment_lengths must hold one length for all segments or at least "
            f"max(segments) = {max(p.segments)}; got {len(p.segment_lengths)}: "
            f"{list(p.segment_lengths)}")
    if not p.methods:
        raise InvalidOptionError("methods must not be empty")
    for name in p.methods:
        if not isinstance(name, str):
            raise InputTypeError(f"methods must be names of IK methods; got {name!r}")
        get_method(name)
    _positive_ints(p.iteration_limits, "iteration_limits", low=0)
    int_option(p.groups, "groups", low=1, high=MAX_GROUPS, why=" (stored as int16)")
    int_option(p.trials, "trials", low=1, high=MAX_TRIALS, why=" (stored as int32)")
    _range(p.theta_range, "theta_range", *THETA_BOUND)
    _range(p.phi_range, "phi_range", *PHI_BOUND)
    int_option(p.seed, "seed", low=0)
    int_option(p.rng_block, "rng_block", low=1)
    if not isinstance(p.options, SolveOptions):
        raise InvalidOptionError(f"options must be a ccik.SolveOptions; got {p.options!r}")
    if p.options.max_iter < 1:
        raise InvalidOptionError(f"the largest iteration limit (max_iter) must be at least 1: "
                                 f"a study of runs that take no step measures nothing; got "
                                 f"{p.options.max_iter}")
    if max(p.iteration_limits) != p.options.max_iter:
        raise InvalidOptionError(
            f"the largest iteration limit ({max(p.iteration_limits)}) must equal "
            f"options.max_iter ({p.options.max_iter}): every run goes that far")


PRESETS: dict[str, Protocol] = {
    "quick": Protocol(groups=1, trials=1000),
    "paper": Protocol(groups=15, trials=10_000),
}
"""Named protocols: ``quick`` (1 x 1,000 trials per n) and ``paper`` (the paper's
15 x 10,000 per n: 2.7 million solves with the paper's three methods, 3.6 million
with lm)."""
