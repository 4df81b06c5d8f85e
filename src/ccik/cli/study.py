"""``ccik study``: the paper's statistical study, stored, resumable, local or on Dask."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import tyro
from rich.console import Console

from ccik._console import wide_console
from ccik.errors import InvalidOptionError, StudyError
from ccik.robot import Robot
from ccik.study.executors import DaskExecutor, LocalExecutor
from ccik.study.protocol import PRESETS, Protocol
from ccik.study.runner import DEFAULT_CHUNK_TRIALS, StudyRun, run_study
from ccik.study.summary import summarize_store
from ccik.study.tables import print_summary

SUMMARY_FILE = "summary.csv"



def _optional(metavar: str) -> Any:
    """An option whose None default the help text explains (no "{None}|", no "(default:
    None)")."""
    return tyro.conf.arg(metavar=metavar, help_behavior_hint="")


_Int = Annotated[int | None, _optional("INT")]
_Float = Annotated[float | None, _optional("FLOAT")]
_Ints = Annotated[tuple[int, ...] | None, _optional("INT [INT ...]")]
_Strs = Annotated[tuple[str, ...] | None, _optional("NAME [NAME ...]")]
_Floats = Annotated[tuple[float, ...] | None, _optional("FLOAT [FLOAT ...]")]
_File = Annotated[Path | None, _optional("FILE")]
_Dir = Annotated[Path | None, _optional("DIR")]
_Address = Annotated[str | None, _optional("ADDRESS")]
_Range = Annotated[tuple[float, float] | None, _optional("LOW HIGH")]
_Task = Annotated[Literal["pose", "position", "pointing"] | None,
                  _optional("{pose,position,pointing}")]

@dataclass(frozen=True)
class StudyCommand:
    """Run the paper's study (a preset, with overrides) into a results directory.

    A rerun with the same options resumes: finished chunks are kept, missing
    or corrupt ones recomputed. The summary (success rates with 95% Wilson
    intervals) is printed and saved as summary.csv in the results directory.
    """

    preset: Literal["quick", "paper"] = "quick"
    """quick: 1 group x 1,000 trials per n; paper: 15 x 10,000 (3.6 million solves with
    the four methods)."""
    groups: _Int = None
    """Groups per n (overrides the preset)."""
    trials: _Int = None
    """Trials per group (overrides the preset)."""
    segments: _Ints = None
    """Numbers of segments, e.g. --segments 2 3 4."""
    methods: _Strs = None
    """IK methods, e.g. --methods jacobian vvl."""
    length: _Floats = None
    """Segment lengths in any unit: one for every segment (e.g. --length 0.04) or one per
    segment (--length 0.3 0.25 0.2; the n-segment robot takes the first n). Default 1."""
    robot: _File = None
    """A robot file (TOML, see ccik.robot_file): study that robot, its n segments, targets
    drawn within its limits (replaces --length and --segments)."""
    beta: _Float = None
    """Step factor of the paper's methods (default 0.5)."""
    task: _Task = None
    """What the tip must reach (default pose): position (the targets' points, rotation
    free) or pointing (their points and z axes); the targets are drawn as for pose."""
    theta_range: _Range = None
    """Range of the target bending angles [rad], e.g. --theta-range 0 3.14159."""
    seed: _Int = None
    """Root seed of the random targets."""
    out: _Dir = None
    """Results directory (default results/<preset>)."""
    chunk_size: int = DEFAULT_CHUNK_TRIALS
    """Trials per chunk (one Parquet file; the unit of work)."""
    dask: _Address = None
    """Address of a running Dask scheduler to send the chunks to (e.g. tcp://host:8786)."""
    workers: _Int = None
    """Start a local Dask cluster with this many worker processes."""
    threads: _Int = None
    """Threads of the local kernel (default: numba's)."""
    report: bool = True
    """Write report.md and the figures after the run."""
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
        options = {k: v for k, v in (("beta", self.beta), ("task", self.task))
                   if v is not None}
        if options:
            changes["options"] = preset.options.replace(**options)
        if self.robot is not None:
            if self.length is not None:
                raise InvalidOptionError("give either --robot FILE or --length, not both")
            robot = Robot.from_file(self.robot)
            changes["robot_description"] = robot.to_dict()
            changes.setdefault("segments", (robot.n_segments,))
            if robot.extensible.any() and self.methods is None:
                changes["methods"] = tuple(m for m in preset.methods if m != "vvl")
        return preset.replace(**changes)


def executor_from(dask: str | None, workers: int | None,
                  threads: int | None) -> LocalExecutor | DaskExecutor:
    """The executor of --dask ADDRESS, --workers K or (neither) the local kernel."""
    if dask is not None and workers is not None:
        raise InvalidOptionError("give either --dask ADDRESS or --workers K, not both")
    if workers is not None and workers < 1:
        raise InvalidOptionError(f"--workers must be >= 1; got {workers}")
    if dask is not None:
        return DaskExecutor(address=dask)
    if workers is not None:
        return DaskExecutor(workers=workers)
    return LocalExecutor(threads=threads)


def run(cmd: StudyCommand, console: Console) -> Path:
    """Run the study of ``cmd``; returns the results directory."""
    protocol = cmd.protocol()
    if cmd.chunk_size < 1:
        raise InvalidOptionError(f"--chunk-size must be >= 1; got {cmd.chunk_size}")
    executor = executor_from(cmd.dask, cmd.workers, cmd.threads)
    out = cmd.out or Path("results") / (cmd.preset if cmd.robot is None
                                        else f"{cmd.preset}-{cmd.robot.stem}")
    console.print(f"ccik study: {protocol.solves:,} solves ({protocol.groups} x "
                  f"{protocol.trials:,} trials x {len(protocol.segments)} n x "
                  f"{len(protocol.methods)} methods) into {out}", markup=False, highlight=False)
    run_study(protocol, out, executor, cmd.chunk_size, show_progress=cmd.progress,
              finish=lambda result: _finish(cmd, protocol, out, result, console))
    return out


def _finish(cmd: StudyCommand, protocol: Protocol, out: Path, result: StudyRun,
            console: Console) -> None:
    """Print and save the summary, write the report (the directory still locked)."""
    console.print(f"{result.chunks - result.skipped} chunk(s) solved, {result.skipped} already "
                  f"done, in {result.seconds:.1f} s", markup=False, highlight=False)
    summary = summarize_store(result.store)
    try:
        summary.to_csv(out / SUMMARY_FILE, index=False)
    except OSError as exc:
        raise StudyError(f"cannot write {out / SUMMARY_FILE} ({exc.strerror or exc})") from exc
    print_summary(console, summary, protocol)
    console.print(f"results: {out}/chunks/*.parquet (schema in the README), protocol: "
                  f"{out}/protocol.json, summary: {out / SUMMARY_FILE}",
                  markup=False, highlight=False)
    if cmd.report:
        from ccik.report.writer import write_report

        with Console(stderr=True).status("writing the report and its figures..."):
            path = write_report(out)
        console.print(f"report: {path} (figures beside it)", markup=False, highlight=False)


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and run the study."""
    cmd = tyro.cli(StudyCommand, args=list(argv), prog=prog)
    console = wide_console(150)
    run(dataclasses.replace(cmd), console)
    return 0
