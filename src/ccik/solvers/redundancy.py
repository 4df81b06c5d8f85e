"""Redundancy resolution: a secondary objective pursued in the null space of the task.

A robot of n segments has 2n unknowns; a pose fixes 6 of them, a position 3, a pointing
target 5, so the solutions of a redundant robot form a manifold. After a successful
solve, :func:`resolve` moves along it to reduce

    h(x) = sum_i |w_i - r_i|^2,   w_i = kappa_i l_i (cos phi_i, sin phi_i),

the squared distance of the bending vectors from a reference's: :class:`LeastBending`
(r = 0: the sum of squared bending angles) or :class:`NearestTo` a configuration. In
bending vectors h is smooth everywhere (a straight segment has no plane angle to wrap).

The work is compiled (:func:`ccik._kernels.solve.nullspace.resolve_one`, its driver
:func:`ccik._kernels.drivers.resolve_batch.resolve_serial`): each iteration takes the
gradient step ``-alpha (I - J^+ J) grad h`` (J the task's analytic Jacobian over
(kappa, phi)), then re-solves the task from there with the solver's kernel (the step
leaves the solution manifold at second order); it is kept if that solve succeeds and h
decreased, else alpha is halved. The returned configuration therefore meets the task's
success criterion (and the robot's limits) like the plain answer, with h no larger.
This module checks the objectives and calls the kernel.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ccik._jit import compiling
from ccik._kernels.drivers.resolve_batch import resolve_serial
from ccik._kernels.solve.params import PARAM_BEST
from ccik._kernels.solve.variants import describe
from ccik._validation import as_float_array, check_finite, int_option, segment_array
from ccik.errors import InputTypeError, ShapeError
from ccik.robot import Robot
from ccik.solvers.bending import bending_vectors
from ccik.solvers.engine import CONVERGED, MEASURES
from ccik.solvers.result import COIL_ANGLE, BatchResult, IKResult, frozen

if TYPE_CHECKING:
    from ccik.solvers.engine import Engine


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


def _run(engine: Engine, secondary: Secondary, targets: np.ndarray, todo: np.ndarray,
         x: np.ndarray, first_hit: np.ndarray, pose_first_hit: np.ndarray,
         measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The compiled resolution of ``targets`` (N, 4, 4) marked ``todo`` (N,), in place on
    their answers ``x`` (N, 3n), first hits (N, T) and measures (N, 4); returns the
    accepted steps (N,) and the last accepted re-solve's iterations (N,)."""
    settings = engine.settings
    params = settings.params.copy()
    params[PARAM_BEST] = 0.0  # the re-solves: a trial that does not converge is refused
    accepted = np.empty(len(targets), dtype=np.int64)
    iterations = np.empty(len(targets), dtype=np.int64)
    lengths = engine.robot.lengths
    args = (settings._replace(params=params), lengths, engine.start_lengths, targets,
            np.ascontiguousarray(secondary.reference(lengths)), secondary.iterations, todo, x,
            first_hit, pose_first_hit, measures, accepted, iterations, engine.workspace,
            *engine.variant[:2])  # (limited, paper): no scene with a secondary objective
    with compiling(resolve_serial, f"redundancy resolution: {describe(engine.variant)}",
                   args):
        resolve_serial(*args)
    return accepted, iterations


def resolve(engine: Engine, secondary: Secondary | None, result: IKResult) -> IKResult:
    """Move the successful ``result`` of ``engine`` (its target in the engine's buffer)
    along the solution set towards ``secondary``
    (:func:`ccik._kernels.solve.nullspace.resolve_one`); the engine's next warm start is
    the answer returned."""
    if secondary is None or not result.success:
        return result
    n, T = engine.n, len(engine.tols)
    x = np.empty((1, 3 * n))
    x[0, :n], x[0, n:2 * n], x[0, 2 * n:] = result.kappa, result.phi, result.lengths
    hits = np.empty((2, 1, T), dtype=np.int64)  # overwritten by an accepted step
    measures = np.empty((1, 4))
    accepted, iterations = _run(engine, secondary, engine.target_in_buffer()[None],
                                np.ones(1, dtype=np.bool_), x, hits[0], hits[1], measures)
    if accepted[0] == 0:
        engine.remember(x[0])
        return result
    engine.load(x[0], hits[0, 0], hits[1, 0], int(iterations[0]), measures[0])
    return engine.result(CONVERGED)


def resolve_batch(engine: Engine, secondary: Secondary, batch: BatchResult,
                  targets: np.ndarray) -> BatchResult:
    """:func:`resolve` for every successful target of ``batch`` (of ``targets``
    (N, 4, 4)); the answers, their measures and actuators change, the plain solve's
    iterations and first hits stay."""
    n = engine.n
    x = np.concatenate([batch.kappa, batch.phi, batch.lengths], axis=1)
    measures = np.stack([np.array(getattr(batch, name)) for name in MEASURES], axis=1)
    accepted, _ = _run(engine, secondary, np.ascontiguousarray(targets, dtype=np.float64),
                       np.array(batch.success, dtype=np.bool_), x,
                       np.array(batch.first_hit), np.array(batch.pose_first_hit), measures)
    kappa, phi, lengths = x[:, :n], x[:, n:2 * n], x[:, 2 * n:]
    max_bending = np.abs(kappa * lengths).max(axis=1) if len(x) else np.empty(0)
    actuators = batch.actuators
    routing = engine.robot.routing
    if actuators is not None and routing is not None and accepted.any():
        moved = accepted > 0
        actuators = np.array(actuators)
        actuators[moved] = routing.lengths(kappa[moved], phi[moved], lengths[moved])
        actuators = frozen(actuators)
    error, length_error, position_error, rotation_error = (
        frozen(measures[:, k].copy()) for k in range(len(MEASURES)))
    return dataclasses.replace(
        batch, kappa=frozen(kappa), phi=frozen(phi), lengths=frozen(lengths), error=error,
        length_error=length_error, position_error=position_error,
        rotation_error=rotation_error, max_bending=frozen(max_bending),
        coiled=frozen(max_bending > COIL_ANGLE), actuators=actuators)
