"""The viewer's checks before its server starts: where it listens and where it saves.

viser retries a failed bind on the next port, a thousand times, and then waits forever
for a server that never started; so an address that is malformed or not of this machine
is refused here, in one line, before viser is asked to bind it.
"""

from __future__ import annotations

import errno
import ipaddress
import re
import socket
import tempfile
from pathlib import Path

from ccik._validation import int_option
from ccik.errors import InvalidOptionError

_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")
_BUSY = {errno.EADDRINUSE}
"""Bind errors that viser gets past itself (it then takes the next free port)."""


def check_address(host: str, port: int) -> None:
    """Refuse a ``host`` that is neither an IP address nor a host name, or that this
    machine cannot listen on at ``port`` (1..65535); a port already in use is left to
    viser, which takes the next free one."""
    int_option(port, "--port", low=1, high=65535)
    if not isinstance(host, str) or not _well_formed(host):
        raise InvalidOptionError(f"--host must be an IP address (e.g. 127.0.0.1, 0.0.0.0, "
                                 f"::1) or a host name; got {host!r}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                   flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError) as exc:
        raise InvalidOptionError(f"--host {host}: cannot resolve it ({_reason(exc)}); give an "
                                 f"address of this machine, e.g. 127.0.0.1 or 0.0.0.0") from exc
    failures = []
    for family, kind, proto, _, address in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind(address)
            return
        except OSError as exc:
            if exc.errno in _BUSY:
                return
            failures.append(_reason(exc))
    raise InvalidOptionError(f"--host {host} --port {port}: cannot listen there "
                             f"({'; '.join(failures) or 'no address'}); give an address of "
                             f"this machine, e.g. 127.0.0.1 or 0.0.0.0")


def prepare_save_dir(path: Path) -> None:
    """Create the save directory if need be and check that a file can be written in it,
    so that one the "save" button could not use is refused at start."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InvalidOptionError(f"--save-dir {path} exists and is not a directory; give a "
                                 f"directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidOptionError(f"--save-dir {path}: cannot create it ({_reason(exc)}); give "
                                 f"a directory you can write to") from exc
    try:
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise InvalidOptionError(f"--save-dir {path} is not writable ({_reason(exc)}); give a "
                                 f"directory you can write to") from exc


def _well_formed(host: str) -> bool:
    """An IP address literal, or a host name of dot-separated labels that is not a
    malformed dotted number (``999.1.1.1``)."""
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        pass
    labels = host.removesuffix(".").split(".")
    if not host or len(host) > 253 or not all(_LABEL.fullmatch(label) for label in labels):
        return False
    return not labels[-1].isdigit()  # a numeric last label: a (bad) IPv4 address


def _reason(exc: BaseException) -> str:
    return str(getattr(exc, "strerror", None) or exc)
