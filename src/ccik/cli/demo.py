"""``ccik demo``: the paper's 4-segment validation case, printed readably."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import tyro
from rich.console import Console
from rich.table import Table

import ccik
from ccik import paper_case
from ccik._console import wide_console
from ccik._extras import require
from ccik.cli.arguments import writable_output
from ccik.errors import InvalidOptionError


def _matrix_table(title: str, M: np.ndarray, fmt: str = "{: .6f}") -> Table:
    table = Table(title=title, show_header=False, box=None, pad_edge=False)
    for _ in range(M.shape[1]):
        table.add_column(justify="right")
    for row in M:
        table.add_row(*(fmt.format(v) for v in row))
    return table


def run(console: Console) -> None:
    """Print the validation case: configuration, end pose, Jacobian rank and singular values."""
    robot = paper_case.robot()
    kappa, phi = paper_case.KAPPA, paper_case.PHI

    def say(text: str) -> None:
        console.print(text, markup=False, highlight=False)

    console.rule("[bold]ccik demo: the paper's 4-segment validation case")
    say("lengths l = [1, 1, 1, 1]")
    say("kappa = [pi/2, pi/3, pi/4, pi/5] = " + np.array2string(kappa, precision=6))
    say("phi   = [pi/5, pi/4, pi/2, 3pi/4] = " + np.array2string(phi, precision=6))
    say("bending angles kappa l [rad] = " + np.array2string(kappa * robot.lengths,
                                                                   precision=6))
    T = robot.fk(kappa, phi)
    console.print(_matrix_table("\nend-effector pose T_e (base frame)", T))
    for name, wrt in (("J_new = [J_kappa J_phi] (6 x 8)", False),
                      ("with virtual lengths [J_kappa J_phi J_l] (6 x 12)", True)):
        J = robot.jacobian(kappa, phi, wrt_lengths=wrt)
        s = np.linalg.svd(J, compute_uv=False)
        rank = int(np.sum(s > 1e-15 * s[0]))
        say(f"\nJacobian {name}: rank {rank}")
        say("  singular values: " + np.array2string(s, precision=6))
    J0 = robot.jacobian(np.zeros(4), np.zeros(4))
    s0 = np.linalg.svd(J0, compute_uv=False)
    say(f"\nAt the straight start (kappa = phi = 0) the Jacobian has rank "
                  f"{int(np.sum(s0 > 1e-15 * s0[0]))}: singular values "
                  + np.array2string(s0, precision=3))


def solve_table(console: Console) -> None:
    """Solve the validation target with every method from two starts."""
    robot, target = paper_case.robot(), paper_case.target()
    starts = (("straight", None, None),
              ("opposite", paper_case.OPPOSITE_KAPPA0, paper_case.OPPOSITE_PHI0))
    paper = ccik.SolveOptions.paper()
    table = Table(title=f"\nIK of the validation target (the paper's criterion e_V < "
                        f"{paper.tol:g}, beta {paper.beta:g}, at most {paper.max_iter} "
                        f"iterations; vvl lengths start at {paper.vvl.length_ratio:.3g} L)")
    for col in ("start", "method", "status", "iterations", "final e_V",
                "max |l-L|", "max |kappa l|", "coiled"):
        table.add_column(col, justify="left" if col in ("start", "method", "status") else "right")
    for label, kappa0, phi0 in starts:
        for name in ccik.method_names():
            res = ccik.solve(robot, target, name, paper, kappa0=kappa0,
                             phi0=phi0)
            table.add_row(label, name, res.status.name, str(res.iterations), f"{res.error:.3g}",
                          f"{res.length_error:.3g}", f"{res.max_bending:.3g}",
                          "yes" if res.coiled else "no")
    console.print(table)
    console.print("starts: straight = all kappa, phi zero; opposite = kappa*/2 in the planes "
                  "phi* + pi (bending away from the target). max |kappa l| in rad; coiled = "
                  "some segment bent past 2 pi.", markup=False, highlight=False)


def robot_demo(path: Path, gif: Path | None, console: Console) -> None:
    """IK of a random reachable target of the robot in the file ``path`` (drawn within its
    limits, seed 0) by every method that applies, and lm's run as a GIF."""
    from ccik.study.sampling import configurations_within

    robot = ccik.Robot.from_file(path)
    console.rule(f"[bold]ccik demo: {robot.name or path.name}")
    console.print(repr(robot), markup=False, highlight=False)
    rng = np.random.default_rng(0)
    theta, phi, ell = configurations_within(rng, 1, robot, (0.0, np.pi / 2), (-np.pi, np.pi))
    goal = (theta[0] / ell[0], phi[0], ell[0])
    target = robot.fk(*goal)
    console.print("target: FK of bending angles " + np.array2string(theta[0], precision=4)
                  + " rad, planes " + np.array2string(phi[0], precision=4) + " rad, lengths "
                  + np.array2string(ell[0], precision=4), markup=False, highlight=False)
    table = Table(title="\nIK from the straight start (ccik's defaults)")
    for col in ("method", "status", "iterations", "position error", "rotation error [rad]",
                "within limits"):
        table.add_column(col, justify="left" if col in ("method", "status") else "right")
    for name in ccik.method_names():
        if not ccik.get_method(name).supports(robot):
            continue
        res = ccik.solve(robot, target, name)
        inside = bool(robot.within_limits(res.kappa, res.phi, res.lengths))
        table.add_row(name, res.status.name, str(res.iterations), f"{res.position_error:.3g}",
                      f"{res.rotation_error:.3g}", "yes" if inside else "NO")
    console.print(table)
    if gif is not None:
        res = ccik.solve(robot, target, "lm", history=True)
        _animate(gif, res, 1.0, robot=robot, goal=goal)
        console.print(f"\nanimation of lm ({res.status.name}, {res.iterations} iterations) "
                      f"written to {gif}", markup=False, highlight=False)


