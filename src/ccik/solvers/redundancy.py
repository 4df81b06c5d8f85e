"""Redundancy resolution: a secondary objective pursued in the null space of the task.

A robot of n segments has 2n unknowns; a pose fixes 6 of them, a position 3, a pointing
target 5, so the solutions of a redundant robot form a manifold. After a successful
solve, :func:`resolve` moves along it to reduce

    h(x) = sum_i |w_i - r_i|^2,   w_i = kappa_i l_i (cos phi_i, sin phi_i),

the squared distance of the bending vectors from a reference's: :class:`LeastBending`
(r = 0: the sum of squared bending angles) or :class:`NearestTo` a configuration. In
bending vectors h is smooth everywhere (a straight segment has no plane angle to wrap).

Each iteration takes the gradient step ``-alpha (I - J^+ J) grad h`` (J the task's
Jacobian over (kappa, phi), from the robot's analytic spatial Jacobian), then
re-solves the task from there with the solver's kernel (the step leaves the solution
manifold at second order); it is kept if that solve succeeds and h decreased, else alpha
is halved. The returned configuration therefore meets the task's success criterion like
the plain answer (the primary task is unaffected at convergence), with h no larger.
Lengths stay as solved.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ccik._validation import as_float_array, check_finite, int_option, segment_array
from ccik.errors import InputTypeError, ShapeError
from ccik.robot import Robot
from ccik.solvers.bending import bending_vectors
from ccik.solvers.result import COIL_ANGLE, BatchResult, IKResult

if TYPE_CHECKING:
    from ccik.solvers.engine import Engine

MIN_GAIN = 1e-9
"""Stop when an accepted iteration reduces h by less than this fraction."""


@dataclass(frozen=True)
class LeastBending:
    """Prefer the solution with the least sum of squared bending angles
    ``sum_i (kappa_i l_i)^2`` [rad^2]; ``iterations`` bounds the null-space steps."""

    iterations: int = 30

    def reference(self, lengths: np.ndarray) -> np.ndarray:
        """The reference bending vectors (n, 2): zero."""
        return np.zeros((lengths.size, 2))


@dataclass(frozen=True)
class NearestTo:
    """Prefer the solution nearest a reference configuration ``kappa`` (n,) [1/length],
    ``phi`` (n,) [rad] (at the robot's nominal lengths), measured as
    ``sum_i |w_i - w_ref,i|^2`` over the bending vectors."""

    kappa: tuple[float, ...]
    phi: tuple[float, ...]
    iterations: int = 30

    def __init__(self, kappa: ArrayLike, phi: ArrayLike, iterations: int = 30) -> None:
        k = np.atleast_1d(as_float_array(kappa, "NearestTo.kappa"))
        p = np.atleast_1d(as_float_array(phi, "NearestTo.phi"))
        if k.ndim != 1 or k.shape != p.shape:
            raise ShapeError(f"NearestTo needs kappa and phi of the same shape (n,); got "
                             f"shapes {k.shape} and {p.shape}")
        check_finite(k, "NearestTo.kappa")
        check_finite(p, "NearestTo.phi")
        object.__setattr__(self, "kappa", tuple(float(v) for v in k))
        object.__setattr__(self, "phi", tuple(float(v) for v in p))
        object.__setattr__(self, "iterations", iterations)

    def reference(self, lengths: np.ndarray) -> np.ndarray:
        """The reference bending vectors (n, 2) at the nominal ``lengths`` (n,)."""
        return bending_vectors(self.kappa, self.phi, lengths)


Secondary = LeastBending | NearestTo


def check_secondary(secondary: object, robot: Robot) -> Secondary | None:
    """``secondary`` checked against ``robot``, or a clear error."""
    if secondary is None:
        return None
    if not isinstance(secondary, LeastBending | NearestTo):
        raise InputTypeError(f"secondary must be ccik.LeastBending(), ccik.NearestTo(kappa, "
                             f"phi) or None; got {type(secondary).__name__}")
    int_option(secondary.iterations, "secondary.iterations", low=1)
    if isinstance(secondary, NearestTo):
        segment_array(secondary.kappa, "NearestTo.kappa", robot.n_segments)
        if len(secondary.kappa) != robot.n_segments:
            raise ShapeError(f"NearestTo needs {robot.n_segments} curvatures and plane "
                             f"angles for this robot; got {len(secondary.kappa)}")
    return secondary


def objective(kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray,
              reference: np.ndarray) -> float:
    """h: the squared distance of the bending vectors from ``reference`` (n, 2)."""
    return float(((bending_vectors(kappa, phi, lengths) - reference) ** 2).sum())


def _gradient(kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray,
              reference: np.ndarray) -> np.ndarray:
    """grad h over (kappa, phi) (2n,)."""
    theta = kappa * lengths
    c, s = np.cos(phi), np.sin(phi)
    dx = theta * c - reference[:, 0]
    dy = theta * s - reference[:, 1]
    return np.concatenate([2 * lengths * (dx * c + dy * s),
                           2 * theta * (-dx * s + dy * c)])


def task_rows(robot: Robot, task: str, kappa: np.ndarray, phi: np.ndarray,
              lengths: np.ndarray) -> np.ndarray:
    """The task's Jacobian over (kappa, phi) (rows, 2n), from the robot's spatial
    Jacobian ``[J_omega; J_v]``: the tip's velocity ``J_v - [p]x J_omega`` [length] and,
    for poses, ``J_omega``; for pointing, the z axis's ``-[z]x J_omega``."""
    J = robot.jacobian(kappa, phi, lengths)
    T = robot.fk(kappa, phi, lengths)
    J_omega, J_v = J[:3], J[3:]
    rows = [J_v - np.cross(T[:3, 3], J_omega, axis=0)]
    if task == "pose":
        rows.append(J_omega)
    elif task == "pointing":
        rows.append(-np.cross(T[:3, 2], J_omega, axis=0))
    return np.vstack(rows)


def null_space(J: np.ndarray) -> np.ndarray:
    """An orthonormal basis (2n, k) of J's null space (rank by a relative 1e-9)."""
    _, s, Vt = np.linalg.svd(J)
    rank = int((s > 1e-9 * max(s[0], 1e-300)).sum()) if s.size else 0
    basis: np.ndarray = Vt[rank:].T
    return basis


def resolve(engine: Engine, secondary: Secondary | None, result: IKResult) -> IKResult:
    """Move the successful ``result`` of ``engine`` (its target in the engine's buffer)
    along the solution set towards ``secondary``; the engine's next warm start is the
    answer returned."""
    if secondary is None or not result.success:
        return result
    robot = engine.robot
    lengths = np.array(result.lengths)
    reference = secondary.reference(robot.lengths)
    best = result
    h_best = objective(result.kappa, result.phi, lengths, reference)
    alpha = 0.5
    for _ in range(secondary.iterations):
        kappa, phi = np.array(best.kappa), np.array(best.phi)
        N = null_space(task_rows(robot, engine.options.task, kappa, phi, lengths))
        if N.shape[1] == 0:
            break
        g = _gradient(kappa, phi, lengths, reference)
        step = -(N @ (N.T @ g))
        if not np.any(step):
            break
        accepted = False
        while alpha > 1e-4:
            x = np.concatenate([kappa, phi]) + alpha * step
            trial = engine.solve_from(x[:kappa.size], x[kappa.size:])
            h = objective(trial.kappa, trial.phi, lengths, reference)
            if trial.success and h < h_best:
                accepted = True
                gain = (h_best - h) / max(h_best, 1e-300)
                best, h_best = trial, h
                alpha = min(2 * alpha, 1.0)
                break
            alpha *= 0.5
        if not accepted or gain < MIN_GAIN:
            break
    engine.remember(np.concatenate([best.kappa, best.phi, best.lengths]))
    return best


def resolve_batch(engine: Engine, secondary: Secondary, batch: BatchResult,
                  targets: np.ndarray) -> BatchResult:
    """:func:`resolve` for every successful target of ``batch`` (of ``targets``
    (N, 4, 4))."""
    arrays: dict[str, Any] = {name: np.array(getattr(batch, name)) for name in (
        "kappa", "phi", "lengths", "error", "length_error", "position_error",
        "rotation_error", "max_bending")}
    actuators = None if batch.actuators is None else np.array(batch.actuators)
    for i in np.flatnonzero(batch.success):
        engine.put_target(targets[i])
        item = batch[int(i)]
        resolved = resolve(engine, secondary, item)
        for name in arrays:
            arrays[name][i] = getattr(resolved, name)
        if actuators is not None and resolved.actuators is not None:
            actuators[i] = resolved.actuators
    for arr in arrays.values():
        arr.flags.writeable = False
    coiled = arrays["max_bending"] > COIL_ANGLE
    coiled.flags.writeable = False
    if actuators is not None:
        actuators.flags.writeable = False
    return dataclasses.replace(batch, coiled=coiled, actuators=actuators, **arrays)
