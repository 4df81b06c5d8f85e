"""Where chunks are solved: in this process, or on a Dask cluster (the extra ``dask``;
the local executor never imports it).

Both take tasks ``(protocol, chunk)`` (of one study, or of every point of a sweep) and
yield ``(task index, table)`` as chunks finish; the caller stores them. A chunk's rows
depend only on its protocol and key, so every executor produces the same data.
"""

from __future__ import annotations

import contextlib
import uuid
from collections.abc import Iterator, Sequence
from types import TracebackType
from typing import TYPE_CHECKING, Any

from ccik._extras import require
from ccik.errors import ClusterConnectionError
from ccik.study.chunks import ChunkKey
from ccik.study.protocol import Protocol

if TYPE_CHECKING:  # the chunks' tables: imported when a chunk is solved (extra study)
    import pyarrow as pa

Task = tuple[Protocol, ChunkKey]
"""One chunk to solve and the protocol it belongs to."""


class LocalExecutor:
    """Solve chunks one after the other with the in-process parallel kernel."""

    description = "local"

    def __init__(self, threads: int | None = None) -> None:
        from ccik._validation import int_option

        self.threads = None if threads is None else int_option(threads, "threads", low=1)

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def map(self, tasks: Sequence[Task]) -> Iterator[tuple[int, pa.Table]]:
        from ccik.study.compute import solve_chunk

        for i, (protocol, key) in enumerate(tasks):
            yield i, solve_chunk(protocol, key, self.threads)


class DaskExecutor:
    """Send chunks to a Dask cluster: a running scheduler, or a local one of K workers.

    Each worker process solves one chunk at a time on one thread. The
    workers must be able to import the same ccik; results come back to this
    process, which stores them (the workers need no access to the results
    directory). Without Dask installed it raises :class:`~ccik.errors.MissingExtraError`
    naming the extra ``dask``.
    """

    def __init__(self, address: str | None = None, workers: int | None = None,
                 connect_timeout: float = 5.0) -> None:
        if (address is None) == (workers is None):
            raise ValueError("give exactly one of address and workers")
        require("distributed", "dask", "the Dask executor (--dask ADDRESS, --workers K)")
        self.address = address
        self.workers = workers
        self.connect_timeout = connect_timeout
        self._client: Any = None
        self._cluster: Any = None

    @property
    def description(self) -> str:
        return f"Dask scheduler {self.address}" if self.address else \
            f"local Dask cluster of {self.workers} workers"

    def __enter__(self) -> DaskExecutor:
        from distributed import Client, LocalCluster

        if self.address is not None:
            try:
                self._client = Client(self.address, timeout=f"{self.connect_timeout}s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ClusterConnectionError(
                    f"could not reach a Dask scheduler at {self.address!r} within "
                    f"{self.connect_timeout:g} s ({type(exc).__name__}: {exc}); nothing was "
                    "run. Check the address (e.g. tcp://host:8786) or use --workers K for a "
                    "local cluster.") from exc
        else:
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                         processes=True, dashboard_address=None)
            self._client = Client(self._cluster)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        with contextlib.suppress(Exception):
            if self._client is not None:
                self._client.close()
        with contextlib.suppress(Exception):
            if self._cluster is not None:
                self._cluster.close()

    def map(self, tasks: Sequence[Task]) -> Iterator[tuple[int, pa.Table]]:
        from distributed import as_completed

        from ccik.study.compute import solve_chunk

        run = uuid.uuid4().hex[:8]  # task keys unique on a shared scheduler
        futures = {self._client.submit(solve_chunk, protocol, key, 1, pure=False,
                                       key=f"ccik-{run}-{i}-{key.name}"): i
                   for i, (protocol, key) in enumerate(tasks)}
        for future in as_completed(futures):
            yield futures[future], future.result()
