"""The benchmark's NumPy baseline solves the same problem as the kernel; the command runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ccik
from ccik.bench import measure, numpy_baseline
from ccik.cli.main import main


@pytest.mark.parametrize("method", ["jacobian", "dls", "vvl", "lm"])
def test_baseline_takes_the_kernels_iterations(method: str) -> None:
    """Same algorithm, different rounding (LAPACK against the kernel's QR and Jacobi):
    on runs that converge without a chaotic transient (<= 40 iterations) both take the
    same number of iterations to within 2; longer runs may part ways, as any two
    implementations of these methods do."""
    robot, targets = measure.study_targets(4, 12, seed=3)
    kernel = ccik.solve_batch(robot, targets, method)
    quick = np.flatnonzero(kernel.success & (kernel.iterations <= 40))[:4]
    assert quick.size >= 2
    for i in quick:
        iters, err = numpy_baseline.solve(robot.lengths, targets[i], method)
        assert abs(iters - int(kernel.iterations[i])) <= 2
        assert err < 1e-8


def test_bench_command_writes_its_figures(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench.json"
    assert main(["bench", "--segments", "2", "3", "--methods", "jacobian", "--targets", "20",
                 "--baseline-targets", "2", "--scaling-targets", "40", "--no-cold",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Microseconds per IK iteration" in text
    assert "speed-up" in text
    record = json.loads(out.read_text())
    assert [row["n"] for row in record["per_iteration"]] == [2, 3]
    assert record["per_iteration"][0]["kernel"]["us_per_iteration"] > 0
    assert record["thread_scaling"]["targets"] == 40
