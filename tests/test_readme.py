"""Every code block of the README runs as pasted (issue 26, item 18).

The Python blocks run in order in one namespace, as a reader pasting them one after the
other into one session would; the ``ccik solve`` command block runs as a command. The
set-up block (a fresh venv) is what CI itself runs; the study and sweep blocks are the
main job and the sweep (minutes), whose options are checked against the CLI's parser.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```(\w*)\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def blocks(lang: str) -> list[str]:
    return [body for kind, body in BLOCKS if kind == lang]


def commands() -> list[list[str]]:
    """Every ``ccik ...`` line of the bash blocks, without its comment, as argv."""
    out = []
    for body in blocks("bash"):
        for line in body.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("ccik "):
                out.append(shlex.split(line))
    return out


def test_the_python_blocks_run_in_order(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # the blocks read examples/robots/ as a clone's root has it
    namespace: dict[str, object] = {}
    python = blocks("python")
    assert len(python) >= 5
    for i, body in enumerate(python):
        code = textwrap.dedent(body)  # a block inside a list item is indented
        exec(compile(code, f"README.md python block {i}", "exec"), namespace)


def test_the_solve_command_runs() -> None:
    solves = [argv for argv in commands() if argv[1] == "solve"]
    assert solves
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    for argv in solves:
        done = subprocess.run([sys.executable, "-m", "ccik.cli.main", *argv[1:]], cwd=ROOT,
                              env=env, capture_output=True, text=True, timeout=900)
        assert done.returncode in (0, 1), done.stderr  # 1: out of reach, said
        assert "Traceback" not in done.stderr


def test_every_command_names_a_subcommand_and_its_options() -> None:
    from ccik.cli.main import COMMANDS

    helps: dict[str, str] = {}
    for argv in commands():
        assert argv[1] in COMMANDS, argv
        if argv[1] not in helps:
            helps[argv[1]] = subprocess.run(
                [sys.executable, "-m", "ccik.cli.main", argv[1], "--help"], cwd=ROOT,
                env={**os.environ, "PYTHONPATH": str(ROOT / "src"), "COLUMNS": "200"},
                capture_output=True, text=True, timeout=300).stdout
        help_text = helps[argv[1]]
        for word in argv[2:]:
            if word.startswith("--"):
                assert word.split("=")[0] in help_text, (argv, word)
