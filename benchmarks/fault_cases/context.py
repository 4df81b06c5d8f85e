"""What every category of the campaign is given."""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from benchmarks.fault_cases.forking import Finished, Job, run_jobs
from benchmarks.fault_cases.outcome import Outcome
from benchmarks.fault_cases.workspace import Workspace

T = TypeVar("T")


@dataclass
class Context:
    ws: Workspace
    parallel: int
    """Children at a time."""
    timeout: float
    """Seconds after which a case counts as hung."""
    quick: bool
    seed: int
    exec_mode: bool
    """Command lines as fresh ``python -m ccik.cli.main`` processes, not forks."""
    base_study: Path
    base_sweep: Path
    match: str | None = None
    """Only the cases whose family holds this text (``--match``)."""

    def sample(self, items: Sequence[T], share: float, keep: Callable[[T], bool]) -> list[T]:
        """All of ``items`` (those whose ``family`` holds ``match``), or with ``--quick``
        a seeded ``share`` of them (those ``keep`` marks always)."""
        if self.match is not None:
            items = [x for x in items if self.match in getattr(x, "family", "")]
        if not self.quick:
            return list(items)
        rng = random.Random(self.seed)
        return [x for x in items if keep(x) or rng.random() < share]

    def run(self, jobs: list[Job],
            finish: Callable[[Job, Finished], list[Outcome]]) -> list[Outcome]:
        """Run ``jobs`` in children; the outcomes ``finish`` makes of them."""
        outcomes: list[Outcome] = []

        def done(job: Job, f: Finished) -> None:
            outcomes.extend(finish(job, f))

        run_jobs(jobs, self.parallel, done)
        return outcomes
