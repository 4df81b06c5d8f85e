"""``ccik report DIR``: report.md and the PNG figures of a stored study."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import tyro
from rich.console import Console

from ccik.experiments.stored import load_runs
from ccik.report.sweep import write_sweep_report
from ccik.report.writer import experiments_notice, partial_notice, write_report
from ccik.study.data import StudyData
from ccik.study.sweep import SWEEP_FILE


def report(directory: Annotated[Path, tyro.conf.Positional], figures: bool = True) -> None:
    """Write DIRECTORY/report.md and its figures from the stored results (chunks and
    experiments; nothing is solved: sections whose experiments are not stored are left
    out, and the report names the command that computes them).

    Args:
        directory: a results directory written by 'ccik study', or a sweep directory
            written by 'ccik sweep' (its sweep report).
        figures: also render the PNG figures (otherwise only the tables and claims).
    """
    if (directory / SWEEP_FILE).exists():
        path = write_sweep_report(directory, figures=figures)
        Console().print(f"sweep report written to {path}", markup=False, highlight=False)
        return
    data = StudyData(directory)
    runs = load_runs(data)
    path = write_report(directory, figures=figures, data=data, runs=runs)
    Console().print(f"report written to {path}", markup=False, highlight=False)
    for line in partial_notice(data)[:1] + experiments_notice(data, runs)[:1]:
        Console(stderr=True).print(f"ccik report: warning: {line.replace('**', '')}",
                                   markup=False, highlight=False)


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and write the report."""
    tyro.cli(report, args=list(argv), prog=prog)
    return 0
