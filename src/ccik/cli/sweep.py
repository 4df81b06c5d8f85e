"""``ccik sweep``: the study over a grid of beta, target range and vvl length ratio."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import tyro
from rich.console import Console

from ccik._console import wide_console
from ccik.cli.arguments import Address, ChunkTrials, Dir, Floats, Int, Ints, executor_from, optional
from ccik.errors import InvalidOptionError
from ccik.study.runner import DEFAULT_CHUNK_TRIALS, StudyRun
from ccik.study.sweep import SWEEP_PRESETS, SweepGrid, SweepStore, run_sweep

_Ranges = Annotated[tuple[float, ...] | None, optional("LOW HIGH [LOW HIGH ...]")]


@dataclass(frozen=True)
class SweepCommand:
    """Run the paper's study at every point of a grid (beta x theta range x vvl length
    ratio), each point a normal, resumable study directory under --out, then write the
    sweep report: the claims at every point, a heat map of vvl's gain and the answer to
    whether some setting makes the paper's claims hold.

    A rerun with the same options resumes every point.
    """

    preset: Literal["quick", "full"] = "quick"
    """quick: 300 targets per (point, n), a few minutes on 2 cores, low power; full:
    2 x 2,000 per (point, n), 2.6 million solves, 26 minutes on 2 cores, >= 89% power for
    a 5-point difference."""
    betas: Floats = None
    """Step factors (default 0.1 0.2 0.3 0.5 0.7 1)."""
    theta_ranges: _Ranges = None
    """Target bending-angle ranges [rad] as pairs (default 0 1.5707963267948966 0
    3.141592653589793)."""
    ratios: Floats = None
    """vvl's initial length ratios (default 0.25 0.3333333333333333 0.5)."""
    segments: Ints = None
    """Numbers of segments (default 2 3 4 5 6 7)."""
    groups: Int = None
    """Groups per (point, n) (overrides the preset)."""
    trials: Int = None
    """Trials per group (overrides the preset)."""
    max_iter: Int = None
    """Largest iteration limit (default 500; the limits above it are dropped)."""
    seed: Int = None
    """Root seed of the random targets."""
    out: Dir = None
    """Sweep directory (default results/sweep-<preset>)."""
    chunk_trials: ChunkTrials = DEFAULT_CHUNK_TRIALS
    """Trials per chunk (one Parquet file; the unit of work)."""
    dask: Address = None
    """Address of a running Dask scheduler to send the chunks to."""
    workers: Int = None
    """Start a local Dask cluster with this many worker processes."""
    threads: Int = None
    """Threads of the local kernel (default: every core, NUMBA_NUM_THREADS)."""
    report: bool = True
    """Compute each point's validation case (kept in its experiments/) and write
    report.md and the heat map after the run."""
    progress: bool = True
    """Show the progress bar."""

    def grid(self) -> SweepGrid:
        """The preset's grid with the overrides applied (validated)."""
        preset = SWEEP_PRESETS[self.preset]
        base_changes: dict[str, Any] = {
            k: v for k, v in (("segments", self.segments), ("groups", self.groups),
                              ("trials", self.trials), ("seed", self.seed)) if v is not None}
        if self.max_iter is not None:
            limits = tuple(v for v in preset.base.iteration_limits if v < self.max_iter)
            base_changes["iteration_limits"] = (*limits, self.max_iter)
            base_changes["options"] = preset.base.options.replace(max_iter=self.max_iter)
        changes: dict[str, Any] = {"base": preset.base.replace(**base_changes)}
        if self.betas is not None:
            changes["betas"] = self.betas
        if self.ratios is not None:
            changes["length_ratios"] = self.ratios
        if self.theta_ranges is not None:
            if len(self.theta_ranges) % 2:
                raise InvalidOptionError(
                    f"--theta-ranges takes pairs LOW HIGH; got {len(self.theta_ranges)} "
                    f"numbers: {list(self.theta_ranges)}")
            changes["theta_ranges"] = tuple(zip(self.theta_ranges[::2],
                                                self.theta_ranges[1::2], strict=True))
        return dataclasses.replace(preset, **changes)


def run(cmd: SweepCommand, console: Console) -> Path:
    """Run the sweep of ``cmd``; returns its directory."""
    grid = cmd.grid()
    if cmd.chunk_trials < 1:
        raise InvalidOptionError(f"--chunk-trials must be >= 1; got {cmd.chunk_trials}")
    executor = executor_from(cmd.dask, cmd.workers, cmd.threads)
    out = cmd.out or Path("results") / f"sweep-{cmd.preset}"
    base = grid.base
    console.print(f"ccik sweep: {len(grid.points)} grid points x {base.solves:,} solves "
                  f"({base.groups} x {base.trials:,} trials x {len(base.segments)} n x "
                  f"{len(base.methods)} methods) = {grid.solves:,} solves into {out}",
                  markup=False, highlight=False)
    store = SweepStore(out, grid, cmd.chunk_trials)
    run_sweep(store, executor, show_progress=cmd.progress,
              finish=lambda runs: _finish(cmd, store, runs, console))
    return out


def _finish(cmd: SweepCommand, store: SweepStore, runs: list[StudyRun],
            console: Console) -> None:
    solved = sum(r.chunks - r.skipped for r in runs)
    skipped = sum(r.skipped for r in runs)
    console.print(f"{solved} chunk(s) solved, {skipped} already done, in "
                  f"{runs[0].seconds:.1f} s; points: {store.root}/points/",
                  markup=False, highlight=False)
    if cmd.report:
        from ccik.cli.study import compute_experiments
        from ccik.report.sweep import write_sweep_report

        for run in runs:
            compute_experiments(run.store.root, console)
        with Console(stderr=True).status("writing the sweep report..."):
            path = write_sweep_report(store.root)
        console.print(f"report: {path} (heat map beside it)", markup=False, highlight=False)


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and run the sweep."""
    cmd = tyro.cli(SweepCommand, args=list(argv), prog=prog)
    run(cmd, wide_console(150))
    return 0
