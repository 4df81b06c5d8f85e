"""Tell the user when numba compiles one of ccik's kernels, and how long it took.

Kernels are compiled on first use and cached on disk (``cache=True``), so only the very
first call on a machine (or after an upgrade or an edit of a kernel) pays the
compilation; later processes load the cached machine code, silently. A compile says
on stderr what it compiles before it starts and how long it took when it is done::

    ccik: compiling the IK solver (first use, cached afterwards in ...)... 12.3 s
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from typing import Any

import numba

_announced: set[str] = set()


def signature(args: tuple[Any, ...]) -> tuple[Any, ...]:
    """numba's argument types of a call with ``args`` (the key of its compiled overload)."""
    return tuple(numba.typeof(a) for a in args)


def is_cached(dispatcher: Any, args: tuple[Any, ...] | None = None) -> bool:
    """Whether ``dispatcher`` (called with ``args``; None: with any arguments) is compiled
    in this process or has a valid disk cache."""
    sig = None if args is None else signature(args)
    if sig in dispatcher.overloads if sig is not None else dispatcher.overloads:
        return True
    try:
        # numba's index of cached overloads, keyed by (signature, ...); empty when missing
        # or stale.
        index = dispatcher._cache._cache_file._load_index()
    except Exception:  # pragma: no cover - depends on numba internals
        return False
    if sig is None:
        return bool(index)
    try:  # an entry for this machine's code generator (a shared cache may hold others)
        magic = dispatcher.targetctx.codegen().magic_tuple()
    except Exception:  # pragma: no cover - depends on numba internals
        magic = None
    return any(key[0] == sig and (magic is None or key[1] == magic) for key in index)


@contextlib.contextmanager
def compiling(dispatcher: Any, what: str,
              args: tuple[Any, ...] | None = None) -> Iterator[None]:
    """Around the first call of ``dispatcher`` (with ``args``: of its overload for those
    arguments) in this process: when it is not cached on disk, say on stderr that
    ``what`` is being compiled, and then how long it took. Each ``what`` of a
    dispatcher is announced once per process (say what differs between its overloads)."""
    name = getattr(dispatcher, "__qualname__", repr(dispatcher))
    key = f"{getattr(dispatcher, '__module__', '')}.{name}: {what}"
    if key in _announced or is_cached(dispatcher, args):
        _announced.add(key)
        yield
        return
    _announced.add(key)
    try:
        where = f" in {dispatcher._cache._cache_path}"
    except Exception:  # pragma: no cover
        where = ""
    print(f"ccik: compiling {what} (first use, cached afterwards{where})...",
          end="", file=sys.stderr, flush=True)
    start = time.perf_counter()
    try:
        yield
    finally:
        print(f" {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)

