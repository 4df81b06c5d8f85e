"""``ccik solve``: the IK of one target (pose, point, or point and direction) for a
robot file."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import tyro
from rich.table import Table

import ccik
from ccik._console import wide_console
from ccik.errors import InvalidOptionError
from ccik.solvers.methods import DEFAULT_METHOD
from ccik.solvers.options import DEFAULT_OPTIONS, Task


def quaternion_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a quaternion ``[w, x, y, z]`` (scalar first; normalised here)."""
    q = q / np.max(np.abs(q))  # scaled first: the norm of 1e-300 or 1e300 entries is 0 or inf
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def target_and_task(position: tuple[float, float, float],
                    quaternion: tuple[float, float, float, float] | None,
                    rotation_vector: tuple[float, float, float] | None,
                    direction: tuple[float, float, float] | None) -> tuple[np.ndarray, Task]:
    """The (4, 4) target and its task: a pose from a position and one rotation
    (quaternion W X Y Z, scalar first, normalised; or a rotation vector [rad]), a
    pointing target from a position and a direction, or a position alone."""
    given = [name for name, v in (("--quaternion", quaternion),
                                  ("--rotation-vector", rotation_vector),
                                  ("--direction", direction)) if v is not None]
    if len(given) > 1:
        raise InvalidOptionError(f"give at most one of --quaternion, --rotation-vector and "
                                 f"--direction; got {' and '.join(given)}")
    if direction is not None:
        return ccik.pointing_target(position, direction), "pointing"
    if quaternion is None and rotation_vector is None:
        T = np.eye(4)
        T[:3, 3] = position
        return T, "position"
    if quaternion is not None:
        q = np.asarray(quaternion, dtype=float)
        if not np.all(np.isfinite(q)) or not np.any(q):
            raise InvalidOptionError(f"--quaternion must be finite and non-zero; got {quaternion}")
        R = quaternion_matrix(q)
    else:
        rv = np.asarray(rotation_vector, dtype=float)
        if not np.all(np.isfinite(rv)):
            raise InvalidOptionError(f"--rotation-vector must be finite; got {rotation_vector}")
        R = ccik.se3.exp(np.concatenate([rv, np.zeros(3)]))[:3, :3]
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = position
    return T, "pose"


def result_dict(robot: ccik.Robot, res: ccik.IKResult, task: str) -> dict[str, Any]:
    """The result as plain JSON."""
    out: dict[str, Any] = {
        "robot": robot.name, "unit": robot.unit, "task": task, "method": res.method,
        "success": res.success, "status": res.status.name, "iterations": res.iterations,
        "position_error": res.position_error, "rotation_error": res.rotation_error,
        "kappa": res.kappa.tolist(), "phi": res.phi.tolist(), "lengths": res.lengths.tolist(),
        "bending": (res.kappa * res.lengths).tolist(),
        "within_limits": bool(robot.within_limits(res.kappa, res.phi, res.lengths)),
    }
    if res.clearance is not None:
        out["clearance"] = res.clearance
    if res.actuators is not None and robot.routing is not None:
        out["actuator_lengths"] = res.actuators.tolist()
        out["actuator_displacements"] = (res.actuators - robot.routing.nominal[:, None]).tolist()
    return out


def solve_command(robot: Annotated[Path, tyro.conf.Positional],
                  position: tuple[float, float, float],
                  quaternion: tuple[float, float, float, float] | None = None,
                  rotation_vector: tuple[float, float, float] | None = None,
                  direction: tuple[float, float, float] | None = None,
                  method: str = DEFAULT_METHOD, max_iter: int = DEFAULT_OPTIONS.max_iter,
                  tol: float = DEFAULT_OPTIONS.tol, scene: Path | None = None,
                  margin: float = DEFAULT_OPTIONS.margin,
                  json_output: Annotated[bool, tyro.conf.arg(name="json")] = False) -> int:
    """Solve the IK of one target for the robot of a TOML robot file: a pose (position
    and a rotation), a point and a direction for the tip's z axis (pointing), or a
    point alone (position; the rotation is free). A target out of reach prints the
    closest configuration found and exits 1.

    Args:
        robot: the robot file (see ccik.robot_file; examples in examples/robots/).
        position: target tip position X Y Z, in the robot file's length unit.
        quaternion: target rotation as a unit quaternion W X Y Z (scalar first).
        rotation_vector: target rotation as a rotation vector RX RY RZ [rad].
        direction: target direction DX DY DZ of the tip's z axis (pointing task).
        method: IK method (auto = lm, or the paper's jacobian, dls, vvl).
        max_iter: maximum number of iterations.
        tol: relative tolerance (position: tol x the robot's total length; rotation: tol rad).
        scene: a scene file (TOML [[obstacles]]; may be the robot file itself): the whole
            body keeps --margin from its obstacles (method lm/auto).
        margin: clearance kept from the scene's obstacles, in the robot's length unit.
        json_output: print the result as JSON.
    """
    r = ccik.Robot.from_file(robot)
    T, task = target_and_task(position, quaternion, rotation_vector, direction)
    obstacles = None if scene is None else ccik.Scene.from_file(scene)
    res = ccik.solve(r, T, method, ccik.SolveOptions(max_iter=max_iter, tol=tol, task=task,
                                                     margin=margin), scene=obstacles)
    data = result_dict(r, res, task)
    if json_output:
        print(json.dumps(data, indent=2))
        return 0 if res.success else 1
    console = wide_console(100)
    unit = r.unit or "length unit"
    rotation = {"pose": f" and {res.rotation_error:.3g} rad",
                "pointing": f" and its axis {res.rotation_error:.3g} rad",
                "position": ""}[task]
    console.print(f"{r.name or robot.name} ({task} task): {res.method}, {res.status.name} "
                  f"after {res.iterations} iterations; tip {res.position_error:.3g} {unit}"
                  f"{rotation} from the target; "
                  f"{'within' if data['within_limits'] else 'OUTSIDE'} the limits"
                  + ("" if res.clearance is None else
                     f"; body {res.clearance:.4g} {unit} from the nearest obstacle"),
                  markup=False, highlight=False)
    table = Table(title="solution")
    for col in ("segment", f"kappa [1/{unit}]", "phi [rad]", f"length [{unit}]",
                "bending [rad]"):
        table.add_column(col, justify="right")
    for i in range(r.n_segments):
        table.add_row(str(i + 1), f"{res.kappa[i]:.6g}", f"{res.phi[i]:.6g}",
                      f"{res.lengths[i]:.6g}", f"{data['bending'][i]:.6g}")
    console.print(table)
    if res.actuators is not None and r.routing is not None:
        kind = r.routing.spec.kind
        act = Table(title=f"{kind}: length / displacement from straight [{unit}]")
        act.add_column("segment", justify="right")
        for j in range(r.routing.count):
            deg = np.rad2deg(r.routing.angles[0, j] - r.routing.offsets[0])
            act.add_column(f"#{j + 1} (+{deg:.0f} deg)", justify="right")  # as the viewer
        disp = data["actuator_displacements"]
        for i in range(r.n_segments):
            act.add_row(str(i + 1), *(f"{res.actuators[i, j]:.6g} / {disp[i][j]:+.4g}"
                                      for j in range(r.routing.count)))
        console.print(act)
    return 0 if res.success else 1


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and solve."""
    return int(tyro.cli(solve_command, args=list(argv), prog=prog))
