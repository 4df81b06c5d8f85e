"""ccik's optional extras: the packages each brings, and the error naming the one to install.

The core (``pip install ccik``) is numpy, numba and tomli-w: the kinematics and the IK.
The rest is in extras (``pyproject.toml``'s optional dependencies, mirrored here):
``cli`` for ``ccik solve`` / ``demo`` / ``bench``, ``study`` for the study, its report
and every command, ``dask`` for the Dask executor, ``view`` for the viewer, ``mesh``
for reading mesh files (trimesh).
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ccik.errors import MissingExtraError

EXTRAS: dict[str, tuple[str, ...]] = {
    "cli": ("tyro", "rich"),
    "study": ("tyro", "rich", "scipy", "pyarrow", "pandas", "matplotlib", "filelock"),
    "dask": ("dask", "distributed"),
    "view": ("tyro", "scipy", "viser"),
    "mesh": ("trimesh",),
}
"""The top-level modules of each extra's direct packages, smallest extra first."""


def extra_for(module: str, preferred: str | None = None) -> str | None:
    """The extra that brings ``module`` (``preferred`` if it does, else the first that
    does), or None for a module of no extra."""
    top = module.partition(".")[0]
    if preferred is not None and top in EXTRAS.get(preferred, ()):
        return preferred
    return next((name for name, modules in EXTRAS.items() if top in modules), None)


def missing_extra(what: str, module: str, extra: str) -> MissingExtraError:
    """The one-line error of ``what`` needing ``module`` of the extra ``extra``."""
    return MissingExtraError(f"{what} needs {module.partition('.')[0]}, which is not "
                             f"installed; install ccik's extra {extra!r}: "
                             f"pip install 'ccik[{extra}]'")


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingExtraError` naming ``extra`` when that
    package is not installed (a missing dependency of it is not hidden)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if (exc.name or "").partition(".")[0] != module.partition(".")[0]:
            raise
        raise missing_extra(what, module, extra) from exc
