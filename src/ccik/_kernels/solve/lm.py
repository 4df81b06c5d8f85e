"""lm, Levenberg-Marquardt with Sugihara's damping: its rule, and where each of its parts lives.

lm is ccik's method beyond the paper's three. Its step is the damped least-squares step

    ``dy = A^T (A A^T + lambda^2 I)^-1 V``,  ``lambda^2 = scale e_V^2 / 2 + floor``

(:func:`lm_damping2`, Sugihara's rule: strong far from a solution, vanishing near one;
``floor`` keeps it regular at a solution), recomputed at every step from the current
error ``e_V`` (kernel units) and taken in full (no factor beta), every bending angle then
clamped to ``|kappa_i l_i| <= bending_limit`` (:func:`clamp_bending`). Its parts:

* the rule: :func:`ccik._kernels.solve.steps.step_rule` (the one place a method's rule is
  chosen) calls :func:`lm_damping`; the step itself is DLS's:
  :func:`ccik._kernels.linalg.damped.damped_step` for a wide Jacobian, the thin SVD of
  :func:`ccik._kernels.solve.steps.tall_step` for a tall one;
* the full step and the bending clamp: :func:`ccik._kernels.solve.steps.advance`, with
  :func:`clamp_bending`;
* seeded restarts when the error stalls: :mod:`ccik._kernels.solve.restarts`;
* the closing monotone steps of a failing run: :mod:`ccik._kernels.solve.polish`, whose
  damping starts at :func:`lm_damping2` of the closest iterate's error.
"""

import math

from numba import njit

from ccik._kernels.solve.params import PARAM_LM_BENDING_LIMIT, PARAM_LM_FLOOR, PARAM_LM_SCALE


@njit(cache=True, inline="always")
def lm_damping2(params, err):
    """Sugihara's ``lambda^2 = scale e_V^2 / 2 + floor`` at the error ``err`` (kernel units)."""
    return params[PARAM_LM_SCALE] * 0.5 * err * err + params[PARAM_LM_FLOOR]


@njit(cache=True, inline="always")
def lm_damping(params, err):
    """lm's ``lambda``: the square root of :func:`lm_damping2`."""
    return math.sqrt(lm_damping2(params, err))


@njit(cache=True, inline="always")
def clamp_bending(x, n, params):
    """Clamp every bending angle of ``x`` to ``|kappa_i l_i| <= PARAM_LM_BENDING_LIMIT``
    (at the segment's current length ``l_i``)."""
    bending_limit = params[PARAM_LM_BENDING_LIMIT]
    m = 2 * n
    for i in range(n):
        limit = bending_limit / abs(x[m + i])
        if x[i] > limit:
            x[i] = limit
        elif x[i] < -limit:
            x[i] = -limit
