"""The solver's compiled variants (ccik._kernels.solve.variants): the lean ones a solve
without limits or without the paper's methods compiles give bitwise the general kernel's
results, and each setting runs the variant it needs."""

from __future__ import annotations

import numpy as np
import pytest

import ccik
from ccik._jit import is_cached
from ccik._kernels.solve.variants import variant
from ccik.solvers.engine import Engine, _solve_flat
from ccik.solvers.methods import get_method
from ccik.solvers.options import SolveOptions
from ccik.study.sampling import configurations_within

ROBOTS = {
    "plain-2": lambda: ccik.Robot([0.3, 0.2]),
    "plain-5": lambda: ccik.Robot([0.3, 0.25, 0.2, 0.15, 0.1]),
    "tendons-3": lambda: ccik.Robot([0.1, 0.1, 0.1], max_bending=np.pi / 2,
                                    actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012))),
}


def _targets(robot: ccik.Robot, count: int, seed: int) -> np.ndarray:
    """FK of configurations within the robot's limits: reachable targets."""
    rng = np.random.default_rng(seed)
    theta, phi, ell = configurations_within(rng, count, robot, (0.0, np.pi / 2),
                                            (-np.pi, np.pi))
    return np.asarray(robot.fk(theta / ell, phi, ell))


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_lm_variant_is_bitwise_the_general_kernel(name: str) -> None:
    robot = ROBOTS[name]()
    targets = _targets(robot, 24, 7)
    options = SolveOptions(max_iter=60)
    lean = Engine(robot, get_method("lm"), options)
    general = Engine(robot, get_method("lm"), options, variant=(True, True, True))
    assert lean.variant == (True if robot.has_limits else None, None, None)
    a = lean.solve_batch(targets, None, None, False, 1)
    b = general.solve_batch(targets, None, None, False, 1)
    assert a.success.mean() > 0.5  # the comparison covers converged runs
    for field in ("kappa", "phi", "lengths", "status", "iterations", "error",
                  "position_error", "rotation_error", "first_hit"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_each_method_runs_the_variant_it_needs() -> None:
    plain, limited = ROBOTS["plain-5"](), ROBOTS["tendons-3"]()
    for method in ("lm", "auto", "jacobian", "dls", "vvl"):
        for robot in (plain, limited):
            engine = Engine(robot, get_method(method), SolveOptions())
            paper = None if engine.method.name == "lm" else True
            assert engine.variant == (True if robot.has_limits else None, paper, None)
            assert variant(engine.settings) == engine.variant


def test_a_variant_without_what_the_settings_need_is_refused() -> None:
    robot = ROBOTS["tendons-3"]()
    with pytest.raises(ValueError, match="leaves out"):
        Engine(robot, get_method("vvl"), SolveOptions(), variant=(True, None, None))
    with pytest.raises(ValueError, match="leaves out"):
        Engine(robot, get_method("lm"), SolveOptions(), variant=(None, True, None))
    scene = ccik.Scene([ccik.Sphere([5.0, 0.0, 0.0], 0.1)])
    with pytest.raises(ValueError, match="leaves out"):
        Engine(robot, get_method("lm"), SolveOptions(), variant=(True, None, None), scene=scene)
    assert Engine(robot, get_method("lm"), SolveOptions(), scene=scene).variant == (
        True, None, True)


def test_a_variant_is_known_cached_by_its_own_signature() -> None:
    """The compile announcement asks whether this variant's overload is compiled or on
    disk, not whether any overload is (another variant's must not silence it)."""
    robot = ROBOTS["plain-2"]()
    ccik.solve(robot, robot.fk(np.full(2, 2.0), np.zeros(2)))  # compiles or loads it
    engine = Engine(robot, get_method("lm"), SolveOptions())
    args = (engine._fbuf, engine._ibuf, *engine.variant)
    assert is_cached(_solve_flat, args)
    never = (engine._fbuf.astype(np.float32), engine._ibuf, *engine.variant)
    assert not is_cached(_solve_flat, never)
