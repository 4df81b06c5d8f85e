"""Bitwise regression against solves recorded before issue 11's reshape of the kernel.

``tests/golden/golden.npz`` holds 840 solves (every method, n = 1..7, unit, mixed and
millimetre lengths, straight and random starts, reachable and unreachable targets, the
paper's conventions and ccik's, several options, some with history), recorded by
``tests/golden/make_golden.py`` with the code of that time. Every result must be the
same to the last bit.

The DLS and lm entries were re-recorded once, deliberately, by
``tests/golden/rerecord.py`` (its log is in the file's ``rerecorded`` entry): issue 14
changed their damped step's rounding (certified normal equations,
``ccik._kernels.linalg.damped``). Of their 440 solves, every converged lm solve kept its
iteration count; the differences were in runs that do not converge (DLS wandering for 500
iterations, one lm run without restarts) and one DLS run that now converges. The
benchmark Jacobian and VVL entries are those of the original recording.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ccik

GOLDEN = Path(__file__).parent / "golden" / "golden.npz"
FIELDS = ("kappa", "phi", "lengths", "status", "iterations", "error", "length_error",
          "position_error", "rotation_error", "first_hit", "pose_first_hit")

with np.load(GOLDEN) as _data:
    STORED = {k: _data[k] for k in _data.files}
CASES: list[dict[str, Any]] = json.loads(str(STORED["cases"]))


# The cases store options as the keyword arguments of the API of the time.
PARTS = {"damping": ("dls", "damping"), "length_ratio": ("vvl", "length_ratio"),
         "seed": ("lm", "seed"), "patience": ("lm", "patience"),
         "bending_limit": ("lm", "bending_limit"), "lm_scale": ("lm", "scale"),
         "polish": ("lm", "polish"),
         "lm_floor": ("lm", "floor"), "restart_range": ("lm", "restart_range")}


# Defaults of the time that have changed since (lm.patience: 8 since issue 12; lm.polish,
# new in issue 13, did not exist; a coiled answer was a success until issue 26).
RECORDED_DEFAULTS = {"patience": 15, "polish": 0, "coiled_success": True}


def case_options(recorded: dict[str, Any]) -> ccik.SolveOptions:
    top: dict[str, Any] = {}
    parts: dict[str, dict[str, Any]] = {"dls": {}, "vvl": {}, "lm": {}}
    for key, value in {**RECORDED_DEFAULTS, **recorded}.items():
        if key in PARTS:
            part, name = PARTS[key]
            parts[part][name] = value
        else:
            top[key] = tuple(value) if isinstance(value, list) else value
    return ccik.SolveOptions(dls=ccik.DLSOptions(**parts["dls"]),
                             vvl=ccik.VVLOptions(**parts["vvl"]),
                             lm=ccik.LMOptions(**parts["lm"]), **top)


def solve_case(case: dict[str, Any]) -> ccik.BatchResult:
    key = case["key"]
    return ccik.solve_batch(ccik.Robot(STORED[f"{key}_robot_lengths"]), STORED[f"{key}_targets"],
                            case["method"], case_options(case["options"]),
                            kappa0=STORED[f"{key}_kappa0"], phi0=STORED[f"{key}_phi0"],
                            history=case["history"])


@pytest.mark.parametrize("method", ["jacobian", "dls", "vvl", "lm"])
def test_results_are_bitwise_those_recorded(method: str) -> None:
    cases = [c for c in CASES if c["method"] == method]
    assert len(cases) >= 25
    for case in cases:
        batch = solve_case(case)
        key = case["key"]
        for field in FIELDS:
            got = np.asarray(getattr(batch, field))
            want = STORED[f"{key}_{field}"]
            assert got.dtype == want.dtype, (case, field)
            assert got.tobytes() == want.tobytes(), (case, field)
        if case["history"]:
            assert batch.history is not None
            for part in ("kappa", "phi", "lengths", "error"):
                got = getattr(batch.history, part)
                assert got.tobytes() == STORED[f"{key}_history_{part}"].tobytes(), (case, part)
