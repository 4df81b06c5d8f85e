"""Children with deadlines: each fault case runs in a child process of the campaign.

The campaign imports ccik (and its command-line modules) once; a case is then a
``fork`` of that process (no 5-second import per case) or, with ``exec_argv``, a fresh
program. Every child gets its own process group, stdin from ``/dev/null``, pipes for
stdout and stderr and an address-space cap (a runaway allocation becomes a
``MemoryError`` instead of starving the machine). The parent waits for events (a child's
exit through its pidfd, output on its pipes) with ``select``; it never sleeps. A child
that has not finished by its deadline is killed with its whole process group and
reported as hung; a child whose stdout shows ``watch`` (a server saying it serves) is
stopped the same way and reported as ``watched``.

The parent must not run numba's parallel kernels before forking: GNU OpenMP cannot
survive a fork (:func:`check_fork_safe` says so at once if it was).
"""

from __future__ import annotations

import contextlib
import os
import resource
import select
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

MEMORY_CAP = 8 << 30
"""Address-space limit of every child [bytes]."""
OUTPUT_CAP = 1 << 20
"""Bytes kept of each of a child's streams (the rest is dropped, said in the text)."""


@dataclass
class Job:
    """One child: ``run`` (called in a fork, returns the exit status) or ``exec_argv``."""

    key: str
    run: Callable[[], int] | None = None
    exec_argv: list[str] | None = None
    timeout: float = 120.0
    """Seconds until the child counts as hung (with ``progress``: since its last line)."""
    cwd: Path | None = None
    env: dict[str, str] = field(default_factory=dict)
    watch: str | None = None
    """Stop the child once its stdout holds this text."""
    progress: bool = False
    """The deadline restarts at every line the child prints on stdout."""
    poll: Callable[[], bool] | None = None
    """Looked at every ``POLL_SECONDS`` while the child runs; True stops it like
    ``watch`` (for events only the file system shows, such as a chunk file appearing)."""


@dataclass
class Finished:
    """What a child did."""

    key: str
    status: int
    """Exit status (negative: killed by that signal)."""
    stdout: str
    stderr: str
    hung: bool
    watched: bool
    seconds: float


@dataclass
class _Running:
    job: Job
    pid: int
    pidfd: int
    out_fd: int
    err_fd: int
    started: float
    deadline: float
    out: bytearray = field(default_factory=bytearray)
    err: bytearray = field(default_factory=bytearray)
    hung: bool = False
    watched: bool = False
    exited: bool = False
    cpu: float = 0.0
    """CPU seconds at the last look."""
    idle: bool = False
    """Used (almost) no CPU since the last look: blocked, so it leaves its core free."""


def _child(job: Job, out_w: int, err_w: int) -> None:
    """In the fork: wire the streams, cap the memory, run the job, never return."""
    code = 1
    try:
        os.setpgrp()
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        os.dup2(out_w, 1)
        os.dup2(err_w, 2)
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
        signal.signal(signal.SIGINT, signal.default_int_handler)
        os.environ.update(job.env)
        if job.cwd is not None:
            os.chdir(job.cwd)
        if job.exec_argv is not None:
            os.execvpe(job.exec_argv[0], job.exec_argv, os.environ)
        assert job.run is not None
        code = job.run()
    except BaseException:  # the job's own faults are its output, not the campaign's
        traceback.print_exc()
        code = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def _start(job: Job) -> _Running:
    sys.stdout.flush()
    sys.stderr.flush()
    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(out_r)
        os.close(err_r)
        _child(job, out_w, err_w)
    os.close(out_w)
    os.close(err_w)
    os.set_blocking(out_r, False)
    os.set_blocking(err_r, False)
    now = time.monotonic()
    return _Running(job, pid, os.pidfd_open(pid), out_r, err_r, now, now + job.timeout)


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def _keep(buf: bytearray, data: bytes) -> None:
    buf += data
    if len(buf) > OUTPUT_CAP:
        half = OUTPUT_CAP // 2
        buf[half:-half] = b"\n[... output cut by the campaign ...]\n"


def _read(run: _Running, fd: int) -> bool:
    """Read what ``fd`` holds; False at end of file."""
    try:
        data = os.read(fd, 65536)
    except BlockingIOError:
        return True
    if not data:
        return False
    if fd == run.out_fd:
        _keep(run.out, data)
        if run.job.progress and b"\n" in data:
            run.deadline = time.monotonic() + run.job.timeout
        if run.job.watch is not None and not run.watched \
                and run.job.watch.encode() in run.out:
            run.watched = True
            _kill_group(run.pid)
    else:
        _keep(run.err, data)
    return True


