"""Category 3: wrong successes, checked by an independent computation.

Robots: unit 4-segment, ``Robot([0.05, 0.03])`` and ``examples/robots/*.toml``. For every
method (auto, lm, jacobian, dls, vvl) that supports the robot (one that does not must be
refused with a ``CcikError``), criterion (tip, twist), task (pose, position, pointing)
and weights (1, 1), (10, 1), (1, 10) (position, rotation): seeded reachable targets (FK
of configurations drawn within the robot's limits) and unreachable ones (the tip 1.5 x
the robot's length away), solved by ``ccik.solve`` and by ``ccik.solve_batch``.

Every answer is recomputed without ccik's kinematics: the tip by the Webster-Jones arc
formula (``tests/oracles.py``) at the answer's lengths and, when they differ from the
nominal ones on a robot whose segments cannot extend, at the nominal lengths too (the
robot the user has). The documented criterion is then tested on it:

* tip: position error < ``position_tol`` (``tol x total length`` by default) and the
  task's rotation measure (the rotation angle for pose, the angle between z axes for
  pointing, none for position) < ``rotation_tol``;
* twist: the task's residual < ``tol``: ``e_V = |log(T_D T^-1)|`` for pose (a closed-form
  SE(3) logarithm here, translations in units of ``robot.length_unit``), the distance
  over the length unit for position, and for pointing the root of the squared pointing
  angle plus the squared scaled distance; weights never enter it;
* lengths within the bound of the criterion (``position_tol``, or ``tol x length unit``)
  of L for inextensible segments, all lengths > 0, ``robot.within_limits`` True, and
  for a robot without a bending limit no segment bent past 2 pi.

A ``success`` failing any of these is a ``wrong success``. Independently of success, a
reported ``position_error``, ``rotation_error``, ``error`` or ``length_error`` that
differs from its recomputation by more than ``1e-9`` relative (plus ``1e-12`` x the
quantity's scale; ``length_error`` over the inextensible segments only, and a
``position_error`` measured on virtual lengths only when it is further than the length
bound from the nominal robot's), or ``physical`` True with lengths further from L than
the length bound, is a ``wrong error``. A measure within ``1e-9`` relative of its bound is given
the benefit of rounding.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.fault_cases.forking import Finished, Job, run_jobs
from benchmarks.fault_cases.outcome import (
    HANG,
    OK,
    TRACEBACK,
    WRONG_ERROR,
    WRONG_REFUSAL,
    WRONG_SUCCESS,
    Outcome,
)

CATEGORY = "3 wrong successes"
PREFIX = "@@case "
METHODS = ("auto", "lm", "jacobian", "dls", "vvl")
CRITERIA = ("tip", "twist")
TASKS = ("pose", "position", "pointing")
WEIGHTS = ((1.0, 1.0), (10.0, 1.0), (1.0, 10.0))
REACHABLE, UNREACHABLE = 6, 2
"""Targets per (robot, method, criterion, task, weights); ``--quick``: 2 and 1."""
SINGLE = 3
"""Of them, solved one at a time by ``ccik.solve`` (all by ``solve_batch``; ``--quick``:
1)."""
REL, FLOOR = 1e-9, 1e-12
"""Relative and absolute (times the quantity's scale) slack of every comparison."""


def robots(repo: str) -> dict[str, Any]:
    import ccik

    out = {"unit 4-segment": ccik.Robot([1.0] * 4), "Robot([0.05, 0.03])":
           ccik.Robot([0.05, 0.03])}
    from pathlib import Path

    for path in sorted((Path(repo) / "examples" / "robots").glob("*.toml")):
        out[path.stem] = ccik.Robot.from_file(path)
    return out


@dataclass
class Combo:
    index: int
    robot: str
    method: str
    criterion: str
    task: str
    weights: tuple[float, float]

    @property
    def label(self) -> str:
        w = "1" if self.weights == (1.0, 1.0) else f"{self.weights[0]:g}/{self.weights[1]:g}"
        return f"{self.method}, {self.criterion}, {self.task}, w={w}"


def combos(names: list[str]) -> list[Combo]:
    out: list[Combo] = []
    for r in names:
        for m in METHODS:
            for c in CRITERIA:
                for t in TASKS:
                    for w in WEIGHTS:
                        out.append(Combo(len(out), r, m, c, t, w))
    return out


# -- the independent checks ------------------------------------------------------------------


def _rotation_log(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    rv: np.ndarray = Rotation.from_matrix(R).as_rotvec()
    return rv


def twist_norm(TD: np.ndarray, T: np.ndarray, unit: float) -> float:
    """``|log(T_D T^-1)|`` with translations divided by ``unit`` (closed form)."""
    A, B = TD.copy(), T.copy()
    A[:3, 3] /= unit
    B[:3, 3] /= unit
    E = A @ np.linalg.inv(B)
    w = _rotation_log(E[:3, :3])
    theta = float(np.linalg.norm(w))
    W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if theta < 1e-8:
        Jinv = np.eye(3) - 0.5 * W + W @ W / 12.0
    else:
        c = 1.0 / theta**2 - (1 + math.cos(theta)) / (2 * theta * math.sin(theta))
        Jinv = np.eye(3) - 0.5 * W + c * W @ W
    v = Jinv @ E[:3, 3]
    return float(math.sqrt(theta**2 + float(v @ v)))


def measures(task: str, TD: np.ndarray, T: np.ndarray, unit: float) -> tuple[float, float, float]:
    """(position error, the task's rotation measure, the task's twist-criterion residual)."""
    from tests.oracles import tip_errors

    pos, rot = tip_errors(TD, T)
    if task == "position":
        return pos, 0.0, pos / unit
    if task == "pointing":
        zd, ze = TD[:3, 2], T[:3, 2]
        angle = math.atan2(float(np.linalg.norm(np.cross(ze, zd))), float(ze @ zd))
        return pos, angle, math.hypot(angle, pos / unit)
    return pos, rot, twist_norm(TD, T, unit)


def check(robot: Any, combo: Combo, tol: float, TD: np.ndarray, res: Any) -> list[tuple[str, str]]:
    """The failed checks of one answer: (outcome, what) pairs."""
    from tests.oracles import fk_webster_jones

    kappa, phi, ell = (np.asarray(res.kappa), np.asarray(res.phi), np.asarray(res.lengths))
    L, unit, total = robot.lengths, robot.length_unit, robot.total_length
    extensible = bool(np.any(robot.extensible))
    ptol = tol * total if combo.criterion == "tip" else None
    length_bound = ptol if ptol is not None else tol * unit
    bad: list[tuple[str, str]] = []
    physical = bool(np.all(ell > 0))
    T = fk_webster_jones(kappa, phi, ell) if physical else None
    T_nominal = fk_webster_jones(kappa, phi, L)
    lerr = float(np.max(np.abs(ell - L)))
    at_nominal = measures(combo.task, TD, T_nominal, unit)
    mine = measures(combo.task, TD, T, unit) if T is not None else at_nominal

    def differs(reported: float, value: float, scale: float) -> bool:
        return not abs(float(reported) - value) <= REL * abs(value) + FLOOR * scale

    def above(value: float, bound: float) -> bool:
        return value >= bound * (1 + REL)

    if res.success:
        if combo.criterion == "tip":
            rtol = tol
            if above(mine[0], ptol):  # type: ignore[arg-type]
                bad.append((WRONG_SUCCESS, f"tip {mine[0]:.3g} >= position_tol {ptol:.3g}"))
            if combo.task != "position" and above(mine[1], rtol):
                bad.append((WRONG_SUCCESS, f"rotation {mine[1]:.3g} >= rotation_tol {rtol:.3g}"))
        elif above(mine[2], tol):
            bad.append((WRONG_SUCCESS, f"residual {mine[2]:.3g} >= tol {tol:.3g} (reported "
                                       f"error {res.error:.3g})"))
        if not physical:
            bad.append((WRONG_SUCCESS, f"lengths {ell} not all > 0"))
        if not extensible and above(lerr, length_bound):
            bad.append((WRONG_SUCCESS, f"lengths {lerr:.3g} from L (bound {length_bound:.3g})"))
        if not robot.within_limits(kappa, phi, ell):
            bad.append((WRONG_SUCCESS, "outside the robot's limits (within_limits False)"))
        bend = float(np.max(np.abs(kappa * ell)))
        if not robot.has_limits and bend > 2 * math.pi:
            bad.append((WRONG_SUCCESS, f"coiled: a segment bent {bend:.3g} rad > 2 pi"))
    if not extensible and lerr > 0 and physical:
        nominal = at_nominal[0]
        if differs(res.position_error, nominal, total) \
                and abs(res.position_error - nominal) > length_bound:
            bad.append((WRONG_ERROR, f"position_error {res.position_error:.3g} is the virtual "
                                     f"robot's ({mine[0]:.3g}); at the nominal lengths the tip "
                                     f"is {nominal:.3g} away"))
    elif differs(res.position_error, mine[0], total):
        bad.append((WRONG_ERROR, f"position_error {res.position_error:.6g} != {mine[0]:.6g}"))
    if differs(res.rotation_error, mine[1], 1.0):
        bad.append((WRONG_ERROR, f"rotation_error {res.rotation_error:.6g} != {mine[1]:.6g}"))
    if differs(res.error, mine[2], 1.0):
        bad.append((WRONG_ERROR, f"error {res.error:.6g} != the task's residual {mine[2]:.6g}"))
    fixed = ~np.asarray(robot.extensible)  # extensible lengths are free, not an error
    virtual = float(np.max(np.abs(ell - L)[fixed])) if fixed.any() else 0.0
    if combo.method == "vvl":
        # vvl's answer is at the robot's lengths; length_error is its virtual robot's gap
        # when it stopped (documented), which the answer cannot reproduce: check that
        # physical is exactly "that gap below the length bound".
        gap = float(res.length_error)
        if not (math.isfinite(gap) and gap >= 0.0):
            bad.append((WRONG_ERROR, f"length_error {gap!r} is not a finite gap >= 0"))
        elif not extensible and bool(res.physical) != (gap < length_bound):
            bad.append((WRONG_ERROR, f"physical {bool(res.physical)} with a virtual gap "
                                     f"{gap:.3g} (bound {length_bound:.3g})"))
    elif differs(res.length_error, virtual, total):
        bad.append((WRONG_ERROR, f"length_error {res.length_error:.6g} != {virtual:.6g}"))
    if not extensible and physical and bool(res.physical) and above(lerr, length_bound) \
            and not res.success:
        bad.append((WRONG_ERROR, f"physical True with lengths {lerr:.3g} from L (bound "
                                 f"{length_bound:.3g})"))
    return bad


# -- the child -------------------------------------------------------------------------------


def targets(robot: Any, task: str, rng: np.random.Generator, reachable: int,
            unreachable: int) -> np.ndarray:
    """(k, 4, 4) targets of ``task``: FK of configurations within the limits, then poses
    whose tip is 1.5 x the robot's length away."""
    import ccik
    from ccik.study.sampling import configurations_within

    theta, phi, ell = configurations_within(rng, reachable + unreachable, robot,
                                            (0.0, math.pi / 2), (-math.pi, math.pi))
    T = robot.fk(theta / ell, phi, ell)
    far = T[reachable:].copy()
    for k in range(far.shape[0]):
        p = far[k, :3, 3]
        far[k, :3, 3] = p / np.linalg.norm(p) * 1.5 * robot.total_length
    T = np.concatenate([T[:reachable], far])
    if task == "pointing":
        T = ccik.pointing_target(T[:, :3, 3], T[:, :3, 2])
    return np.asarray(T)


def run_combo(combo: Combo, robot: Any, seed: int, reachable: int, unreachable: int,
              singles: int = SINGLE) -> list[dict[str, Any]]:
    """Solve and check one combination; one record per answer."""
    import ccik

    out: list[dict[str, Any]] = []
    rng = np.random.default_rng([seed, combo.index])
    TD = targets(robot, combo.task, rng, reachable, unreachable)
    options = ccik.SolveOptions(criterion=combo.criterion, task=combo.task,  # type: ignore[arg-type]
                                position_weight=combo.weights[0],
                                rotation_weight=combo.weights[1])
    base = f"ws-{combo.index:04d}"
    if not ccik.get_method(combo.method).supports(robot):
        try:
            ccik.solve(robot, TD[0], combo.method, options)
        except ccik.CcikError:
            return [{"id": f"{base}-refused", "outcome": OK, "detail": ""}]
        except Exception as exc:
            return [{"id": f"{base}-refused", "outcome": TRACEBACK,
                     "detail": f"{type(exc).__name__}: {exc}"[:300]}]
        return [{"id": f"{base}-refused", "outcome": WRONG_SUCCESS,
                 "detail": "a method that does not support the robot solved it"}]
    answers: list[tuple[str, Any, int]] = []
    try:
        batch = ccik.solve_batch(robot, TD[:, :3, 3] if combo.task == "position" else TD,
                                 combo.method, options)
        answers += [(f"{base}-batch{k}", batch[k], k) for k in range(len(batch))]
        for k in range(min(singles, len(TD))):
            target = TD[k, :3, 3] if combo.task == "position" else TD[k]
            answers.append((f"{base}-single{k}", ccik.solve(robot, target, combo.method,
                                                            options), k))
    except ccik.CcikError as exc:
        return [{"id": f"{base}-refused", "outcome": WRONG_REFUSAL,
                 "detail": f"{type(exc).__name__}: {exc}"[:300]}]
    except Exception as exc:
        return [{"id": f"{base}-raised", "outcome": TRACEBACK,
                 "detail": f"{type(exc).__name__}: {exc}"[:300]}]
    for case_id, res, k in answers:
        failed = check(robot, combo, options.tol, TD[k], res)
        reach = "reachable" if k < reachable else "unreachable"
        if not failed:
            out.append({"id": case_id, "outcome": OK, "detail": ""})
            continue
        first = WRONG_SUCCESS if any(o == WRONG_SUCCESS for o, _ in failed) else failed[0][0]
        what = "; ".join(w for o, w in failed if o == first)
        out.append({"id": case_id, "outcome": first, "check": what.split(" ")[0],
                    "detail": f"{what} ({combo.method} on {combo.robot}, {reach} target, "
                              f"status {_status_name(res.status)})"[:400]})
    return out


def _status_name(status: Any) -> str:
    import ccik

    try:
        return ccik.Status(int(status)).name
    except ValueError:
        return f"{status} (not a Status)"


def child(names: list[str], all_combos: list[Combo], repo: str, seed: int,
          reachable: int, unreachable: int, singles: int) -> int:
    sys.path.insert(0, repo)
    rs = robots(repo)
    for combo in all_combos:
        if combo.robot not in names:
            continue
        for record in run_combo(combo, rs[combo.robot], seed, reachable, unreachable,
                                singles):
            print(PREFIX + json.dumps(record), flush=True)
    return 0


def _counts(quick: bool) -> tuple[int, int]:
    return (2, 1) if quick else (REACHABLE, UNREACHABLE)


def run(ctx: Any) -> list[Outcome]:
    import ccik

    names = list(robots(str(ctx.ws.repo)))
    del ccik
    all_combos = combos(names)
    reachable, unreachable = _counts(ctx.quick)
    by_index = {c.index: c for c in all_combos}
    outcomes: list[Outcome] = []
    repo = str(ctx.ws.repo)

    def finish(job: Job, f: Finished) -> None:
        seen = 0
        for line in f.stdout.splitlines():
            if not line.startswith(PREFIX):
                continue
            r = json.loads(line[len(PREFIX):])
            seen += 1
            combo = by_index[int(r["id"].split("-")[1])]
            check_name = r.get("check", "").rstrip(":")
            weights = "1" if combo.weights == (1.0, 1.0) else "not 1"
            family = f"{check_name or r['outcome']} ({combo.criterion}, {combo.task}, " \
                     f"w={weights}, {combo.method})"
            outcomes.append(Outcome(CATEGORY, r["id"], family, r["outcome"], r["detail"],
                                    f"{sys.executable} benchmarks/fault_campaign.py --replay "
                                    f"{r['id']}{' --quick' if ctx.quick else ''}",
                                    group=f"{check_name} (weights {weights})",
                                    variant=f"{combo.method}/{combo.criterion}/{combo.task}"))
        if f.hung or f.status != 0:
            last = next((ln for ln in reversed(f.stderr.splitlines()) if ln.strip()), "")
            outcomes.append(Outcome(CATEGORY, f"ws-{job.key}", job.key,
                                    HANG if f.hung else TRACEBACK,
                                    f"the child {'hung' if f.hung else 'died'} after {seen} "
                                    f"answers: {last[:200]}"))

    singles = 1 if ctx.quick else SINGLE
    jobs = [Job(name, lambda name=name: child([name], all_combos, repo, ctx.seed,  # type: ignore[misc]
                                              reachable, unreachable, singles),
                timeout=ctx.timeout, progress=True, cwd=ctx.ws.scratch) for name in names]
    run_jobs(jobs, ctx.parallel, lambda j, f: finish(j, f))
    return outcomes


def replay(case_id: str, seed: int, quick: bool = False) -> int:
    """Run the combination of one case here and print every failed check."""
    from pathlib import Path

    repo = str(Path(__file__).resolve().parents[2])
    rs = robots(repo)
    all_combos = combos(list(rs))
    index = int(case_id.split("-")[1])
    combo = all_combos[index]
    reachable, unreachable = _counts(quick)
    print(f"# {case_id}: {combo.robot}, {combo.label}")
    for r in run_combo(combo, rs[combo.robot], seed, reachable, unreachable,
                       1 if quick else SINGLE):
        if r["id"] == case_id or r["outcome"] != OK:
            print(r["id"], r["outcome"], r["detail"])
    return 0
