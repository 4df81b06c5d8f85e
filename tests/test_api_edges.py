"""API edge cases of issue 26, item 14: every bad input is a CcikError saying what was
expected, and no NaN comes back from finite input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ccik


@pytest.mark.parametrize(("data", "error", "message"), [
    ({}, ccik.InvalidOptionError, "needs 'lengths'"),
    (None, ccik.InputTypeError, "must be a dict"),
    ([1.0, 2.0], ccik.InputTypeError, "must be a dict"),
    ({"lengths": [1.0], "colour": "red"}, ccik.InvalidOptionError,
     r"unknown key\(s\) \['colour'\]"),
])
def test_robot_descriptions_are_checked(data: object, error: type[Exception],
                                        message: str) -> None:
    with pytest.raises(error, match=message):
        ccik.Robot.from_dict(data)  # type: ignore[arg-type]


def test_writing_a_robot_file_to_a_bad_path_is_a_robot_file_error(tmp_path: Path) -> None:
    with pytest.raises(ccik.RobotFileError, match="cannot write robot file"):
        ccik.Robot([1.0]).to_file(tmp_path / "missing" / "robot.toml")


@pytest.mark.parametrize("direction", [[1e308, 1e308, 0.0], [1e-200, 1e-200, 0.0],
                                       [3e-320, 0.0, 0.0]])
def test_pointing_targets_of_any_finite_direction_length(direction: list[float]) -> None:
    T = ccik.pointing_target([0.0, 0.0, 1.0], direction)
    assert np.all(np.isfinite(T))
    d = np.array(direction) / np.abs(direction).max()
    np.testing.assert_allclose(T[:3, 2], d / np.linalg.norm(d), atol=1e-15)
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-15)


def test_a_zero_direction_is_still_refused() -> None:
    with pytest.raises(ccik.InvalidTransformError, match="must not be zero"):
        ccik.pointing_target([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])


def test_actuator_lengths_must_be_finite() -> None:
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    values = robot.actuator_lengths(np.array([1.0, 2.0, 3.0]), np.zeros(3))
    values[1, 2] = np.nan
    with pytest.raises(ccik.NonFiniteError, match="actuator lengths must be finite"):
        robot.configuration_from_actuators(values)


def test_nearest_to_needs_finite_values() -> None:
    with pytest.raises(ccik.NonFiniteError, match=r"NearestTo\.phi must be finite"):
        ccik.NearestTo([0.1, 0.2], [0.0, np.nan])


@pytest.mark.parametrize("lengths", [np.array(["2026-01-01", "2026-01-02"], dtype="datetime64"),
                                     np.array([1, 2], dtype="timedelta64[s]")])
def test_dates_and_times_are_not_lengths(lengths: np.ndarray) -> None:
    with pytest.raises(ccik.InputTypeError, match="must be an array of real numbers"):
        ccik.Robot(lengths)
