"""Stale numba caches of the kernels are dropped when any kernel source changes."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import types
from pathlib import Path

from ccik._kernels.cache_guard import MARKER, drop_stale, source_digest


def fake_module(name: str, cache_dir: Path) -> types.ModuleType:
    module = types.ModuleType(f"pkg.{name}")
    dispatcher = types.SimpleNamespace(_cache=types.SimpleNamespace(_cache_path=str(cache_dir)))
    module.kernel = dispatcher  # type: ignore[attr-defined]
    return module


def test_drops_cache_files_when_a_source_changes(tmp_path: Path) -> None:
    src = tmp_path / "src"
    cache = tmp_path / "cache"
    src.mkdir()
    cache.mkdir()
    (src / "steps.py").write_text("x = 1\n")
    modules = [fake_module("steps", cache)]
    mine = cache / "steps.step-10.py311.nbi"
    other = cache / "elsewhere.f-3.py311.nbi"
    mine.write_text("cached")
    other.write_text("not ours")
    assert drop_stale(src, modules) == [mine]  # no marker yet: treated as stale
    assert not mine.exists()
    assert other.exists()
    assert (cache / MARKER).read_text() == source_digest(src)
    mine.write_text("cached again")
    assert drop_stale(src, modules) == []  # same sources: kept
    assert mine.exists()
    (src / "steps.py").write_text("x = 2\n")
    assert drop_stale(src, modules) == [mine]


def test_a_change_in_a_kernel_subfolder_counts(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "solve").mkdir(parents=True)
    (src / "solve" / "steps.py").write_text("x = 1\n")
    before = source_digest(src)
    (src / "solve" / "steps.py").write_text("x = 2\n")
    assert source_digest(src) != before


def test_a_compile_says_what_and_how_long_a_cached_load_is_quiet(tmp_path: Path) -> None:
    """A cold cache: the first fk says it compiles the forward kinematics and how long it
    took; a second process loads it from the cache without a word."""
    code = ("import numpy as np, ccik; "
            "ccik.Robot(np.ones(2)).fk(np.zeros(2), np.zeros(2))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    cold = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True)
    assert re.search(r"ccik: compiling the forward kinematics \(first use, cached "
                     r"afterwards in .*\)\.\.\. \d+\.\d s\n", cold.stderr), cold.stderr
    warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True)
    assert "compiling" not in warm.stderr, warm.stderr