def demo(gif: Path | None = None, gif_method: str = "vvl",
         gif_beta: float = ccik.SolveOptions().beta, robot: Path | None = None) -> None:
    """The paper's 4-segment validation case: kinematics and IK by each method; or, with
    --robot FILE, IK of a random reachable target of that robot.

    Args:
        gif: also write an animated GIF of one IK run in 3D to this path.
        gif_method: the method of the animated run.
        gif_beta: its step factor (ccik's default; the report's beta table gives each
            method's iterations on this case at every beta of its sweep).
        robot: a robot file (TOML): demonstrate that robot instead (with --gif: lm's run).
    """
    console = wide_console(110)
    if gif is not None:
        if gif.suffix.lower() != ".gif":
            raise InvalidOptionError(f"--gif {gif}: give a file name ending in .gif")
        writable_output(gif, "--gif")
        require("matplotlib", "study", "--gif")  # before any work
    elif gif_method != "vvl" or gif_beta != ccik.SolveOptions().beta:
        raise InvalidOptionError("--gif-method and --gif-beta set the animated run of --gif "
                                 "FILE; give --gif too")
    if robot is not None:
        robot_demo(robot, gif, console)
        return
    run(console)
    solve_table(console)
    if gif is not None:
        from ccik.experiments.validation_case import traced_run
        res = traced_run(gif_method, ccik.SolveOptions.paper(beta=gif_beta))
        _animate(gif, res, gif_beta)
        console.print(f"\nanimation of {gif_method} (beta {gif_beta:g}, {res.status.name}, "
                      f"{res.iterations} iterations) written to {gif}", markup=False,
                      highlight=False)


def _animate(gif: Path, res: ccik.IKResult, beta: float, **where: Any) -> None:
    """Write the animated GIF of ``res``; a file that cannot be written (a full disk, a
    file system that refuses it) is a one-line error."""
    from ccik.report.animation import ik_animation

    try:
        ik_animation(gif, res, beta, **where)
    except OSError as exc:
        raise InvalidOptionError(f"--gif {gif}: cannot write it ({exc.strerror or exc})") \
            from exc


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and run the demo."""
    tyro.cli(demo, args=list(argv), prog=prog)
    return 0
