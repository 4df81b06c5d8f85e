"""ccik's thread pool: a batch runs one serial ``nogil`` kernel over chunks of its items.

Every batch kernel (:mod:`ccik._kernels.drivers`) is compiled once, serial and
``nogil=True``, and takes the items ``range(start, stop, step)`` it is to process. A
batch of fewer items than its kernel's threshold runs on the calling thread in one
call and never touches the pool (one target, one configuration: a control loop's
calls, where waking threads would cost more than the work and, on a busy machine,
milliseconds of latency). A larger batch is dealt to chunks which the calling thread
and up to ``threads - 1`` workers of one :class:`~concurrent.futures.ThreadPoolExecutor`
take from a shared counter, so the load balances when items cost different amounts
(iteration counts differ between targets). Each item is computed by the same code
with its own scratch whatever the chunking, so results are bitwise independent of the
batch size, an item's position and the thread count.

The pool is created on first use (:func:`pool_starts` counts how often: once per
process at most; :func:`pool_tasks` counts the tasks handed to it) with one worker
fewer than :func:`max_threads`, the limit of ``threads=`` (the calling thread works
too): numba's ``NUMBA_NUM_THREADS``, the machine's cores unless set.
"""

from __future__ import annotations

import itertools
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numba

from ccik._jit import compiling

CHUNKS_PER_THREAD = 16
"""Round-robin chunks per thread of a batch whose items cost different amounts."""
MIN_CHUNK = 16
"""Fewest items per round-robin chunk (each chunk is one call from Python, a few
microseconds): a small batch has fewer chunks, at least one per thread."""

_pool: ThreadPoolExecutor | None = None
_lock = threading.Lock()
_starts = 0
_tasks = 0


def max_threads() -> int:
    """The most threads a batch uses: numba's ``NUMBA_NUM_THREADS`` (default: cores)."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def pool_starts() -> int:
    """How many times this process created the pool (0 until a batch needed it, then 1)."""
    return _starts


def pool_tasks() -> int:
    """How many tasks this process handed to the pool so far (a batch on the calling
    thread hands none)."""
    return _tasks


def _forget_pool() -> None:
    """In a forked child: the parent's workers are gone; a new pool on next use."""
    global _pool, _lock
    _pool = None
    _lock = threading.Lock()


if hasattr(os, "register_at_fork"):  # pragma: no branch - POSIX
    os.register_at_fork(after_in_child=_forget_pool)


def _the_pool() -> ThreadPoolExecutor:
    global _pool, _starts
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=max(1, max_threads() - 1),
                                       thread_name_prefix="ccik")
            _starts += 1
        return _pool


SERIAL_BELOW = 2048
"""Batches of cheap items (FK, Jacobians, SE(3) maps: about a microsecond each) smaller
than this run on the calling thread."""
SOLVES_SERIAL_BELOW = 4
"""Batches of fewer targets than this are solved on the calling thread."""


def run_batch(kernel: Callable[..., Any], args: tuple[Any, ...], n_items: int,
              threads: int | None, what: str, serial_below: int = SERIAL_BELOW,
              round_robin: bool = False) -> None:
    """Run ``kernel(*args, start, stop, step)`` over ``range(n_items)``.

    A numba dispatcher's first call in the process compiles it (or loads it from the
    disk cache) on the calling thread, over no items, and says so when it compiles
    ``what`` (:func:`ccik._jit.compiling`); a Python function ``kernel`` compiles what
    it calls itself.

    Below ``serial_below`` items, or with one thread, one call on the calling thread.
    Otherwise on at most ``threads`` threads (None: :func:`max_threads`; more is capped
    there): contiguous chunks of about equal size, or with ``round_robin`` items dealt
    to :data:`CHUNKS_PER_THREAD` chunks per thread of at least :data:`MIN_CHUNK` items
(chunk k takes items k, k + c, ...),
    which the threads take from a shared counter.
    """
    overloads = getattr(kernel, "overloads", None)
    if overloads is not None and not overloads:  # a dispatcher not compiled yet
        with compiling(kernel, what):
            kernel(*args, 0, 0, 1)
    use = max_threads() if threads is None else min(threads, max_threads())
    if n_items <= 0:
        return
    if n_items < serial_below or use <= 1:
        kernel(*args, 0, n_items, 1)
        return
    if round_robin:
        n_chunks = min(n_items, use * CHUNKS_PER_THREAD, max(use, n_items // MIN_CHUNK))
        chunks = [(k, n_items, n_chunks) for k in range(n_chunks)]
    else:
        n_chunks = min(n_items, use)
        size, extra = divmod(n_items, n_chunks)
        bounds = [k * size + min(k, extra) for k in range(n_chunks + 1)]
        chunks = [(bounds[k], bounds[k + 1], 1) for k in range(n_chunks)]
    counter = itertools.count()  # next() is atomic under the GIL

    def work() -> None:
        while True:
            k = next(counter)
            if k >= len(chunks):
                return
            kernel(*args, *chunks[k])

    global _tasks
    pool = _the_pool()
    helpers: list[Future[None]] = [pool.submit(work)
                                   for _ in range(min(use, len(chunks)) - 1)]
    _tasks += len(helpers)
    try:
        work()
    finally:
        for future in helpers:
            future.result()
