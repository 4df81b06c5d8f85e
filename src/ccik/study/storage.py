"""The results directory: ``protocol.json`` plus one Parquet file per chunk.

Layout::

    DIR/protocol.json            the protocol, the chunk size, the schema, ccik's version
    DIR/chunks/<chunk>.parquet   rows (trial, method) of one chunk
    DIR/chunks/<chunk>.sha256    the SHA-256 of that file, written after it
    DIR/experiments/<name>.json  the report's experiments, once every chunk is stored
    DIR/experiments/<name>.sha256  (see :mod:`ccik.experiments.stored`)
    DIR/.lock                    held by the run writing the directory

Writes are atomic (a temporary file in the same directory, fsync, rename),
so a killed run leaves only whole files. A chunk counts only if its file's SHA-256
matches its ``.sha256`` and its footer names its chunk, protocol and row count (a chunk
without a ``.sha256``, from before checksums or from a run killed just after writing it,
is adopted if it decodes completely): a rerun recomputes missing, truncated, corrupted
(a flipped byte) or unreadable chunks,
skips the valid ones and never duplicates a row; a report names the chunks it lacks.
A second run on the same directory waits for the first (``.lock``), then finds its
chunks done. Chunks whose footer names another protocol than ``protocol.json`` (an edited
``protocol.json``, or chunks copied from another study) are refused, never overwritten.
A plan holds at most :data:`MAX_CHUNKS` chunks of at most :data:`MAX_CHUNK_TRIALS`
trials.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from ccik._validation import int_option
from ccik.errors import InvalidOptionError, ProtocolMismatchError, StudyError
from ccik.study.chunks import ChunkKey
from ccik.study.content_hash import CONTENT_HASH, content_hash
from ccik.study.protocol import Protocol
from ccik.study.schema import SCHEMA_VERSION

PROTOCOL_FILE = "protocol.json"
CHUNK_DIR = "chunks"
LOCK_FILE = ".lock"
CHECKSUM_SUFFIX = ".sha256"
EXPERIMENT_DIR = "experiments"
"""The report's experiments, beside the chunks (see :mod:`ccik.experiments.stored`)."""
MAX_CHUNKS = 10**6
"""Most chunks of a plan (n x groups x chunks per group): each is a file, and the plan is
listed whole before any work."""
MAX_CHUNK_TRIALS = 10**6
"""Most trials per chunk: a chunk's rows are held in memory while solved and written."""
_TMP_PREFIX = ".tmp-"
_RECORD_KEYS = {"protocol": dict, "chunk_trials": int, "schema_version": int,
                "ccik_version": str}


