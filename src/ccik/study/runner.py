"""Run a study into a results directory: plan, skip finished chunks, execute, store."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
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
from ccik.study.chunks import ChunkKey, plan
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
    """Wall time of the run (of all of a sweep's points, run together)."""


def run_study(protocol: Protocol, out: Path, executor: LocalExecutor | DaskExecutor,
              chunk_trials: int = DEFAULT_CHUNK_TRIALS, console: Console | None = None,
              show_progress: bool = True,
              finish: Callable[[StudyRun], None] | None = None) -> StudyRun:
    """Solve every missing chunk of ``protocol`` into ``out``; returns the run's record.
    ``finish`` (the summary and report, say) runs with the run's record while the
    directory is still locked, so a second run waiting on it sees the finished files."""
    store = ResultsStore(out, protocol, chunk_trials)
    return run_stores([store], executor, "study", console, show_progress,
                      None if finish is None else lambda runs: finish(runs[0]))[0]


def run_stores(stores: Sequence[ResultsStore], executor: LocalExecutor | DaskExecutor,
               label: str = "study", console: Console | None = None,
               show_progress: bool = True,
               finish: Callable[[list[StudyRun]], None] | None = None) -> list[StudyRun]:
    """Solve every missing chunk of every store (one study, or a sweep's points) with one
    executor and one progress bar; returns a record per store. Every directory is locked
    for the run and through ``finish``."""
    import time

    if console is None:
        console = wide_console(110, stderr=True)
    start = time.perf_counter()
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                        MofNCompleteColumn(), TextColumn("trials"), _RateColumn(),
                        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                        console=console, disable=not show_progress)

    def waiting(root: Path) -> Callable[[], None]:
        return lambda: console.print(
            f"ccik {label}: another run is writing {root}; waiting for it to finish (its "
            f"chunks are then reused)", markup=False, highlight=False)

    # connect first: a failure leaves no protocol.json behind
    with executor, contextlib.ExitStack() as locks:
        for store in stores:
            locks.enter_context(store.locked(waiting(store.root)))
        tasks: list[tuple[Protocol, ChunkKey]] = []
        owner: list[int] = []
        planned = []
        total = 0
        for i, store in enumerate(stores):
            note = store.open()
            if note is not None:
                console.print(f"ccik {label}: note: {note}", markup=False, highlight=False)
            store.clean_temporaries()
            keys = plan(store.protocol, store.chunk_trials)
            pending = [k for k in keys if not store.is_complete(k)]
            planned.append((len(keys), len(pending)))
            tasks += [(store.protocol, k) for k in pending]
            owner += [i] * len(pending)
            total += sum(k.trials for k in keys)
        done = total - sum(key.trials for _, key in tasks)
        with progress:
            bar = progress.add_task(f"{label} ({executor.description})", total=total,
                                    completed=done)
            for i, table in executor.map(tasks):
                stores[owner[i]].write_chunk(tasks[i][1], table)
                progress.advance(bar, tasks[i][1].trials)
        seconds = time.perf_counter() - start
        records = [StudyRun(store, chunks, chunks - pending, seconds)
                   for store, (chunks, pending) in zip(stores, planned, strict=True)]
        if finish is not None:
            finish(records)
    return records
