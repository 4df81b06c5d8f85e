"""Bad inputs to Robot raise typed errors whose messages say what was expected and given."""

from __future__ import annotations

import numpy as np
import pytest

import ccik


def test_error_hierarchy() -> None:
    for cls in (ccik.ShapeError, ccik.NonFiniteError, ccik.InvalidLengthError,
                ccik.InvalidTransformError, ccik.InvalidOptionError, ccik.UnknownMethodError):
        assert issubclass(cls, ccik.CcikError)
        assert issubclass(cls, ValueError)
    assert issubclass(ccik.InputTypeError, TypeError)
    assert issubclass(ccik.InputTypeError, ccik.CcikError)


@pytest.mark.parametrize(("lengths", "error", "pattern"), [
    ([1.0, 0.0], ccik.InvalidLengthError, r"must all be > 0; got 0\.0"),
    ([1.0, -2.0], ccik.InvalidLengthError, r"got -2\.0"),
    ([1.0, np.nan], ccik.NonFiniteError, "finite"),
    ([1.0, np.inf], ccik.NonFiniteError, "finite"),
    ([], ccik.ShapeError, r"n >= 1"),
    ([[1.0, 1.0]], ccik.ShapeError, r"1-D.*\(1, 2\)"),
    ("abc", ccik.InputTypeError, "real numbers"),
    ([1 + 1j], ccik.InputTypeError, "real"),
])
def test_bad_lengths(lengths: object, error: type[Exception], pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        ccik.Robot(lengths)  # type: ignore[arg-type]


def test_robot_basics() -> None:
    robot = ccik.Robot([1, 2, 3])
    assert robot.n_segments == 3
    assert robot == ccik.Robot([1.0, 2.0, 3.0])
    assert repr(robot) == "Robot(lengths=[1.0, 2.0, 3.0])"
    with pytest.raises(ValueError, match="read-only"):
        robot.lengths[0] = 5.0


Z = [0, 0, 0]


@pytest.mark.parametrize(("kwargs", "error", "pattern"), [
    ({"kappa": [1.0, 2.0], "phi": Z}, ccik.ShapeError, r"kappa must have shape.*3\).*\(2,\)"),
    ({"kappa": [0, 0, 0], "phi": [0, 0]}, ccik.ShapeError, r"phi must have shape"),
    ({"kappa": [0, np.nan, 0], "phi": [0, 0, 0]}, ccik.NonFiniteError, r"kappa must be finite"),
    ({"kappa": [0, 0, 0], "phi": [0, 0, 0], "lengths": [1, 1, 0]}, ccik.InvalidLengthError, "> 0"),
    ({"kappa": Z, "phi": Z, "lengths": [1, 1]}, ccik.ShapeError, "lengths must have shape"),
    ({"kappa": np.zeros((2, 3)), "phi": np.zeros((4, 3))}, ccik.ShapeError, "broadcastable"),
    ({"kappa": 0.0, "phi": [0, 0, 0]}, ccik.ShapeError, r"got shape \(\)"),
    ({"kappa": ["a", "b", "c"], "phi": [0, 0, 0]}, ccik.InputTypeError, "real numbers"),
])
def test_bad_configurations(kwargs: dict[str, object], error: type[Exception],
                            pattern: str) -> None:
    robot = ccik.Robot([1, 1, 1])
    for fn in (robot.fk, robot.frames, robot.jacobian, robot.backbone):
        with pytest.raises(error, match=pattern):
            fn(**kwargs)  # type: ignore[arg-type]


def test_backbone_needs_two_points() -> None:
    with pytest.raises(ccik.InvalidOptionError, match=">= 2"):
        ccik.Robot([1.0]).backbone([0.0], [0.0], points_per_segment=1)
