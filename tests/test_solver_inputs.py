"""Bad inputs to solve / solve_batch raise typed errors with clear messages."""

from __future__ import annotations

import numpy as np
import pytest

import ccik

ROBOT = ccik.Robot([1.0, 1.0, 1.0])
TARGET = ROBOT.fk([0.3, 0.2, 0.1], [0.0, 1.0, 2.0])


def rotated(angle: float) -> np.ndarray:
    T = TARGET.copy()
    c, s = np.cos(angle), np.sin(angle)
    T[:3, :3] = T[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return T


@pytest.mark.parametrize(("target", "error", "pattern"), [
    (np.eye(3), ccik.ShapeError, r"\(\.\.\., 4, 4\)"),
    (np.zeros((2, 4, 4)) + np.eye(4), ccik.ShapeError, r"shape \(4, 4\).*solve_batch"),
    (np.where(np.eye(4) > 0, np.nan, 0.0), ccik.NonFiniteError, "finite"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), ccik.InvalidTransformError, "det"),
    (np.diag([1.0, 1.0, 1.001, 1.0]), ccik.InvalidTransformError, r"R\^T R"),
    (np.vstack([np.eye(4)[:3], [0.1, 0, 0, 1]]), ccik.InvalidTransformError, "last row"),
    ("pose", ccik.InputTypeError, "real numbers"),
])
def test_bad_targets(target: object, error: type[Exception], pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        ccik.solve(ROBOT, target)  # type: ignore[arg-type]


def test_nearly_rigid_targets_are_accepted() -> None:
    T = rotated(0.3)
    T[:3, :3] += 1e-11
    ccik.solve(ROBOT, T, "jacobian", ccik.SolveOptions(max_iter=2))


@pytest.mark.parametrize(("options", "error", "pattern"), [
    ({"beta": 0.0}, ccik.InvalidOptionError, r"beta must be in \(0, 2\]; got 0\.0"),
    ({"beta": 2.5}, ccik.InvalidOptionError, r"beta must be in \(0, 2\]"),
    ({"beta": np.nan}, ccik.InvalidOptionError, "beta"),
    ({"beta": "half"}, ccik.InputTypeError, "beta must be a real number"),
    ({"dls": ccik.DLSOptions(damping=0.01), "vvl": {"length_ratio": 1.0}}, ccik.InputTypeError,
     "vvl must be a ccik.VVLOptions"),
    ({"max_iter": -1}, ccik.InvalidOptionError, "max_iter must be >= 0; got -1"),
    ({"max_iter": 2.5}, ccik.InputTypeError, "max_iter must be an integer"),
    ({"tol": 0.0}, ccik.InvalidOptionError, "tol must be in"),
    ({"tol": -1e-8}, ccik.InvalidOptionError, "tol must be in"),
    ({"tols": [1e-4, -1.0]}, ccik.InvalidOptionError, r"tols\[1\]"),
    ({"tols": "1e-4"}, ccik.InputTypeError, "sequence"),
    ({"criterion": "pose"}, ccik.InvalidOptionError, "criterion must be one of 'tip', 'twist'"),
    ({"position_tol": -1.0}, ccik.InvalidOptionError, r"position_tol must be in \(0, inf\)"),
    ({"rotation_tol": 0.0}, ccik.InvalidOptionError, "rotation_tol must be in"),
    ({"criterion": "twist", "position_tol": 1e-6}, ccik.InvalidOptionError,
     "apply to criterion 'tip'"),
    ({"best_iterate": 1}, ccik.InputTypeError, "best_iterate must be True or False"),
    ({"canonical": "no"}, ccik.InputTypeError, "canonical must be True or False"),
    ({"rcond": 1.0}, ccik.InvalidOptionError, r"rcond must be in \[0, 1\)"),
])
def test_bad_options(options: dict[str, object], error: type[Exception], pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        ccik.SolveOptions(**options)  # type: ignore[arg-type]


@pytest.mark.parametrize(("part", "options", "pattern"), [
    (ccik.DLSOptions, {"damping": -0.1}, r"dls.damping must be in \[0, 1e\+06\]"),
    (ccik.VVLOptions, {"length_ratio": 0.0}, r"vvl.length_ratio must be in \(0, 100\]"),
])
def test_bad_method_options(part: type, options: dict[str, object], pattern: str) -> None:
    with pytest.raises(ccik.InvalidOptionError, match=pattern):
        part(**options)


@pytest.mark.parametrize(("arguments", "error", "pattern"), [
    ({"kappa0": [0.0, 0.0]}, ccik.ShapeError, r"kappa0 must have shape \(\.\.\., 3\)"),
    ({"phi0": [0.0, np.inf, 0.0]}, ccik.NonFiniteError, "phi0 must be finite"),
    ({"kappa0": np.zeros((2, 3))}, ccik.ShapeError, r"kappa0 must have shape \(3,\); got"),
    ({"history": "yes"}, ccik.InputTypeError, "history"),
    ({"options": {"beta": 0.3}}, ccik.InputTypeError,
     "options must be a ccik.SolveOptions or None; got dict"),
])
def test_bad_arguments(arguments: dict[str, object], error: type[Exception],
                       pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        ccik.solve(ROBOT, TARGET, "jacobian", **arguments)  # type: ignore[arg-type]


def test_options_round_trip_through_json() -> None:
    import json

    options = ccik.SolveOptions(beta=0.3, tols=(1e-4,), position_tol=1e-6,
                                lm=ccik.LMOptions(patience=3, bending_limit=np.inf))
    again = ccik.SolveOptions.from_json(json.loads(json.dumps(options.to_json())))
    assert again == options
    assert ccik.SolveOptions.paper().replace(beta=0.7).criterion == "twist"
    with pytest.raises(ccik.InvalidOptionError, match=r"unknown field\(s\) of solve options"):
        ccik.SolveOptions.from_json({"betta": 0.3})
    with pytest.raises(ccik.InvalidOptionError, match=r"unknown field\(s\) of options.lm"):
        ccik.SolveOptions.from_json({"lm": {"lm_scale": 0.3}})
    with pytest.raises(ccik.InvalidOptionError, match="must be a JSON object"):
        ccik.SolveOptions.from_json([])


def test_unknown_method_lists_the_valid_ones() -> None:
    with pytest.raises(ccik.UnknownMethodError, match=r"'newton'.*jacobian, dls, vvl"):
        ccik.solve(ROBOT, TARGET, "newton")


def test_robot_must_be_a_robot() -> None:
    with pytest.raises(ccik.InputTypeError, match=r"ccik\.Robot"):
        ccik.solve([1.0, 1.0], TARGET)  # type: ignore[arg-type]


def test_batch_shapes() -> None:
    targets = np.stack([TARGET, rotated(0.1)])
    with pytest.raises(ccik.ShapeError, match=r"\(N, 4, 4\)"):
        ccik.solve_batch(ROBOT, TARGET)
    with pytest.raises(ccik.ShapeError, match=r"\(3,\) or \(2, 3\)"):
        ccik.solve_batch(ROBOT, targets, kappa0=np.zeros((3, 3)))
    with pytest.raises(ccik.InvalidOptionError, match="threads must be >= 1"):
        ccik.solve_batch(ROBOT, targets, threads=0)
    out = ccik.solve_batch(ROBOT, targets, "jacobian", kappa0=np.zeros((2, 3)))
    assert len(out) == 2
    with pytest.raises(IndexError):
        out[2]
    empty = ccik.solve_batch(ROBOT, np.empty((0, 4, 4)), "jacobian")
    assert len(empty) == 0
    assert empty.kappa.shape == (0, 3)


def test_a_point_for_a_pose_task_suggests_the_position_task() -> None:
    robot = ccik.Robot([1.0, 1.0])  # issue 26, item 17
    with pytest.raises(ccik.ShapeError, match='task="position"'):
        ccik.solve(robot, [0.1, 0.2, 1.5])
    with pytest.raises(ccik.ShapeError, match=r'\(N, 3\) alone .* task="position"'):
        ccik.solve_batch(robot, np.zeros((5, 3)))


def test_an_empty_batch_prints_no_rate() -> None:
    robot = ccik.Robot([1.0, 1.0])  # issue 26, item 24: "solved=0 (nan%)" before
    text = repr(ccik.solve_batch(robot, np.zeros((0, 4, 4))))
    assert "solved=0," in text
    assert "nan" not in text
