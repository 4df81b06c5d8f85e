"""A hash of a chunk's rows as values, stored in its own footer: what vouches for a chunk
whose checksum file is missing.

Parquet's page checksums cover each page's data but not its header, so a flipped bit in a
page header (its value count, its encoding) can change what a page decodes to while every
CRC still matches. The content hash is the SHA-256 of the rows' values (column names and
every value, in order, as JSON with exact float reprs), written into the footer's
key-value metadata when the chunk is written; a chunk without its checksum file is
adopted only if the rows it decodes to hash to the value in its footer. A flip that leaves
every value intact is harmless; any other changes the hash or the footer that holds it.
"""

from __future__ import annotations

import hashlib
import json

import pyarrow as pa

CONTENT_HASH = b"ccik.content_sha256"
"""Footer key of the SHA-256 of a chunk's rows (:func:`content_hash`)."""


def content_hash(table: pa.Table) -> bytes:
    """The hex SHA-256 of ``table``'s column names and values (not its metadata)."""
    digest = hashlib.sha256()
    for name, column in zip(table.column_names, table.columns, strict=True):
        digest.update(json.dumps(name).encode())
        digest.update(json.dumps(column.to_pylist()).encode())  # NaN spelled out
    return digest.hexdigest().encode()