class ResultsStore:
    """A results directory bound to one protocol and chunk size."""

    def __init__(self, root: Path, protocol: Protocol, chunk_trials: int) -> None:
        check_plan_size(protocol, chunk_trials)
        self.root = Path(root)
        self.protocol = protocol
        self.chunk_trials = chunk_trials
        self._tag = protocol_tag(protocol)
        self._same: dict[bytes, bool] = {self._tag: True}

    @property
    def chunk_dir(self) -> Path:
        return self.root / CHUNK_DIR

    def _record(self) -> dict[str, Any]:
        from ccik import __version__

        return {"protocol": self.protocol.to_json(), "chunk_trials": self.chunk_trials,
                "schema_version": SCHEMA_VERSION, "ccik_version": __version__}

    def open(self) -> str | None:
        """Create the directory, or check that it holds this protocol's data.

        Raises :class:`ProtocolMismatchError` (nothing is touched) when the
        directory holds results of another protocol, chunk size or results schema (or
        chunks of another protocol than its ``protocol.json``), and
        :class:`StudyError` when its ``protocol.json`` is not a ccik record. Returns a note
        when the stored chunks were written by another ccik version (they are reused),
        else None.
        """
        path = self.root / PROTOCOL_FILE
        if path.exists():
            stored = load_record(path)
            mine = self._record()
            theirs = read_protocol(path, stored)
            if theirs != self.protocol:
                diff = record_differences(theirs.to_json(), mine["protocol"])
                raise ProtocolMismatchError(
                    f"{self.root} holds results of a different protocol ({diff}). Nothing was "
                    f"changed. To continue that study, rerun with its options; to start "
                    f"this one, pass another --out directory.")
            if stored["chunk_trials"] != self.chunk_trials:
                raise ProtocolMismatchError(
                    f"{self.root} was written with --chunk-trials {stored['chunk_trials']}; "
                    f"rerun with that chunk size, or pass another --out directory.")
            self.check_chunks()
            self._make_chunk_dir()
            if stored["ccik_version"] != mine["ccik_version"]:
                return (f"{self.root} was started by ccik {stored['ccik_version']}; this is "
                        f"ccik {mine['ccik_version']}: its finished chunks are reused as they "
                        f"are, the missing ones solved by this version")
            return None
        leftovers = {CHUNK_DIR, LOCK_FILE}
        try:
            entries = list(self.root.iterdir())
        except OSError as exc:
            raise StudyError(f"cannot list {self.root} ({exc.strerror or exc}); pass a "
                             f"directory you can read and write") from exc
        for entry in entries:
            if entry.name.startswith(_TMP_PREFIX):
                continue
            if entry.name not in leftovers or (entry.name == CHUNK_DIR and (
                    not entry.is_dir() or any(entry.iterdir()))):
                raise ProtocolMismatchError(
                    f"{self.root} is not empty and holds no {PROTOCOL_FILE}; refusing to "
                    "write into it. Pass an empty or new --out directory.")
        atomic_write(path, json.dumps(self._record(), indent=2).encode())
        self._make_chunk_dir()
        return None

    def _make_chunk_dir(self) -> None:
        try:
            self.chunk_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise StudyError(f"cannot create {self.chunk_dir} ({exc.strerror or exc}); "
                             f"remove what is in the way or pass another --out") from exc

    @contextlib.contextmanager
    def locked(self, waiting: Callable[[], None] | None = None) -> Iterator[None]:
        """Hold the directory's lock (creating the directory): a second run waits here
        (``waiting`` is called first) until the first has finished."""
        from filelock import FileLock, Timeout

        prepare_directory(self.root)
        lock = FileLock(str(self.root / LOCK_FILE))
        try:
            try:
                lock.acquire(timeout=0)
            except Timeout:
                if waiting is not None:
                    waiting()
                lock.acquire()
        except (OSError, NotImplementedError) as exc:
            raise StudyError(f"cannot lock {self.root / LOCK_FILE} ({exc}); remove it if it is "
                             f"not a file, or use a directory on a local file system") from exc
        try:
            yield
        finally:
            lock.release()

    def names_this_protocol(self, tag: bytes | None) -> bool:
        """Whether a chunk footer's protocol ``tag`` is this store's protocol: the same
        bytes, or JSON of an equal protocol (``1`` for ``1.0``, say)."""
        if tag is None:
            return False
        if tag not in self._same:
            try:
                other: Protocol | None = Protocol.from_json(json.loads(tag))
            except (ValueError, TypeError, KeyError, RecursionError):
                other = None
            self._same[tag] = other == self.protocol
        return self._same[tag]

    def check_chunks(self) -> None:
        """Refuse (:class:`ProtocolMismatchError`) a chunk directory holding chunks whose
        footer names another valid protocol: the study's ``protocol.json`` was edited
        after they were written, or they were copied from another study. Reading them as
        this protocol's would mix two studies; recomputing them would destroy them."""
        foreign: dict[bytes, list[str]] = {}
        files = sorted(self.chunk_dir.glob("*.parquet")) if self.chunk_dir.is_dir() else []
        for path in files:
            if path.name.startswith(_TMP_PREFIX) or not path.is_file():
                continue
            try:
                tag = (pq.read_metadata(path).metadata or {}).get(b"ccik.protocol")
            except (OSError, pa.ArrowException, ValueError):
                continue  # unreadable: recomputed as a damaged chunk
            if tag is not None and not self.names_this_protocol(tag):
                foreign.setdefault(tag, []).append(path.stem)
        for tag, names in foreign.items():
            try:
                other = Protocol.from_json(json.loads(tag))
            except (ValueError, TypeError, KeyError, RecursionError):
                continue  # not a protocol: a damaged footer, recomputed
            diff = record_differences(other.to_json(), self.protocol.to_json(),
                                      labels=("the chunks", PROTOCOL_FILE))
            shown = ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")
            raise ProtocolMismatchError(
                f"{'all' if len(names) == len(files) else f'{len(names)} of the'} "
                f"{len(files)} chunks in {self.chunk_dir} ({shown}) were "
                f"written for another protocol than {self.root / PROTOCOL_FILE} ({diff}): it "
                f"was changed after the chunks were written, or they come from another "
                f"study. Nothing was changed; restore {PROTOCOL_FILE}, or move those chunks "
                f"away. A study's protocol is fixed once it has chunks: for more trials or "
                f"another setting, run ccik study with those options and a new --out.")

    def chunk_path(self, key: ChunkKey) -> Path:
        return self.chunk_dir / f"{key.name}.parquet"

    def checksum_path(self, key: ChunkKey) -> Path:
        return self.chunk_dir / f"{key.name}{CHECKSUM_SUFFIX}"

    def _verified(self, key: ChunkKey) -> bytes | None:
        """The chunk file's bytes if its SHA-256 matches its checksum file and its footer
        names this chunk, protocol and row count; else None. A chunk without a checksum
        file (a run killed between the chunk and its checksum, both atomic) is adopted only
        if something else vouches for its bytes: it was written with Parquet's page
        checksums (CRC-32 of every page, :data:`PAGE_CHECKSUMS` in its footer), every page
        matches them, and the rows it decodes to hash to the content hash in its footer
        (:mod:`ccik.study.content_hash`: page headers have no CRC, so a flipped bit there
        can change what a verified page decodes to); it is then written afresh from those
        rows, with its checksum file, so no byte nothing vouches for is kept. Chunks
        without all of these are recomputed."""
        try:
            data = read_regular(self.chunk_path(key))
        except OSError:
            return None
        try:
            expected: str | None = read_regular(self.checksum_path(key)).decode().strip()
        except FileNotFoundError:
            expected = None
        except (OSError, UnicodeDecodeError):
            return None
        if expected is not None and hashlib.sha256(data).hexdigest() != expected:
            return None
        try:
            meta = pq.read_metadata(pa.BufferReader(data))
            kv = meta.metadata or {}
            if expected is None:
                if kv.get(PAGE_CHECKSUMS) != b"crc32" or CONTENT_HASH not in kv:
                    return None  # nothing vouches for these bytes
                rows = pq.read_table(pa.BufferReader(data), page_checksum_verification=True)
                if content_hash(rows) != kv[CONTENT_HASH]:
                    return None
        except (OSError, pa.ArrowException, ValueError):
            return None
        expected_rows = key.trials * len(self.protocol.methods)
        if (meta.num_rows != expected_rows or kv.get(b"ccik.chunk") != key.name.encode()
                or not self.names_this_protocol(kv.get(b"ccik.protocol"))):
            return None
        if expected is None:
            with contextlib.suppress(StudyError):  # a read-only directory: adopt in memory
                data = self.write_chunk(key, rows)
        return data

    def is_complete(self, key: ChunkKey) -> bool:
        """Whether the chunk's file holds exactly its rows, unaltered since written."""
        return self._verified(key) is not None

    def missing(self) -> list[ChunkKey]:
        """The chunks of the plan that are absent or fail their checks."""
        from ccik.study.chunks import plan

        return [k for k in plan(self.protocol, self.chunk_trials) if not self.is_complete(k)]

    def clean_temporaries(self) -> None:
        """Remove temporary files left by an interrupted run."""
        for folder in (self.root, self.chunk_dir, self.root / EXPERIMENT_DIR):
            if folder.is_dir():
                for tmp in folder.glob(f"{_TMP_PREFIX}*"):
                    with contextlib.suppress(OSError):
                        tmp.unlink()

    def write_chunk(self, key: ChunkKey, table: pa.Table) -> bytes:
        """Write the chunk's rows atomically (replacing an incomplete file), then its
        checksum file; returns the bytes written."""
        expected_rows = key.trials * len(self.protocol.methods)
        if table.num_rows != expected_rows:
            raise StudyError(f"chunk {key.name} has {table.num_rows} rows; expected "
                             f"{expected_rows}")
        meta = dict(table.schema.metadata or {})
        meta[b"ccik.chunk"] = key.name.encode()
        meta[b"ccik.protocol"] = protocol_tag(self.protocol)
        meta[PAGE_CHECKSUMS] = b"crc32"
        meta[CONTENT_HASH] = content_hash(table)
        table = table.replace_schema_metadata(meta)
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink, compression="zstd", write_page_checksum=True)
        data: bytes = sink.getvalue().to_pybytes()
        write_checksummed(self.chunk_path(key), data)
        return data

    def read(self, columns: list[str] | None = None) -> pa.Table:
        """All stored rows of the chunks that pass their checks (:meth:`missing` names the
        others), in chunk order."""
        from ccik.study.chunks import plan

        tables = []
        for key in plan(self.protocol, self.chunk_trials):
            data = self._verified(key)
            if data is None:
                continue
            try:
                tables.append(pq.read_table(pa.BufferReader(data), columns=columns))
            except (OSError, pa.ArrowException, ValueError):
                continue
        if not tables:
            raise StudyError(f"{self.root} holds no complete chunk yet (none of its "
                             f"{len(plan(self.protocol, self.chunk_trials))} planned chunks is "
                             f"stored intact); ccik study --resume {self.root} computes them")
        return pa.concat_tables(tables)

