"""The IK methods' ids in the kernel, and the behaviours that differ between them.

Each method is an integer id. What a method does in a step is chosen in one place,
:func:`ccik._kernels.solve.steps.step_rule`; the few structural differences are these
predicates. Adding a method means: an id and, if needed, a predicate here, its rule
in ``step_rule`` (a new kind of step beside ``wide_step`` / ``tall_step`` in
``steps.py``), a registry entry (:mod:`ccik.solvers.methods`) and, if it has
options, an options part of :class:`ccik.SolveOptions` written into the
``PARAM_*`` layout.
"""

from numba import njit

from ccik._kernels.solve.params import PARAM_LM_PATIENCE

METHOD_JACOBIAN = 0
METHOD_DLS = 1
METHOD_VVL = 2
METHOD_LM = 3


@njit(cache=True, inline="always")
def varies_lengths(method):
    """Whether the lengths are unknowns (VVL's virtual lengths): 3n Jacobian columns."""
    return method == METHOD_VVL


@njit(cache=True, inline="always")
def full_steps(method):
    """Whether steps are taken whole (lm) rather than scaled by beta (the paper's)."""
    return method == METHOD_LM


@njit(cache=True, inline="always")
def bounds_bending(method):
    """Whether every bending angle is clamped to the bending limit after a step (lm)."""
    return method == METHOD_LM


@njit(cache=True, inline="always")
def restarts_on_stall(method, params):
    """Whether the run restarts when the error stalls (lm with patience > 0)."""
    return method == METHOD_LM and params[PARAM_LM_PATIENCE] > 0.0
