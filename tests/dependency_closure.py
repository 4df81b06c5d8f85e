"""What an install of ccik with some extras brings, from ``pyproject.toml`` and the
installed packages' own metadata (used by the tests of the lean install and the locks).

``closure(extras)`` follows the requirements of pyproject's core and of the named extras
through each installed distribution's ``Requires-Dist`` (markers evaluated here, extras of
a requirement such as ``dask[distributed]`` followed); ``importable(dists)`` is the
top-level module names those distributions install.
"""

from __future__ import annotations

import importlib.metadata as md
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def normalized(name: str) -> str:
    """A distribution name in its canonical form (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def requirements(extras: Iterable[str] = ()) -> list[Requirement]:
    """pyproject's core requirements and those of ``extras`` (ccik's own extras expanded)."""
    out = [Requirement(r) for r in PROJECT["dependencies"]]
    todo, seen = list(extras), set()
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for text in PROJECT["optional-dependencies"][extra]:
            req = Requirement(text)
            if normalized(req.name) == normalized(PROJECT["name"]):
                todo.extend(req.extras)
            else:
                out.append(req)
    return out


def closure(extras: Iterable[str] = ()) -> set[str]:
    """The canonical names of every distribution the core plus ``extras`` installs."""
    found: set[str] = set()
    todo = [(req, frozenset(req.extras)) for req in requirements(extras)]
    while todo:
        req, wanted = todo.pop()
        name = normalized(req.name)
        key = f"{name}[{','.join(sorted(wanted))}]"
        if key in found:
            continue
        found.add(key)
        for text in md.requires(name) or []:
            dep = Requirement(text)
            environments = [{"extra": e} for e in wanted] or [{"extra": ""}]
            if dep.marker is None or any(dep.marker.evaluate(env) for env in environments):
                todo.append((dep, frozenset(dep.extras)))
    return {key.partition("[")[0] for key in found}


def importable(dists: Iterable[str]) -> set[str]:
    """The top-level module names that the distributions ``dists`` install."""
    wanted = {normalized(d) for d in dists}
    return {module for module, owners in md.packages_distributions().items()
            if wanted & {normalized(o) for o in owners}}


BLOCKER = """
import sys
ALLOWED = {allowed!r}
class _NotInstalled:
    '''Refuse every top-level module outside the standard library and ALLOWED.'''
    @staticmethod
    def find_spec(name, path=None, target=None):
        top = name.partition(".")[0]
        if top in sys.stdlib_module_names or top in ALLOWED:
            return None
        raise ModuleNotFoundError(f"No module named {{top!r}}", name=top)
sys.meta_path.insert(0, _NotInstalled)
"""


def only(extras: Iterable[str] = ()) -> str:
    """Python source that, run first, makes importable only what ccik with ``extras``
    installs (and the standard library and ccik itself): an install of just that."""
    allowed = sorted(importable(closure(extras)) | {"ccik"})
    return BLOCKER.format(allowed=allowed)
