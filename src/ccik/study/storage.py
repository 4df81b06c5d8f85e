"""The results directory: ``protocol.json`` plus one Parquet file per chunk.

Layout::

    DIR/protocol.json            the protocol, the chunk size, ccik's version
    DIR/chunks/<chunk>.parquet   rows (trial, method) of one chunk

Writes are atomic (a temporary file in the same directory, fsync, rename),
so a killed run leaves only whole chunk files; a rerun skips the valid ones,
recomputes missing or unreadable ones and never duplicates a row.
"""

from __future__ import annotations

import contextlib
import json
import os
import uuid
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from ccik.errors import ProtocolMismatchError, StudyError
from ccik.study.chunks import ChunkKey
from ccik.study.protocol import Protocol
from ccik.study.schema import SCHEMA_VERSION

PROTOCOL_FILE = "protocol.json"
CHUNK_DIR = "chunks"
_TMP_PREFIX = ".tmp-"


class ResultsStore:
    """A results directory bound to one protocol and chunk size."""

    def __init__(self, root: Path, protocol: Protocol, chunk_trials: int) -> None:
        self.root = Path(root)
        self.protocol = protocol
        self.chunk_trials = chunk_trials

    @property
    def chunk_dir(self) -> Path:
        return self.root / CHUNK_DIR

    def _record(self) -> dict[str, Any]:
        from ccik import __version__

        return {"protocol": self.protocol.to_json(), "chunk_trials": self.chunk_trials,
                "schema_version": SCHEMA_VERSION, "ccik_version": __version__}

    def open(self) -> None:
        """Create the directory, or check that it holds this protocol's data.

        Raises :class:`ProtocolMismatchError` (nothing is touched) when the
        directory holds results of another protocol or chunk size.
        """
        path = self.root / PROTOCOL_FILE
        if path.exists():
            try:
                stored = json.loads(path.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise StudyError(f"{path} is unreadable ({exc}); move it away or choose "
                                 "another --out") from exc
            mine = self._record()
            if stored.get("protocol") != mine["protocol"]:
                diff = _differences(stored.get("protocol", {}), mine["protocol"])
                raise ProtocolMismatchError(
                    f"{self.root} holds results of a different protocol ({diff}). Nothing was "
                    f"changed. To continue that study, rerun with its options; to start "
                    f"this one, pass another --out directory.")
            if stored.get("chunk_trials") != self.chunk_trials:
                raise ProtocolMismatchError(
                    f"{self.root} was written with --chunk-size {stored.get('chunk_trials')}; "
                    f"rerun with that chunk size, or pass another --out directory.")
            return
        if self.root.exists() and any(self.root.iterdir()):
            raise ProtocolMismatchError(
                f"{self.root} is not empty and holds no {PROTOCOL_FILE}; refusing to write "
                "into it. Pass an empty or new --out directory.")
        self.chunk_dir.mkdir(parents=True, exist_ok=True)
        self._atomic_write_bytes(path, json.dumps(self._record(), indent=2).encode())

    def chunk_path(self, key: ChunkKey) -> Path:
        return self.chunk_dir / f"{key.name}.parquet"

    def is_complete(self, key: ChunkKey) -> bool:
        """Whether the chunk's file exists, is readable and holds exactly its rows."""
        path = self.chunk_path(key)
        if not path.exists():
            return False
        try:
            meta = pq.read_metadata(path)
        except (OSError, pa.ArrowInvalid):
            return False
        kv = meta.metadata or {}
        expected_rows = key.trials * len(self.protocol.methods)
        return (meta.num_rows == expected_rows
                and kv.get(b"ccik.chunk") == key.name.encode()
                and kv.get(b"ccik.protocol") == _protocol_tag(self.protocol))

    def clean_temporaries(self) -> None:
        """Remove temporary files left by an interrupted run."""
        if self.chunk_dir.exists():
            for tmp in self.chunk_dir.glob(f"{_TMP_PREFIX}*"):
                with contextlib.suppress(OSError):
                    tmp.unlink()

    def write_chunk(self, key: ChunkKey, table: pa.Table) -> None:
        """Write the chunk's rows atomically (replacing an incomplete file)."""
        expected_rows = key.trials * len(self.protocol.methods)
        if table.num_rows != expected_rows:
            raise StudyError(f"chunk {key.name} has {table.num_rows} rows; expected "
                             f"{expected_rows}")
        meta = dict(table.schema.metadata or {})
        meta[b"ccik.chunk"] = key.name.encode()
        meta[b"ccik.protocol"] = _protocol_tag(self.protocol)
        table = table.replace_schema_metadata(meta)
        final = self.chunk_path(key)
        tmp = final.with_name(f"{_TMP_PREFIX}{final.stem}-{uuid.uuid4().hex}.parquet")
        try:
            with open(tmp, "wb") as fh:
                pq.write_table(table, fh, compression="zstd")
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, final)
            _fsync_dir(self.chunk_dir)
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()

    def read(self, columns: list[str] | None = None) -> pa.Table:
        """All stored rows (complete chunks only), in chunk order."""
        from ccik.study.chunks import plan

        tables = [pq.read_table(self.chunk_path(k), columns=columns)
                  for k in plan(self.protocol, self.chunk_trials) if self.is_complete(k)]
        if not tables:
            raise StudyError(f"{self.root} holds no complete chunk yet")
        return pa.concat_tables(tables)

    def _atomic_write_bytes(self, path: Path, data: bytes) -> None:
        tmp = path.with_name(f"{_TMP_PREFIX}{path.name}-{uuid.uuid4().hex}")
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)


def open_existing(root: Path) -> ResultsStore:
    """The store of a results directory written by ``ccik study`` (for reports)."""
    path = Path(root) / PROTOCOL_FILE
    if not path.exists():
        raise StudyError(f"{root} is not a ccik results directory (no {PROTOCOL_FILE})")
    stored = json.loads(path.read_text())
    return ResultsStore(Path(root), Protocol.from_json(stored["protocol"]),
                        int(stored["chunk_trials"]))


def _protocol_tag(protocol: Protocol) -> bytes:
    return json.dumps(protocol.to_json(), sort_keys=True).encode()


def _differences(a: Any, b: Any, prefix: str = "") -> str:
    """The fields that differ between two protocol records, nested ones by dotted path."""
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return f"{prefix or 'protocol'}: stored {a!r}, requested {b!r}"
    diffs = []
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if x == y:
            continue
        name = f"{prefix}.{k}" if prefix else k
        diffs.append(_differences(x, y, name) if isinstance(x, dict) and isinstance(y, dict)
                     else f"{name}: stored {x!r}, requested {y!r}")
    return "; ".join(diffs) if diffs else "unknown difference"


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
