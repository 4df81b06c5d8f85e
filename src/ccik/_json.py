"""Plain JSON of ccik's frozen dataclasses (options, protocols)."""

from __future__ import annotations

import dataclasses
from typing import Any

from ccik.errors import InvalidOptionError


def plain(value: Any) -> Any:
    """``value`` with dataclasses as dicts and tuples as lists, recursively."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [plain(v) for v in value]
    return value


def dataclass_fields(data: Any, cls: type, what: str, *, required: bool) -> dict[str, Any]:
    """The JSON object ``data`` as keyword arguments of the dataclass ``cls`` (lists as
    tuples): unknown keys are errors, and with ``required`` so are missing ones."""
    if not isinstance(data, dict):
        raise InvalidOptionError(f"{what} must be a JSON object; got {data!r}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise InvalidOptionError(f"unknown field(s) of {what}: {sorted(unknown)}; valid "
                                 f"fields are {sorted(names)}")
    missing = names - set(data) if required else set()
    if missing:
        raise InvalidOptionError(f"missing field(s) of {what}: {sorted(missing)}")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
