"""Category 5: one ``ccik.Solver`` shared by several threads.

2, 3 and 4 threads share one solver (lm, a 3-segment robot in metres); each has its own
seeded reachable targets and calls ``solve`` and ``step`` in turn, all released at once
by a barrier. About 40,000 calls in all (``--quick``: 4,000), plus the same calls with one
solver per thread (the documented use) as a control.

Every call that returns is checked against its own thread's target with the
Webster-Jones formula (``tests/oracles.py``), not ccik's kinematics: an answer whose tip
is further than ``position_tol`` (``1e-8 x`` the robot's length, with ``1e-9`` relative
slack) from its target while ``success`` is True, or whose tip lies on another thread's
target, or whose reported ``position_error`` differs from the recomputed one by more
than ``1e-6`` relative (plus ``1e-12`` x the length), is a ``wrong answer``.
:class:`ccik.ConcurrentUseError` is the correct loud failure (counted as a note); any
other exception is a ``traceback``.
"""

from __future__ import annotations

import json
import sys
import threading
from collections import Counter
from typing import Any

import numpy as np

from benchmarks.fault_cases.forking import Finished, Job, run_jobs
from benchmarks.fault_cases.outcome import (
    HANG,
    LOUD_CONCURRENCY,
    OK,
    TRACEBACK,
    WRONG_ANSWER,
    Outcome,
)

CATEGORY = "5 threads"
PREFIX = "@@threads "
CALLS = 40_000
"""Calls of a full run on the shared solvers (the control doubles it)."""
THREADS = (2, 3, 4)


def _check(robot: Any, res: Any, own: np.ndarray, others: np.ndarray) -> str:
    """Why an answer is wrong for its thread, or ""."""
    from tests.oracles import fk_webster_jones

    ptol = 1e-8 * robot.total_length
    tip = fk_webster_jones(res.kappa, res.phi, res.lengths)[:3, 3]
    mine = float(np.linalg.norm(tip - own))
    if others.size:
        near = np.linalg.norm(others - tip, axis=1)
        k = int(np.argmin(near))
        if near[k] < ptol * 100 and mine > ptol * 100:
            return (f"the answer reaches another thread's target ({near[k]:.2g} from it, "
                    f"{mine:.2g} from its own; success {res.success})")
    if res.success and mine >= ptol * (1 + 1e-9):
        return f"success with the tip {mine:.3g} from its target (tol {ptol:.3g})"
    if abs(res.position_error - mine) > 1e-6 * mine + 1e-12 * robot.total_length:
        return f"position_error {res.position_error:.3g}, recomputed {mine:.3g}"
    return ""


def _work(solver: Any, barrier: threading.Barrier, targets: np.ndarray,
          results: list[Any]) -> None:
    """One thread: ``solve`` and ``step`` in turn on its own targets."""
    barrier.wait()
    for i in range(len(results)):
        try:
            call = solver.solve if i % 2 == 0 else solver.step
            results[i] = call(targets[i])
        except BaseException as exc:
            results[i] = exc


def child(calls: int, seed: int, shared: bool) -> int:
    """Run every thread count; print one JSON record of counts and failures per count."""
    import ccik
    from ccik.study.sampling import configurations_within

    robot = ccik.Robot([0.3, 0.25, 0.2])
    per_count = calls // len(THREADS)
    for k in THREADS:
        rng = np.random.default_rng([seed, k])
        n_calls = per_count // k
        theta, phi, ell = configurations_within(rng, k * n_calls, robot, (0.0, np.pi / 2),
                                                (-np.pi, np.pi))
        targets = robot.fk(theta / ell, phi, ell).reshape(k, n_calls, 4, 4)
        tips = targets[:, :, :3, 3]
        one = ccik.Solver(robot)
        solvers = [one] * k if shared else [ccik.Solver(robot) for _ in range(k)]
        barrier = threading.Barrier(k)
        results: list[list[Any]] = [[None] * n_calls for _ in range(k)]

        threads = [threading.Thread(target=_work, args=(solvers[t], barrier, targets[t],
                                                         results[t])) for t in range(k)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        counts: Counter[str] = Counter()
        failures: list[str] = []
        for t in range(k):
            others = np.concatenate([tips[u] for u in range(k) if u != t])
            for i, res in enumerate(results[t]):
                if isinstance(res, ccik.ConcurrentUseError):
                    counts[LOUD_CONCURRENCY] += 1
                    continue
                if isinstance(res, BaseException):
                    counts[TRACEBACK] += 1
                    failures.append(f"{TRACEBACK}|{type(res).__name__}: {res}"[:300])
                    continue
                why = _check(robot, res, tips[t, i], others)
                if why:
                    counts[WRONG_ANSWER] += 1
                    kind = "solve" if i % 2 == 0 else "step"
                    failures.append(f"{WRONG_ANSWER}|{kind}: {why}"[:300])
                else:
                    counts[OK] += 1
        print(PREFIX + json.dumps({"threads": k, "shared": shared, "counts": counts,
                                   "failures": failures[:200]}), flush=True)
    return 0


def run(ctx: Any) -> list[Outcome]:
    calls = CALLS // 10 if ctx.quick else CALLS
    outcomes: list[Outcome] = []

    def finish(job: Job, f: Finished) -> None:
        shared = job.key == "shared"
        for line in f.stdout.splitlines():
            if not line.startswith(PREFIX):
                continue
            r = json.loads(line[len(PREFIX):])
            k = r["threads"]
            family = f"{k} threads, {'one shared Solver' if shared else 'a Solver each'}"
            failures = list(r["failures"])
            for outcome, count in r["counts"].items():
                for j in range(count):
                    detail = ""
                    if outcome in (TRACEBACK, WRONG_ANSWER):
                        which = [x for x in failures if x.startswith(outcome + "|")]
                        detail = which[j % len(which)].split("|", 1)[1] if which else ""
                    outcomes.append(Outcome(
                        CATEGORY, f"threads-{job.key}-{k}-{outcome}-{j}", family, outcome,
                        detail, f"{sys.executable} benchmarks/fault_campaign.py --only 5"
                        f"{' --quick' if ctx.quick else ''}"))
        if f.hung or f.status != 0:
            last = next((ln for ln in reversed(f.stderr.splitlines()) if ln.strip()), "")
            outcomes.append(Outcome(CATEGORY, f"threads-{job.key}", job.key,
                                    HANG if f.hung else TRACEBACK,
                                    f"the child {'hung' if f.hung else 'died'}: {last[:200]}"))

    jobs = [Job(key, lambda shared=(key == "shared"): child(calls, ctx.seed, shared),  # type: ignore[misc]
                timeout=ctx.timeout, progress=True, cwd=ctx.ws.scratch)
            for key in ("shared", "own")]
    run_jobs(jobs, ctx.parallel, lambda j, f: finish(j, f))
    return outcomes