DRAIN_SECONDS = 60.0
"""After a child's exit, how long its pipes may stay open (a process that left its
group could hold them)."""


def _finish(run: _Running) -> Finished:
    _, status = os.waitpid(run.pid, 0)
    _kill_group(run.pid)  # what it left running (servers, workers)
    until = time.monotonic() + DRAIN_SECONDS
    open_fds = [fd for fd in (run.out_fd, run.err_fd) if fd >= 0]
    while open_fds:
        ready, _, _ = select.select(open_fds, [], [], max(0.0, until - time.monotonic()))
        if not ready:
            break
        for fd in ready:
            if not _read(run, fd):
                open_fds.remove(fd)
    for fd in (run.out_fd, run.err_fd):
        if fd >= 0:
            os.close(fd)
    os.close(run.pidfd)
    return Finished(run.job.key, os.waitstatus_to_exitcode(status),
                    run.out.decode("utf-8", "replace"), run.err.decode("utf-8", "replace"),
                    run.hung, run.watched, time.monotonic() - run.started)


POLL_SECONDS = 0.01
"""Period of the :attr:`Job.poll` checks."""
LOOK_SECONDS = 2.0
"""How often the CPU use of running children is looked at (for scheduling only)."""
_TICK = os.sysconf("SC_CLK_TCK")


def _cpu_seconds(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / _TICK  # utime, stime


def _look(running: list[_Running], last: float) -> float:
    """Mark the children that used under 5% of a core since ``last`` as idle."""
    now = time.monotonic()
    if now - last < LOOK_SECONDS:
        return last
    for run in running:
        cpu = _cpu_seconds(run.pid)
        run.idle = now - run.started > LOOK_SECONDS and cpu - run.cpu < 0.05 * (now - last)
        run.cpu = cpu
    return now


def run_jobs(jobs: Iterable[Job], parallel: int,
             done: Callable[[Job, Finished], Iterable[Job] | None] | None = None) -> None:
    """Run ``jobs``, ``parallel`` at a time (children blocked without using CPU, such as
    one hung on a FIFO, leave their slot to another, up to 4 x ``parallel`` children);
    ``done(job, finished)`` is called for each and may return more jobs to run."""
    pending = list(jobs)[::-1]
    running: list[_Running] = []
    looked = time.monotonic()
    while pending or running:
        while pending and sum(not r.idle for r in running) < parallel \
                and len(running) < 4 * parallel:
            running.append(_start(pending.pop()))
        fds: dict[int, _Running] = {}
        for run in running:
            fds[run.pidfd] = run
            for fd in (run.out_fd, run.err_fd):
                if fd >= 0:
                    fds[fd] = run
        wait = max(0.0, min(r.deadline for r in running) - time.monotonic())
        if pending:
            wait = min(wait, LOOK_SECONDS)
        if any(r.job.poll is not None and not r.watched for r in running):
            wait = min(wait, POLL_SECONDS)
        ready, _, _ = select.select(list(fds), [], [], wait)
        for fd in ready:
            run = fds[fd]
            if fd == run.pidfd:
                run.exited = True
            elif not _read(run, fd):  # end of file: leave it to _finish
                if fd == run.out_fd:
                    run.out_fd = _closed(fd)
                else:
                    run.err_fd = _closed(fd)
        now = time.monotonic()
        for run in running:
            if run.job.poll is not None and not run.watched and not run.exited \
                    and run.job.poll():
                run.watched = True
                _kill_group(run.pid)
            if not run.exited and now >= run.deadline:
                run.hung = True
                _kill_group(run.pid)
        still = []
        for run in running:
            if not run.exited:
                still.append(run)
                continue
            finished = _finish(run)
            more = done(run.job, finished) if done is not None else None
            pending.extend(reversed(list(more or ())))
        running = still
        looked = _look(running, looked)


def _closed(fd: int) -> int:
    os.close(fd)
    return -1


def check_fork_safe() -> None:
    """Fail at once if this process can no longer fork children that run numba's
    parallel kernels (it ran one itself: GNU OpenMP does not survive a fork)."""
    results: list[Finished] = []

    def probe() -> int:
        import numpy as np

        import ccik

        robot = ccik.Robot([1.0, 1.0])
        T = robot.fk(np.full((4, 2), 0.5), np.zeros((4, 2)))
        print(ccik.solve_batch(robot, T).success_rate)
        return 0

    run_jobs([Job("fork-probe", probe, timeout=600)], 1,
             lambda job, f: results.append(f))
    f = results[0]
    if f.status != 0 or "Terminating" in f.stderr:
        raise SystemExit(f"fault campaign: a forked child cannot run ccik's parallel "
                         f"kernels (status {f.status}): {f.stderr.strip()[-400:]}")
