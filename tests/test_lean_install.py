"""A lean install (issue 26, item 25): the core is numpy, numba and tomli-w; the command
line, the study, Dask and the viewer are extras, and a command whose extra is missing says
which one to install.

Each run is a subprocess in which only what an install of ccik with some extras would
bring can be imported (``tests.dependency_closure.only``: the closure of pyproject's
requirements through the installed packages' metadata, the standard library and ccik);
every other package is refused as if it were not installed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ccik
from ccik.cli.main import COMMANDS
from tests.dependency_closure import PROJECT, closure, importable, only, requirements
from tests.oracles import fk_webster_jones

ROOT = Path(__file__).resolve().parents[1]
OPTIONAL = ("scipy", "pandas", "pyarrow", "matplotlib", "dask", "distributed", "tyro", "rich",
            "filelock", "viser")
"""Packages of the extras, none of which the core may need or bring."""
CLI = "import sys\nfrom ccik.cli.main import main\nsys.exit(main(sys.argv[1:]))\n"
"""What the ``ccik`` script runs."""


def run(extras: tuple[str, ...], code: str, *args: str,
        cwd: Path) -> subprocess.CompletedProcess[str]:
    """Python ``code`` with ``args`` where only ccik with ``extras`` is installed."""
    return subprocess.run([sys.executable, "-c", only(extras) + code, *args], cwd=cwd,
                          capture_output=True, text=True, timeout=900)


def one_line_naming(done: subprocess.CompletedProcess[str], extra: str) -> bool:
    """Exit status 2, no traceback, one line on stderr naming ``pip install 'ccik[extra]'``."""
    err = done.stderr.strip()
    return (done.returncode == 2 and "Traceback" not in err and "\n" not in err
            and f"pip install 'ccik[{extra}]'" in err)


def test_the_core_alone_brings_and_imports_no_extra_and_solves(tmp_path: Path) -> None:
    assert closure() & set(OPTIONAL) == set()
    kappa, phi = np.array([0.5, 0.7, 0.9]), np.array([0.1, 1.2, -2.0])
    code = f"""
import json, sys
import numpy as np
import ccik
robot = ccik.Robot([1.0, 1.0, 1.0])
target = robot.fk(np.array({kappa.tolist()}), np.array({phi.tolist()}))
res = ccik.solve(robot, target)
batch = ccik.solve_batch(robot, np.stack([target, target]))
robot.to_file("robot.toml")
print(json.dumps({{"kappa": res.kappa.tolist(), "phi": res.phi.tolist(),
                  "batch": batch.success.tolist(),
                  "read_back": ccik.Robot.from_file("robot.toml").lengths.tolist(),
                  "imported": sorted(m for m in {OPTIONAL!r} if m in sys.modules)}}))
"""
    done = run((), code, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["imported"] == []
    reached = fk_webster_jones(out["kappa"], out["phi"], [1.0, 1.0, 1.0])
    target = fk_webster_jones(kappa, phi, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(reached, target, atol=1e-7)
    assert out["batch"] == [True, True]
    assert out["read_back"] == [1.0, 1.0, 1.0]


def test_ccik_solve_demo_and_bench_need_only_the_cli_extra(tmp_path: Path) -> None:
    robot_file = ROOT / "examples" / "robots" / "tendon-3section.toml"
    robot = ccik.Robot.from_file(robot_file)
    goal = robot.fk(np.array([4.0, 6.0, 2.0]), np.array([0.3, -1.0, 2.0]))
    x, y, z, w = Rotation.from_matrix(goal[:3, :3]).as_quat()
    q = 2.5 * np.array([w, x, y, z])  # scalar first, not normalised
    done = run(("cli",), CLI, "solve", str(robot_file), "--position", *map(str, goal[:3, 3]),
               "--quaternion", *map(str, q), "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["success"]
    reached = robot.fk(np.array(out["kappa"]), np.array(out["phi"]))
    np.testing.assert_allclose(reached, goal, atol=1e-7)
    demo = run(("cli",), CLI, "demo", cwd=tmp_path)
    assert demo.returncode == 0, demo.stderr
    assert "CONVERGED" in demo.stdout
    bench = run(("cli",), CLI, "bench", "--segments", "2", "--methods", "lm", "--targets", "20",
                "--baseline-targets", "2", "--scaling-targets", "20", "--no-cold", cwd=tmp_path)
    assert bench.returncode == 0, bench.stderr
    assert "speed-up" in bench.stdout


@pytest.mark.parametrize(("extras", "args", "extra"), [
    ((), ["solve", "robot.toml", "--position", "0", "0", "1"], "cli"),
    ((), ["study", "--help"], "study"),
    (("cli",), ["study", "--help"], "study"),
    (("cli",), ["sweep", "--help"], "study"),
    (("cli",), ["report", "results/quick"], "study"),
    (("cli",), ["demo", "--gif", "run.gif"], "study"),
    (("cli",), ["view"], "view"),
])
def test_a_missing_extra_is_named_in_one_line(tmp_path: Path, extras: tuple[str, ...],
                                              args: list[str], extra: str) -> None:
    done = run(extras, CLI, *args, cwd=tmp_path)
    assert one_line_naming(done, extra), (done.returncode, done.stderr)
    assert list(tmp_path.iterdir()) == []  # nothing was written


def test_the_study_extra_runs_the_local_study_and_names_dask_for_workers(
        tmp_path: Path) -> None:
    assert {"dask", "distributed"} & closure(("study",)) == set()
    study = ["study", "--trials", "12", "--segments", "2", "--methods", "jacobian",
             "--no-report", "--no-progress"]
    done = run(("study",), CLI, *study, "--out", "local", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Success rate %" in done.stdout
    assert (tmp_path / "local" / "summary.csv").is_file()
    for executor in (["--workers", "2"], ["--dask", "tcp://127.0.0.1:1"]):
        done = run(("study",), CLI, *study, "--out", "dask", *executor, cwd=tmp_path)
        assert one_line_naming(done, "dask"), (executor, done.returncode, done.stderr)
        assert not (tmp_path / "dask").exists()


def test_help_runs_with_the_core_alone_and_names_each_commands_extra(tmp_path: Path) -> None:
    done = run((), CLI, "--help", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    for name, command in COMMANDS.items():
        line = next(line for line in lines if line.split()[:1] == [name])
        assert line.endswith(f"[{command.extra}]"), line


def test_the_extras_table_is_pyprojects() -> None:
    from ccik._extras import EXTRAS

    extras = set(PROJECT["optional-dependencies"])
    assert set(EXTRAS) == extras - {"dev"}
    assert {command.extra for command in COMMANDS.values()} <= set(EXTRAS)
    core = importable(closure())
    for extra, modules in EXTRAS.items():
        for req in requirements([extra])[len(requirements()):]:
            assert importable([req.name]) & set(modules), (extra, req.name)  # each listed
        assert set(modules) <= importable(closure([extra])) - core, extra  # and brought
