"""Which compiled variant of the solver a solve runs: only what its settings can reach.

:func:`ccik._kernels.solve.loop.solve_one` (and the entries that call it,
:func:`ccik._kernels.drivers.solve_flat.solve_flat` and
:func:`ccik._kernels.drivers.resolve_batch.resolve_serial`) take two arguments that are
``None`` or ``True``: ``limited``, ``paper`` and ``scene``. numba removes a branch guarded by
``X is not None`` before it compiles when ``X`` is None, so each pair is its own
compiled (and cached) specialisation holding only the code it can reach:

* ``limited`` None: no limits (start, steps and answers are not moved within limits);
  only for settings without ``PARAM_LIMITED``;
* ``paper`` None: lm's damped steps only: no QR or Jacobi-SVD pseudo-inverse step of a
  wide Jacobian, no VVL augmented step, no virtual lengths (the thin SVD of a tall
  Jacobian, n <= 2, is lm's too); only for lm. The paper's methods (benchmark Jacobian,
  DLS, VVL) take True.
* ``scene`` None: no clearance from a scene's obstacles
  (:mod:`ccik._kernels.solve.collisions`); True needs ``limited`` True (a scene is kept
  with the limits) and is taken only by solves with obstacles, so a robot with limits and
  no scene compiles and runs none of it.

A user of the default method on a robot without limits compiles neither the limits
nor the paper's steps (about half of the solver); a variant's results are bitwise
those of the general one (``tests/test_variants.py``).
"""

from ccik._kernels.solve.methods import METHOD_LM
from ccik._kernels.solve.params import PARAM_LIMITED, Settings

Variant = tuple[bool | None, bool | None, bool | None]


def variant(settings: Settings) -> Variant:
    """``(limited, paper, scene)`` for ``settings``: None where the solve cannot reach
    the part."""
    limited = True if settings.params[PARAM_LIMITED] != 0.0 else None
    paper = None if int(settings.method) == METHOD_LM else True
    scene = True if settings.obstacles.shape[0] > 0 else None
    return limited, paper, scene


def describe(chosen: Variant) -> str:
    """What a variant compiles, for the compile announcement."""
    limited, paper, scene = chosen
    steps = "every method's steps" if paper else "lm's steps"
    kept = "limits and a scene's clearance" if scene else "limits"
    return f"{steps}, {'with' if limited else 'without'} {kept}"