PAGE_CHECKSUMS = b"ccik.page_checksums"
"""Footer key of chunks written with Parquet's page checksums (value ``crc32``)."""


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (a temporary file beside it, fsync, rename)."""
    tmp = path.with_name(f"{_TMP_PREFIX}{path.name}-{uuid.uuid4().hex}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise StudyError(f"cannot write {path} ({exc.strerror or exc}); check that the "
                         f"directory is writable and the disk not full") from exc
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def write_text_file(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_write`); refuse
    (:class:`StudyError`) a path that holds something other than a regular file (a FIFO
    would wait for a reader, a device take the bytes), rather than replace it."""
    if path.exists() and not path.is_file():
        raise StudyError(f"{path} is not a regular file (a directory, device, FIFO or "
                         f"socket); move it away, ccik writes it afresh")
    atomic_write(path, text.encode("utf-8"))


def checksum_path(path: Path) -> Path:
    """The SHA-256 sidecar of a stored file: its name with the suffix ``.sha256``."""
    return path.with_suffix(CHECKSUM_SUFFIX)


def write_checksummed(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, then its SHA-256 to :func:`checksum_path`
    (a stale checksum is removed first, so it never vouches for the new file)."""
    sidecar = checksum_path(path)
    try:
        sidecar.unlink(missing_ok=True)
    except OSError as exc:
        raise StudyError(f"cannot replace {sidecar} ({exc.strerror or exc})") from exc
    atomic_write(path, data)
    atomic_write(sidecar, hashlib.sha256(data).hexdigest().encode())
    _fsync_dir(path.parent)


def read_regular(path: Path) -> bytes:
    """The bytes of the regular file ``path``; anything else there (a FIFO would wait for
    a writer, a device never end) is an :class:`OSError`, as an absent file is."""
    if path.exists() and not path.is_file():
        raise OSError(errno.EINVAL, "not a regular file", str(path))
    return path.read_bytes()


def read_checksummed(path: Path) -> tuple[bytes | None, str]:
    """``(bytes, "")`` of a stored file whose SHA-256 matches its sidecar, else ``(None,
    why)``: "no file", "no checksum", "unreadable (...)" or "failed its checksum"."""
    try:
        data = read_regular(path)
    except FileNotFoundError:
        return None, "no file"
    except OSError as exc:
        return None, f"unreadable ({exc.strerror or exc})"
    try:
        expected = read_regular(checksum_path(path)).decode().strip()
    except FileNotFoundError:
        return None, "no checksum"
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"its checksum is unreadable ({exc})"
    if hashlib.sha256(data).hexdigest() != expected:
        return None, "failed its checksum"
    return data, ""


def prepare_directory(root: Path) -> None:
    """Create the results directory ``root`` (and its parents), or say in one line why it
    cannot be one."""
    if root.is_symlink() and not root.exists():
        raise StudyError(f"--out {root} is a dangling symbolic link (to "
                         f"{os.readlink(root)}); remove it or pass another directory")
    if root.exists() and not root.is_dir():
        raise StudyError(f"--out {root} exists and is not a directory; pass a directory")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StudyError(f"cannot create the results directory {root} ({exc.strerror or exc}); "
                         f"pass a directory you can write to") from exc
    if not os.access(root, os.W_OK | os.X_OK):
        raise StudyError(f"the results directory {root} is not writable; pass a directory you "
                         f"can write to, or make it writable")


def load_record(path: Path) -> dict[str, Any]:
    """``protocol.json``'s record, checked: a JSON object with the protocol (an object),
    the chunk size, the schema version (integers; this ccik's schema) and ccik's version
    (a string)."""
    if path.exists() and not path.is_file():  # a FIFO or device would hang or fail
        raise StudyError(f"{path} is not a regular file; move it away or choose another --out")
    try:
        stored = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:  # JSON, huge ints
        raise StudyError(f"{path} is unreadable ({exc}); move it away or choose another "
                         f"--out") from exc
    problems = []
    if not isinstance(stored, dict):
        problems.append(f"a JSON {type(stored).__name__}")
    else:
        for name, kind in _RECORD_KEYS.items():
            if name not in stored:
                problems.append(f"no {name!r}")
            elif not isinstance(stored[name], kind) or isinstance(stored[name], bool):
                problems.append(f"{name!r} is {stored[name]!r}")
        chunk = stored.get("chunk_trials")
        if isinstance(chunk, int) and not isinstance(chunk, bool) and chunk < 1:
            problems.append(f"'chunk_trials' is {chunk} (at least 1)")
    if problems:
        raise StudyError(f"{path} is not a ccik protocol record (expected an object with "
                         f"{', '.join(_RECORD_KEYS)}; got {'; '.join(problems)}); move it "
                         f"away or choose another --out")
    if stored["schema_version"] != SCHEMA_VERSION:
        raise ProtocolMismatchError(
            f"{path.parent} holds results of schema {stored['schema_version']} (ccik "
            f"{stored['ccik_version']}); this ccik uses schema {SCHEMA_VERSION}: pass another "
            f"directory, or use the ccik that wrote it")
    record: dict[str, Any] = stored
    return record


def read_protocol(path: Path, record: dict[str, Any]) -> Protocol:
    """The protocol of ``protocol.json``'s checked ``record`` (see :func:`load_record`):
    the one reading of a stored protocol, for a rerun, ``--resume`` and a report alike."""
    try:
        return Protocol.from_json(record["protocol"])
    except (TypeError, ValueError, KeyError, RecursionError) as exc:
        raise StudyError(f"{path} holds an invalid protocol: {exc}; restore the file as "
                         f"ccik wrote it, or choose another directory") from exc


def check_plan_size(protocol: Protocol, chunk_trials: int) -> None:
    """Refuse a chunk size outside 1..:data:`MAX_CHUNK_TRIALS`, or a plan of more than
    :data:`MAX_CHUNKS` chunks, before it is listed."""
    int_option(chunk_trials, "chunk_trials", low=1, high=MAX_CHUNK_TRIALS,
               why=" (a chunk is held in memory)")
    per_group = -(-protocol.trials // chunk_trials)
    chunks = len(protocol.segments) * protocol.groups * per_group
    if chunks > MAX_CHUNKS:
        raise InvalidOptionError(
            f"the study would have {chunks:,} chunks ({len(protocol.segments)} n x "
            f"{protocol.groups} groups x {per_group:,} chunks of {chunk_trials:,} trials); at "
            f"most {MAX_CHUNKS:,}: raise the chunk size (--chunk-trials), or lower the trials "
            f"or groups")


def open_existing(root: Path) -> ResultsStore:
    """The store of a results directory written by ``ccik study`` (for reports and
    ``--resume``); refuses chunks written for another protocol (:meth:`ResultsStore.
    check_chunks`)."""
    path = Path(root) / PROTOCOL_FILE
    if not path.exists():
        raise StudyError(f"{root} is not a ccik results directory (no {PROTOCOL_FILE})")
    stored = load_record(path)
    store = ResultsStore(Path(root), read_protocol(path, stored), stored["chunk_trials"])
    store.check_chunks()
    return store


def protocol_tag(protocol: Protocol) -> bytes:
    """The protocol as canonical JSON bytes (sorted keys): what every stored file names."""
    return json.dumps(protocol.to_json(), sort_keys=True).encode()


def record_differences(a: Any, b: Any, prefix: str = "",
                       labels: tuple[str, str] = ("stored", "requested")) -> str:
    """The fields that differ between two protocol records, nested ones by dotted path
    (each value after its record's label)."""
    first, second = labels
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return f"{prefix or 'protocol'}: {first} {a!r}, {second} {b!r}"
    diffs = []
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if x == y:
            continue
        name = f"{prefix}.{k}" if prefix else k
        diffs.append(record_differences(x, y, name, labels)
                     if isinstance(x, dict) and isinstance(y, dict)
                     else f"{name}: {first} {x!r}, {second} {y!r}")
    return "; ".join(diffs) if diffs else "unknown difference"


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
