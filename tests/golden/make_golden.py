"""Record the golden solves of ``tests/test_golden.py`` (run once, before issue 11's reshape).

    python tests/golden/make_golden.py

Written against the API of that time (keyword options on ``solve_batch``); it was run
at the commit that introduced it and is kept as the record of how ``golden.npz`` was
made. The cases (options as plain dicts, robots, targets, starts) are stored in the
file itself, so the test rebuilds them with whatever API is current.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

import ccik

HERE = Path(__file__).parent
FIELDS = ("kappa", "phi", "lengths", "status", "iterations", "error", "length_error",
          "position_error", "rotation_error", "first_hit", "pose_first_hit")
PAPER = {"criterion": "twist", "best_iterate": False, "canonical": False}

OPTION_SETS: dict[str, list[dict[str, Any]]] = {
    "jacobian": [{}, PAPER, {**PAPER, "beta": 0.3, "tols": [1e-4, 1e-6]},
                 {"beta": 1.0, "max_iter": 60, "history": True}, {"rcond": 1e-10, "tol": 1e-6}],
    "dls": [{}, PAPER, {**PAPER, "damping": 0.05, "beta": 0.7},
            {"damping": 0.0, "max_iter": 60, "history": True}, {"position_tol": 1e-9,
                                                                "rotation_tol": 1e-7}],
    "vvl": [{}, PAPER, {**PAPER, "length_ratio": 0.5, "tols": [1e-4]},
            {"beta": 0.3, "max_iter": 60, "history": True}, {"canonical": False, "tol": 1e-10}],
    "lm": [{}, PAPER, {"patience": 5, "seed": 3, "restart_range": 2.0, "tols": [1e-4, 1e-6]},
           {"bending_limit": 1.5, "max_iter": 60, "history": True},
           {"lm_scale": 1.0, "lm_floor": 1e-9, "best_iterate": False},
           {"patience": 0, "criterion": "twist", "max_iter": 200}],
}
ROBOTS = {1: [1.0], 2: [0.3, 0.2], 3: [30.0, 25.0, 20.0], 5: [1.0] * 5,
          7: [0.9, 1.1, 1.0, 0.8, 1.2, 1.0, 0.7]}


def case_inputs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Targets (8, 4, 4) and starts kappa0, phi0 (8, n) of one case."""
    robot = ccik.Robot(ROBOTS[n])
    rng = np.random.default_rng(seed)
    theta = np.concatenate([rng.uniform(0, np.pi / 2, (4, n)), rng.uniform(0, np.pi, (3, n))])
    phi = rng.uniform(-np.pi, np.pi, (7, n))
    targets = robot.fk(theta / robot.lengths, phi)
    far = np.eye(4)
    far[:3, 3] = [0.2, -0.1, 2.5 * robot.total_length]  # unreachable
    targets = np.concatenate([targets, far[None]])
    kappa0 = np.zeros((8, n))
    phi0 = np.zeros((8, n))
    kappa0[6:] = rng.uniform(-1.0, 1.0, (2, n)) / robot.lengths
    phi0[6:] = rng.uniform(-np.pi, np.pi, (2, n))
    return targets, kappa0, phi0, robot.lengths


def main() -> None:
    cases: list[dict[str, Any]] = []
    arrays: dict[str, np.ndarray] = {}
    for method, sets in OPTION_SETS.items():
        for s, options in enumerate(sets):
            for n in ROBOTS:
                seed = 1000 * s + n
                targets, kappa0, phi0, lengths = case_inputs(n, seed)
                opts = {k: v for k, v in options.items() if k != "history"}
                history = bool(options.get("history", False))
                batch = ccik.solve_batch(ccik.Robot(lengths), targets, method, kappa0=kappa0,
                                         phi0=phi0, history=history, **opts)
                key = f"c{len(cases)}"
                cases.append({"key": key, "method": method, "options": opts,
                              "history": history, "n": n, "seed": seed})
                arrays[f"{key}_targets"] = targets
                arrays[f"{key}_kappa0"] = kappa0
                arrays[f"{key}_phi0"] = phi0
                arrays[f"{key}_robot_lengths"] = lengths
                for field in FIELDS:
                    arrays[f"{key}_{field}"] = np.asarray(getattr(batch, field))
                if batch.history is not None:
                    for part in ("kappa", "phi", "lengths", "error"):
                        arrays[f"{key}_history_{part}"] = getattr(batch.history, part)
    arrays["cases"] = np.array(json.dumps(cases))
    np.savez_compressed(HERE / "golden.npz", **arrays)  # type: ignore[arg-type]
    solves = sum(len(arrays[f"{c['key']}_iterations"]) for c in cases)
    print(f"{len(cases)} cases, {solves} solves written to {HERE / 'golden.npz'}")


if __name__ == "__main__":
    main()
