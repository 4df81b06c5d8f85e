"""Option types and the executor choice shared by the commands that run studies."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Annotated, Any

import tyro

from ccik.errors import InvalidOptionError
from ccik.solvers.options import TASK_NAMES, Task
from ccik.study.executors import DaskExecutor, LocalExecutor


def optional(metavar: str) -> Any:
    """An option whose None default the help text explains (no "{None}|", no "(default:
    None)")."""
    return tyro.conf.arg(metavar=metavar, help_behavior_hint="")


Int = Annotated[int | None, optional("INT")]
Float = Annotated[float | None, optional("FLOAT")]
Ints = Annotated[tuple[int, ...] | None, optional("INT [INT ...]")]
Strs = Annotated[tuple[str, ...] | None, optional("NAME [NAME ...]")]
Floats = Annotated[tuple[float, ...] | None, optional("FLOAT [FLOAT ...]")]
File = Annotated[Path | None, optional("FILE")]
Dir = Annotated[Path | None, optional("DIR")]
Address = Annotated[str | None, optional("ADDRESS")]
Range = Annotated[tuple[float, float] | None, optional("LOW HIGH")]
ChunkTrials = Annotated[int, tyro.conf.arg(aliases=("--chunk-size",))]
"""Trials per chunk (``--chunk-trials``, the stores' ``chunk_trials``; ``--chunk-size`` is
its older name)."""
TaskName = Annotated[Task | None, optional("{" + ",".join(TASK_NAMES) + "}")]


MAX_WORKERS = 1024
"""Most local Dask worker processes (``--workers``): each is a Python process."""


def executor_from(dask: str | None, workers: int | None,
                  threads: int | None) -> LocalExecutor | DaskExecutor:
    """The executor of --dask ADDRESS, --workers K or (neither) the local kernel."""
    if dask is not None and workers is not None:
        raise InvalidOptionError("give either --dask ADDRESS or --workers K, not both")
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise InvalidOptionError(f"--workers must be in 1..{MAX_WORKERS} (local worker "
                                 f"processes); got {workers}")
    if dask is not None:
        return DaskExecutor(address=dask)
    if workers is not None:
        return DaskExecutor(workers=workers)
    return LocalExecutor(threads=threads)


def writable_output(path: Path, option: str) -> None:
    """Refuse, before any work, an output file that could not be written: its directory
    missing or not writable (a file is created and removed there to find out), the path a
    directory, or something other than a regular file (a FIFO would wait for a reader, a
    device such as /dev/full fail)."""
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidOptionError(f"{option} {path}: the directory {parent} does not exist; "
                                 f"create it first or write elsewhere")
    if path.is_dir():
        raise InvalidOptionError(f"{option} {path} is a directory; give a file name")
    if path.exists() and not path.is_file():
        raise InvalidOptionError(f"{option} {path} is not a regular file (a device, FIFO or "
                                 f"socket); give a file name")
    if not os.access(parent, os.W_OK):
        raise InvalidOptionError(f"{option} {path}: the directory {parent} is not writable")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".ccik-probe-"):
            pass
    except OSError as exc:
        raise InvalidOptionError(f"{option} {path}: cannot write in {parent} "
                                 f"({exc.strerror or exc})") from exc
