"""``ccik study``: the paper's statistical study, stored, resumable, local or on Dask."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import tyro
from rich.console import Console

from ccik._console import wide_console
from ccik.cli.arguments import (
    Address,
    ChunkTrials,
    Dir,
    File,
    Float,
    Floats,
    Int,
    Ints,
    Range,
    Strs,
    TaskName,
    executor_from,
)
from ccik.errors import InvalidOptionError
from ccik.robot import Robot
from ccik.solvers.methods import get_method
from ccik.study.protocol import PRESETS, Protocol
from ccik.study.runner import DEFAULT_CHUNK_TRIALS, StudyRun, run_study
from ccik.study.storage import write_text_file
from ccik.study.summary import summarize_store
from ccik.study.tables import print_summary

if TYPE_CHECKING:
    from ccik.experiments.report_runs import Experiment

SUMMARY_FILE = "summary.csv"


@dataclass(frozen=True)
class StudyCommand:
    """Run the paper's study (a preset, with overrides) into a results directory.

    A rerun with the same options (or --resume DIR) resumes: finished chunks are
    kept, missing or corrupt ones recomputed. The summary (success rates with 95%
    Wilson intervals) is printed and saved as summary.csv in the results directory;
    then the report's experiments are computed once (stored in DIR/experiments/,
    reused while intact) and report.md is written from the stored files.
    """

    preset: Literal["quick", "paper"] = "quick"
    """quick: 1 group x 1,000 trials per n; paper: 15 x 10,000 (3.6 million solves with
    the four methods)."""
    groups: Int = None
    """Groups per n (overrides the preset)."""
    trials: Int = None
    """Trials per group (overrides the preset)."""
    segments: Ints = None
    """Numbers of segments, e.g. --segments 2 3 4."""
    methods: Strs = None
    """IK methods, e.g. --methods jacobian vvl."""
    length: Floats = None
    """Segment lengths in any unit: one for every segment (e.g. --length 0.04) or one per
    segment (--length 0.3 0.25 0.2; the n-segment robot takes the first n). Default 1."""
    robot: File = None
    """A robot file (TOML, see ccik.robot_file): study that robot, its n segments, targets
    drawn within its limits (replaces --length and --segments)."""
    beta: Float = None
    """Step factor of the paper's methods (default 0.5)."""
    task: TaskName = None
    """What the tip must reach (default pose): position (the targets' points, rotation
    free) or pointing (their points and z axes); the targets are drawn as for pose."""
    theta_range: Range = None
    """Range of the target bending angles [rad], e.g. --theta-range 0 3.14159."""
    seed: Int = None
    """Root seed of the random targets."""
    scene: File = None
    """A scene file (TOML, [[obstacles]]; see ccik.scene_file): targets are drawn from
    configurations clear of it, lm solves with it, the other methods without, and only
    answers that keep --margin from it count as successes (the body's radius is the
    robot's: give a robot file with a radius)."""
    margin: Float = None
    """Clearance every answer must keep from the scene (default 0) [robot's unit]."""
    out: Dir = None
    """Results directory (default results/<preset>)."""
    resume: Dir = None
    """Continue the study stored in this results directory with its protocol and chunk
    size (read from its protocol.json; give no other protocol option): solve what is
    missing, compute missing experiments, write the report."""
    chunk_trials: ChunkTrials = DEFAULT_CHUNK_TRIALS
    """Trials per chunk (one Parquet file; the unit of work)."""
    dask: Address = None
    """Address of a running Dask scheduler to send the chunks to (e.g. tcp://host:8786)."""
    workers: Int = None
    """Start a local Dask cluster with this many worker processes."""
    threads: Int = None
    """Threads of the local kernel (default: every core, NUMBA_NUM_THREADS)."""
    report: bool = True
    """Compute the report's experiments (kept in DIR/experiments/) and write report.md
    and the figures after the run."""
    progress: bool = True
    """Show the progress bar."""

    def protocol(self) -> Protocol:
        """The preset with the overrides applied (validated)."""
        preset = PRESETS[self.preset]
        changes: dict[str, Any] = {
            k: v for k, v in (("groups", self.groups), ("trials", self.trials),
                                     ("segments", self.segments), ("methods", self.methods),
                                     ("segment_lengths", self.length),
                                     ("theta_range", self.theta_range),
                                     ("seed", self.seed)) if v is not None}
        options = {k: v for k, v in (("beta", self.beta), ("task", self.task),
                                     ("margin", self.margin)) if v is not None}
        if self.margin is not None and self.scene is None:
            raise InvalidOptionError("--margin is the clearance from a scene; give --scene too")
        if self.scene is not None:
            from ccik.scene import Scene

            changes["scene_description"] = Scene.from_file(self.scene).to_dict()
        if options:
            changes["options"] = preset.options.replace(**options)
        if self.robot is not None:
            if self.length is not None:
                raise InvalidOptionError("give either --robot FILE or --length, not both")
            robot = Robot.from_file(self.robot)
            changes["robot_description"] = robot.to_dict()
            changes.setdefault("segments", (robot.n_segments,))
            if self.methods is None:  # the preset's methods that can solve the robot
                changes["methods"] = tuple(m for m in preset.methods
                                           if get_method(m).supports(robot))
        return preset.replace(**changes)


