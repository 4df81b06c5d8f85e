"""Scene files (TOML): ``[[obstacles]]`` tables, in a file of their own or in a robot file.

::

    [[obstacles]]
    kind = "sphere"                  # sphere, capsule, box, half-space or mesh
    center = [0.05, 0.0, 0.12]       # in the robot's base frame and length unit
    radius = 0.02

    [[obstacles]]
    kind = "capsule"
    a = [0.0, 0.05, 0.0]
    b = [0.0, 0.05, 0.3]
    radius = 0.01

    [[obstacles]]
    kind = "box"
    center = [-0.1, 0.0, 0.15]
    half_extents = [0.02, 0.1, 0.15]
    rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # optional: its axes

    [[obstacles]]
    kind = "half-space"              # the free side is where the normal points
    point = [0.0, 0.0, -0.01]
    normal = [0.0, 0.0, 1.0]

    [[obstacles]]
    kind = "mesh"                    # a file trimesh reads, relative to this file
    file = "part.stl"
    scale = 0.001                    # optional: drawn in mm
    offset = [0.0, 0.0, 0.2]         # optional: where its origin goes
    # or inline: vertices = [[x, y, z], ...] and faces = [[i, j, k], ...]

This module reads and writes the plain description (:meth:`ccik.Scene.to_dict`); errors
name the file (and :meth:`ccik.Scene.from_file` the obstacle and key).
"""

from __future__ import annotations

import errno
from pathlib import Path
from typing import Any

import tomli_w

from ccik._toml_file import read_toml
from ccik.errors import SceneFileError

MAX_FILE_BYTES = 1 << 22
"""Largest scene file read (4 MiB: tens of thousands of obstacles)."""


def read_scene_data(path: str | Path) -> dict[str, Any]:
    """``{"obstacles": [...]}`` of the TOML file ``path`` (other keys, such as a robot
    file's, are left out); a file without ``obstacles`` is refused."""
    if not isinstance(path, str | Path):
        raise SceneFileError(f"a scene file path must be a str or pathlib.Path; got "
                             f"{type(path).__name__}")
    p = Path(path)
    data = read_toml(p, "scene file", SceneFileError, MAX_FILE_BYTES)
    if "obstacles" not in data:
        raise SceneFileError(f"{p}: no [[obstacles]] tables (a scene file lists its "
                             f"obstacles as [[obstacles]] with a 'kind')")
    return {"obstacles": data["obstacles"]}


def write_scene_data(data: dict[str, Any], path: str | Path) -> None:
    """Write a scene description (:meth:`ccik.Scene.to_dict`) as a TOML file."""
    target = Path(path)
    if target.exists() and not target.is_file():
        raise SceneFileError(f"cannot write scene file {target}: "
                             f"{OSError(errno.EINVAL, 'not a regular file').strerror}")
    try:
        target.write_text(tomli_w.dumps(data), encoding="utf-8")
    except OSError as exc:
        raise SceneFileError(f"cannot write scene file {target}: {exc.strerror or exc}") \
            from exc
