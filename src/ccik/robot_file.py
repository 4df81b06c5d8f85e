"""Robot description files (TOML): read with :mod:`tomllib`, written with ``tomli-w``.

A file holds the keyword arguments of :class:`ccik.Robot` at its top level and at
most one actuator table::

    name = "3-section tendon robot"
    unit = "m"                       # a label: every length in the file uses it
    lengths = [0.1, 0.1, 0.1]        # nominal segment lengths
    max_bending = 1.5707963267948966 # optional, rad, scalar or one per segment
                                     # (or max_bending_deg = 90.0, in degrees)
    max_curvature = 20.0             # optional, 1/unit
    length_limits = [[0.05, 0.15], [0.05, 0.15], [0.05, 0.15]]  # optional: extensible
    radius = 0.005                   # optional: the body's radius [unit] (default 0)

    [tendons]                        # or [bellows]
    radius = 0.042                   # routing radius [unit], scalar or per segment
    offsets = [0.0, 1.396, 0.698]    # angle of actuator 0 per segment [rad]
    count = 3                        # actuators per segment
    limits = [-0.02, 0.02]           # optional displacement range [unit]

A robot file may also hold the robot's scene as ``[[obstacles]]`` tables
(:mod:`ccik.scene_file`): the robot leaves them out, :meth:`ccik.Scene.from_file` reads
them.

Errors name the file and the key. This module reads and writes the plain description
(:meth:`ccik.Robot.to_dict`); :meth:`ccik.Robot.from_file` and :meth:`~ccik.Robot.to_file`
turn it into a robot and back, so the file format knows nothing of :class:`ccik.Robot`.
"""

from __future__ import annotations

import errno
import math
from pathlib import Path
from typing import Any

import tomli_w

from ccik._toml_file import read_toml
from ccik.errors import RobotFileError

MAX_FILE_BYTES = 1 << 20
"""Largest robot file read (1 MiB: thousands of segments)."""
ROBOT_KEYS = ("name", "unit", "lengths", "max_bending", "max_curvature", "length_limits",
              "radius")
FILE_KEYS = ("max_bending_deg",)
"""Keys of a file only: ``max_bending_deg`` is ``max_bending`` in degrees."""
ACTUATOR_TABLES = ("tendons", "bellows")
ACTUATOR_KEYS = ("radius", "offsets", "count", "limits")
SCENE_KEY = "obstacles"
"""A robot file's scene tables (``[[obstacles]]``), which the robot leaves out."""


def read_robot_data(path: str | Path) -> dict[str, Any]:
    """The robot description (:meth:`ccik.Robot.from_dict`'s input) in the TOML file
    ``path``, its keys checked."""
    p = Path(path)
    data = read_toml(p, "robot file", RobotFileError, MAX_FILE_BYTES)
    data.pop(SCENE_KEY, None)  # the robot's scene: ccik.Scene.from_file reads it
    check_robot_data(data, str(p))
    if "max_bending_deg" in data:  # degrees in the file, radians in the robot
        if "max_bending" in data:
            raise RobotFileError(f"{p}: give max_bending [rad] or max_bending_deg [deg], "
                                 f"not both")
        degrees = data.pop("max_bending_deg")
        values = degrees if isinstance(degrees, list) else [degrees]
        if any(isinstance(v, bool) for v in values):
            raise RobotFileError(f"{p}: max_bending_deg must be a number or one number per "
                                 f"segment; got {degrees!r}")
        try:
            data["max_bending"] = [math.radians(v) for v in degrees] \
                if isinstance(degrees, list) else math.radians(degrees)
        except TypeError as exc:
            raise RobotFileError(f"{p}: max_bending_deg must be a number or one number per "
                                 f"segment; got {degrees!r}") from exc
    return data


def check_robot_data(data: dict[str, Any], source: str) -> None:
    """Refuse unknown or missing keys of a parsed file (``source`` names it in errors)."""
    keys = (*ROBOT_KEYS, *FILE_KEYS)
    unknown = sorted(set(data) - set(keys) - set(ACTUATOR_TABLES))
    if unknown:
        raise RobotFileError(f"{source}: unknown key(s) {unknown}; valid keys are "
                             f"{list(keys)} and the tables {list(ACTUATOR_TABLES)}")
    if "lengths" not in data:
        raise RobotFileError(f"{source}: missing key 'lengths' (the nominal segment lengths)")
    for table in ACTUATOR_TABLES:
        if table in data:
            if not isinstance(data[table], dict):
                raise RobotFileError(f"{source}: '{table}' must be a table ([{table}])")
            bad = sorted(set(data[table]) - set(ACTUATOR_KEYS))
            if bad:
                raise RobotFileError(f"{source}: unknown key(s) {bad} in [{table}]; valid "
                                     f"keys are {list(ACTUATOR_KEYS)}")
            if "radius" not in data[table]:
                raise RobotFileError(f"{source}: missing key 'radius' in [{table}]")


def write_robot_data(data: dict[str, Any], path: str | Path) -> None:
    """Write a robot description (:meth:`ccik.Robot.to_dict`) as a TOML robot file (read
    back equal by :func:`read_robot_data`)."""
    target = Path(path)
    if target.exists() and not target.is_file():
        # A FIFO would wait for a reader, a device take the bytes: refuse instead.
        raise OSError(errno.EINVAL, "not a regular file (a directory, device, FIFO or "
                      "socket)", str(target))
    target.write_text(tomli_w.dumps(data), encoding="utf-8")