_PROTOCOL_OPTIONS = ("groups", "trials", "segments", "methods", "length", "robot", "beta",
                     "task", "theta_range", "seed", "scene", "margin")
"""The options that change the protocol (refused with --resume, which reads it)."""


def _resumed(cmd: StudyCommand) -> tuple[Protocol, Path, int]:
    """The protocol, directory and chunk size of ``--resume DIR``."""
    from ccik.study.storage import open_existing

    assert cmd.resume is not None
    given = [f"--{name.replace('_', '-')}" for name in _PROTOCOL_OPTIONS
             if getattr(cmd, name) is not None]
    if given:
        raise InvalidOptionError(f"--resume reads the protocol from {cmd.resume}; leave out "
                                 f"{', '.join(given)}")
    if cmd.out is not None and cmd.out != cmd.resume:
        raise InvalidOptionError(f"--resume {cmd.resume} writes into that directory; leave "
                                 f"out --out {cmd.out}")
    store = open_existing(cmd.resume)
    if cmd.chunk_trials not in (DEFAULT_CHUNK_TRIALS, store.chunk_trials):
        raise InvalidOptionError(f"{cmd.resume} was written with --chunk-trials "
                                 f"{store.chunk_trials}; leave out --chunk-trials "
                                 f"{cmd.chunk_trials}")
    return store.protocol, cmd.resume, store.chunk_trials


def run(cmd: StudyCommand, console: Console) -> Path:
    """Run the study of ``cmd``; returns the results directory."""
    if cmd.resume is not None:
        protocol, out, chunk_trials = _resumed(cmd)
    else:
        protocol, chunk_trials = cmd.protocol(), cmd.chunk_trials
        stems = [p.stem for p in (cmd.robot, cmd.scene) if p is not None]
        out = cmd.out or Path("results") / "-".join([cmd.preset, *stems])
    if chunk_trials < 1:
        raise InvalidOptionError(f"--chunk-trials must be >= 1; got {chunk_trials}")
    executor = executor_from(cmd.dask, cmd.workers, cmd.threads)
    for name in (SUMMARY_FILE, "report.md"):  # refused now, not after the run
        if (out / name).exists() and not (out / name).is_file():
            raise InvalidOptionError(f"{out / name} is not a regular file (a directory, "
                                     f"device, FIFO or socket); move it away")
    console.print(f"ccik study: {protocol.solves:,} solves ({protocol.groups} x "
                  f"{protocol.trials:,} trials x {len(protocol.segments)} n x "
                  f"{len(protocol.methods)} methods) into {out}", markup=False, highlight=False)
    run_study(protocol, out, executor, chunk_trials, show_progress=cmd.progress,
              finish=lambda result: _finish(cmd, protocol, out, result, console))
    return out


def _finish(cmd: StudyCommand, protocol: Protocol, out: Path, result: StudyRun,
            console: Console) -> None:
    """Print and save the summary, write the report (the directory still locked)."""
    console.print(f"{result.chunks - result.skipped} chunk(s) solved, {result.skipped} already "
                  f"done, in {result.seconds:.1f} s", markup=False, highlight=False)
    summary = summarize_store(result.store)
    write_text_file(out / SUMMARY_FILE, summary.to_csv(index=False))
    print_summary(console, summary, protocol)
    console.print(f"results: {out}/chunks/*.parquet (schema in the README), protocol: "
                  f"{out}/protocol.json, summary: {out / SUMMARY_FILE}",
                  markup=False, highlight=False)
    if cmd.report:
        from ccik.report.writer import write_report

        compute_experiments(out, console)
        with Console(stderr=True).status("writing the report and its figures..."):
            path = write_report(out)
        console.print(f"report: {path} (figures beside it)", markup=False, highlight=False)


def compute_experiments(root: Path, console: Console) -> None:
    """Compute the report's experiments of the complete study in ``root`` that are not
    stored intact (the others are reused), saying which."""
    from ccik.experiments.stored import store_experiments as compute_missing
    from ccik.study.data import StudyData

    data = StudyData(root)
    if data.missing:  # not reached after a run; said by the report
        return
    status = Console(stderr=True).status("computing the report's experiments...")

    def computing(experiment: Experiment) -> None:
        status.update(f"computing the report's experiment {experiment.name}...")

    with status:
        done = compute_missing(data, computing)
    if done:
        console.print(f"experiments: {', '.join(done)} computed into {root}/experiments/",
                      markup=False, highlight=False)


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and run the study."""
    cmd = tyro.cli(StudyCommand, args=list(argv), prog=prog)
    console = wide_console(150)
    run(dataclasses.replace(cmd), console)
    return 0
