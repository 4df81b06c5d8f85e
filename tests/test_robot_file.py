"""Robot files (TOML), the shipped examples and ``ccik solve``."""

import json
from pathlib import Path

import numpy as np
import pytest

import ccik
from ccik.actuators.routing import BoundRouting
from ccik.cli.main import main

ROBOTS = sorted(Path("examples/robots").glob("*.toml"))


def _routing(robot: ccik.Robot) -> BoundRouting:
    assert robot.routing is not None
    return robot.routing


def test_the_examples_are_shipped():
    assert {p.name for p in ROBOTS} >= {"tendon-3section.toml", "benchmark-2x4cm.toml",
                                         "bellows-3segment.toml"}


@pytest.mark.parametrize("path", ROBOTS, ids=lambda p: p.stem)
def test_examples_read_and_round_trip(path, tmp_path):
    robot = ccik.Robot.from_file(path)
    robot.to_file(tmp_path / "copy.toml")
    assert ccik.Robot.from_file(tmp_path / "copy.toml") == robot


def test_micsolver_layout():
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    spec = robot.actuators
    assert isinstance(spec, ccik.Tendons)
    assert spec.count == 3
    assert spec.radius == 0.042
    np.testing.assert_allclose(np.rad2deg(_routing(robot).offsets), [0, 80, 40])


@pytest.mark.parametrize(("text", "message"), [
    ("lengths = [1, 2]\nmax_bendng = 1\n", "unknown key(s) ['max_bendng']"),
    ("max_bending = 1\n", "missing key 'lengths'"),
    ("lengths = [1, 2]\n[tendons]\ncount = 3\n", "missing key 'radius' in [tendons]"),
    ("lengths = [1, 2]\n[tendons]\nradius = 0.1\ncuont = 3\n", "unknown key(s) ['cuont']"),
    ("lengths = [1, -2]\n", "lengths must all be > 0"),
    ("lengths = [1, 2\n", "not valid TOML"),
])
def test_bad_files_name_the_file_and_the_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ccik.RobotFileError) as info:
        ccik.Robot.from_file(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)


def test_ccik_solve_prints_json_with_actuators(capsys):
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    kappa, phi = np.array([4.0, 6.0, 2.0]), np.array([0.3, -1.0, 2.0])
    T = robot.fk(kappa, phi)
    rv = ccik.se3.log(T)[:3]  # rotation vector of the target
    code = main(["solve", "examples/robots/tendon-3section.toml", "--position", *map(str, T[:3, 3]),
                 "--rotation-vector", *map(str, rv), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["success"]
    assert out["within_limits"]
    reached = robot.fk(np.array(out["kappa"]), np.array(out["phi"]))
    np.testing.assert_allclose(reached, T, atol=1e-8)
    np.testing.assert_allclose(out["actuator_lengths"],
                               robot.actuator_lengths(np.array(out["kappa"]),
                                                      np.array(out["phi"])), atol=1e-15)


def test_ccik_solve_without_rotation_solves_the_position(capsys):
    robot = ccik.Robot.from_file("examples/robots/benchmark-2x4cm.toml")
    point = robot.fk(np.array([20.0, 30.0]), np.array([0.4, -1.2]))[:3, 3]
    code = main(["solve", "examples/robots/benchmark-2x4cm.toml", "--position", *map(str, point),
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["task"] == "position"
    reached = robot.fk(np.array(out["kappa"]), np.array(out["phi"]))[:3, 3]
    np.testing.assert_allclose(reached, point, atol=1e-9)


def test_ccik_solve_with_a_direction_solves_the_pointing(capsys):
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    T = robot.fk(np.array([4.0, 6.0, 2.0]), np.array([0.3, -1.0, 2.0]))
    code = main(["solve", "examples/robots/tendon-3section.toml", "--position", *map(str, T[:3, 3]),
                 "--direction", *map(str, 2.0 * T[:3, 2]), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["task"] == "pointing"
    reached = robot.fk(np.array(out["kappa"]), np.array(out["phi"]))
    np.testing.assert_allclose(reached[:3, 3], T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(reached[:3, 2], T[:3, 2], atol=1e-8)


def test_ccik_solve_with_two_rotations_is_a_one_line_error(capsys):
    code = main(["solve", "examples/robots/benchmark-2x4cm.toml", "--position", "0", "0", "0.08",
                 "--quaternion", "1", "0", "0", "0", "--direction", "0", "0", "1"])
    assert code == 2
    assert "--quaternion and --direction" in capsys.readouterr().err


def test_ccik_solve_numbers_tendons_from_one_as_the_viewer(capsys):
    # issue 26, item 24: segments and tendons both counted from 1 (the viewer's #1..#3)
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    T = robot.fk(np.array([4.0, 6.0, 2.0]), np.array([0.3, -1.0, 2.0]))
    rv = ccik.se3.log(T)[:3]
    main(["solve", "examples/robots/tendon-3section.toml", "--position", *map(str, T[:3, 3]),
          "--rotation-vector", *map(str, rv)])
    out = capsys.readouterr().out
    assert "#1 (" in out
    assert "#3 (" in out
    assert "#0 (" not in out


def test_bending_limits_in_degrees_and_beyond_two_turns(tmp_path):
    # issue 26, item 16: "max_bending = 120" meant as degrees became 120 rad silently
    path = tmp_path / "robot.toml"
    path.write_text("lengths = [0.1, 0.1]\nmax_bending = 120\n")
    with pytest.raises(ccik.RobotFileError, match=r"radians .* max_bending_deg"):
        ccik.Robot.from_file(path)
    path.write_text("lengths = [0.1, 0.1]\nmax_bending_deg = [120, 90]\n")
    robot = ccik.Robot.from_file(path)
    np.testing.assert_allclose(robot.limits.max_bending, np.deg2rad([120.0, 90.0]), rtol=1e-15)
    path.write_text("lengths = [0.1]\nmax_bending_deg = 90\nmax_bending = 1.0\n")
    with pytest.raises(ccik.RobotFileError, match="not both"):
        ccik.Robot.from_file(path)
    with pytest.raises(ccik.InvalidOptionError, match=r"at most 12\.57"):
        ccik.Robot([1.0], max_bending=13.0)
    assert ccik.Robot([1.0], max_bending=np.inf).limits.max_bending[0] == np.inf
