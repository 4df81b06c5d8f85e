"""``ccik solve``: the IK of one target pose for a robot file."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import tyro
from rich.table import Table
from scipy.spatial.transform import Rotation

import ccik
from ccik._console import wide_console
from ccik.errors import InvalidOptionError


def target_pose(position: tuple[float, float, float],
                quaternion: tuple[float, float, float, float] | None,
                rotation_vector: tuple[float, float, float] | None) -> np.ndarray:
    """The (4, 4) target from a position and one rotation (quaternion W X Y Z, scalar
    first, normalised; or a rotation vector [rad])."""
    if (quaternion is None) == (rotation_vector is None):
        raise InvalidOptionError(
            "give the target's rotation with exactly one of --quaternion W X Y Z or "
            "--rotation-vector RX RY RZ (a full pose: position-only targets are not "
            "supported yet)")
    if quaternion is not None:
        q = np.asarray(quaternion, dtype=float)
        if not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0.0:
            raise InvalidOptionError(f"--quaternion must be finite and non-zero; got {quaternion}")
        R = Rotation.from_quat(q, scalar_first=True).as_matrix()
    else:
        R = Rotation.from_rotvec(np.asarray(rotation_vector, dtype=float)).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = position
    return T


def result_dict(robot: ccik.Robot, res: ccik.IKResult) -> dict[str, Any]:
    """The result as plain JSON."""
    out: dict[str, Any] = {
        "robot": robot.name, "unit": robot.unit, "method": res.method,
        "success": res.success, "status": res.status.name, "iterations": res.iterations,
        "position_error": res.position_error, "rotation_error": res.rotation_error,
        "kappa": res.kappa.tolist(), "phi": res.phi.tolist(), "lengths": res.lengths.tolist(),
        "bending": (res.kappa * res.lengths).tolist(),
        "within_limits": bool(robot.within_limits(res.kappa, res.phi, res.lengths)),
    }
    if res.actuators is not None and robot.routing is not None:
        out["actuator_lengths"] = res.actuators.tolist()
        out["actuator_displacements"] = (res.actuators - robot.routing.nominal[:, None]).tolist()
    return out


def solve_command(robot: Annotated[Path, tyro.conf.Positional],
                  position: tuple[float, float, float],
                  quaternion: tuple[float, float, float, float] | None = None,
                  rotation_vector: tuple[float, float, float] | None = None,
                  method: str = "auto", max_iter: int = 500, tol: float = 1e-8,
                  json_output: Annotated[bool, tyro.conf.arg(name="json")] = False) -> int:
    """Solve the IK of one target pose for the robot of a TOML robot file.

    Args:
        robot: the robot file (see ccik.robot_file; examples in robots/).
        position: target tip position X Y Z, in the robot file's length unit.
        quaternion: target rotation as a unit quaternion W X Y Z (scalar first).
        rotation_vector: target rotation as a rotation vector RX RY RZ [rad].
        method: IK method (auto = lm, jacobian, dls, vvl).
        max_iter: maximum number of iterations.
        tol: relative tolerance (position: tol x the robot's total length; rotation: tol rad).
        json_output: print the result as JSON.
    """
    r = ccik.Robot.from_file(robot)
    T = target_pose(position, quaternion, rotation_vector)
    res = ccik.solve(r, T, method, ccik.SolveOptions(max_iter=max_iter, tol=tol))
    data = result_dict(r, res)
    if json_output:
        print(json.dumps(data, indent=2))
        return 0 if res.success else 1
    console = wide_console(100)
    unit = r.unit or "length unit"
    console.print(f"{r.name or robot.name}: {res.method}, {res.status.name} after "
                  f"{res.iterations} iterations; tip {res.position_error:.3g} {unit} and "
                  f"{res.rotation_error:.3g} rad from the target; "
                  f"{'within' if data['within_limits'] else 'OUTSIDE'} the limits",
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
            act.add_column(f"#{j} (+{deg:.0f} deg)", justify="right")
        disp = data["actuator_displacements"]
        for i in range(r.n_segments):
            act.add_row(str(i + 1), *(f"{res.actuators[i, j]:.6g} / {disp[i][j]:+.4g}"
                                      for j in range(r.routing.count)))
        console.print(act)
    return 0 if res.success else 1


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and solve."""
    return int(tyro.cli(solve_command, args=list(argv), prog=prog))
