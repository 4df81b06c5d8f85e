"""Run a study into a results directory: plan, skip finished chunks, execute, store."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from ccik._console import wide_console
from ccik.study.chunks import plan
from ccik.study.executors import DaskExecutor, LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.storage import ResultsStore

DEFAULT_CHUNK_TRIALS = 1000


class _RateColumn(ProgressColumn):
    """Trials per second."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-- trials/s" if speed is None else f"{speed:,.0f} trials/s")


@dataclass(frozen=True)
class StudyRun:
    """What a run did."""

    store: ResultsStore
    chunks: int
    skipped: int
    seconds: float


def run_study(protocol: Protocol, out: Path, executor: LocalExecutor | DaskExecutor,
              chunk_trials: int = DEFAULT_CHUNK_TRIALS, console: Console | None = None,
              show_progress: bool = True,
              finish: Callable[[StudyRun], None] | None = None) -> StudyRun:
    """Solve every missing chunk of ``protocol`` into ``out``; returns the run's record.
    ``finish`` (the summary and report, say) runs with the run's record while the
    directory is still locked, so a second run waiting on it sees the finished files."""
    import time

    if console is None:
        console = wide_console(110, stderr=True)
    store = ResultsStore(out, protocol, chunk_trials)
    start = time.perf_counter()
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                        MofNCompleteColumn(), TextColumn("trials"), _RateColumn(),
                        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                        console=console, disable=not show_progress)
    def waiting() -> None:
        console.print(f"ccik study: another run is writing {out}; waiting for it to finish "
                      f"(its chunks are then reused)", markup=False, highlight=False)

    with executor, store.locked(waiting):  # connect first: a failure leaves no protocol
        note = store.open()
        if note is not None:
            console.print(f"ccik study: note: {note}", markup=False, highlight=False)
        store.clean_temporaries()
        keys = plan(protocol, chunk_trials)
        pending = [k for k in keys if not store.is_complete(k)]
        total = sum(k.trials for k in keys)
        done = total - sum(k.trials for k in pending)
        with progress:
            task = progress.add_task(f"study ({executor.description})", total=total,
                                     completed=done)
            for key, table in executor.map(protocol, pending):
                store.write_chunk(key, table)
                progress.advance(task, key.trials)
        record = StudyRun(store, len(keys), len(keys) - len(pending),
                          time.perf_counter() - start)
        if finish is not None:
            finish(record)
    return record
