"""The study in a scene: targets drawn clear, success counting clearance for every
method (the exact query on the stored answers), the protocol's JSON, the CLI and report."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import ccik
from ccik.errors import InvalidOptionError
from ccik.study.chunks import ChunkKey, chunk_joints
from ccik.study.compute import solve_chunk
from ccik.study.protocol import PRESETS, Protocol

SCENE = ccik.Scene([ccik.Sphere([0.7, 0.0, 2.2], 0.4), ccik.Sphere([-0.5, 0.5, 2.6], 0.35),
                    ccik.Capsule([0.0, -0.8, 0.5], [0.0, -0.8, 3.5], 0.15)])
ROBOT = ccik.Robot([1.0, 1.0, 1.0, 1.0], radius=0.05)
MARGIN = 0.01


def protocol(trials: int = 150) -> Protocol:
    base = PRESETS["quick"]
    return base.replace(segments=(4,), methods=("jacobian", "lm"), trials=trials,
                        robot_description=ROBOT.to_dict(), scene_description=SCENE.to_dict(),
                        options=base.options.replace(margin=MARGIN))


def test_targets_are_clear_and_success_counts_clearance() -> None:
    p = protocol()
    key = ChunkKey(4, 0, 0, p.trials)
    theta, phi, ell = chunk_joints(p, key)
    assert (ROBOT.clearance(theta / ell, phi, ell, scene=SCENE).min(axis=-1) >= MARGIN).all()
    free = chunk_joints(p.replace(scene_description=None), key)[0]
    assert not np.array_equal(theta, free)  # colliding draws were drawn again
    table = solve_chunk(p, key).to_pandas()
    for method, rows in table.groupby("method"):
        kappa = np.stack(rows["final_kappa"].to_numpy())
        phis = np.stack(rows["final_phi"].to_numpy())
        clear = ROBOT.clearance(kappa, phis, scene=SCENE).min(axis=-1) >= MARGIN
        success = rows["success"].to_numpy()
        assert not (success & ~clear).any()  # no collision counted as success
        hits = np.stack(rows["first_hit"].to_numpy())
        assert (hits[~clear] == -1).all()
        assert (rows["status"].to_numpy()[~clear] == "COLLISION").all()
        if method == "lm":
            assert clear.all()  # lm keeps the scene
            assert success.mean() >= 0.98
        else:
            assert (~clear).sum() >= 10  # the paper's methods take no scene: some collide


def test_the_protocol_json_leaves_a_free_space_study_unchanged() -> None:
    free = PRESETS["quick"].to_json()
    assert "scene_description" not in free
    assert Protocol.from_json(json.loads(json.dumps(free))) == PRESETS["quick"]
    p = protocol()
    assert Protocol.from_json(json.loads(json.dumps(p.to_json()))) == p
    assert p.scene == SCENE
    with pytest.raises(InvalidOptionError, match="scene_description"):
        p.replace(scene_description=[1, 2])


def test_the_cli_runs_a_study_in_a_scene(tmp_path: Path) -> None:
    SCENE.to_file(tmp_path / "scene.toml")
    ROBOT.to_file(tmp_path / "robot.toml")
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "ccik.cli.main", "study", "--robot", str(tmp_path / "robot.toml"),
            "--scene", str(tmp_path / "scene.toml"), "--margin", str(MARGIN), "--trials", "60",
            "--methods", "jacobian", "lm", "--out", str(out), "--no-progress"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    report = (out / "report.md").read_text()
    assert "## Scene" in report
    assert "3 obstacles (2 sphere, 1 capsule); margin 0.01" in report
    assert "Not judged on this study: the paper's claims are about free space" in report
    rows = pq.read_table(next((out / "chunks").glob("*.parquet"))).to_pandas()
    assert set(rows["method"]) == {"jacobian", "lm"}
    done = subprocess.run([*argv[:3], "study", "--resume", str(out), "--no-progress",
                           "--no-report"], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    assert "0 chunk(s) solved, 1 already done" in done.stdout
    bad = subprocess.run([*argv[:3], "study", "--margin", "0.1", "--trials", "5"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode != 0
    assert "give --scene too" in bad.stderr + bad.stdout
