"""lm's closing refinement of an unsuccessful run: monotone Levenberg-Marquardt steps
from the iterate closest to the target.

lm's main phase (error-scaled damping and restarts) is made for targets it can reach;
on an unreachable one it keeps restarting and none of its iterates is a least-squares
minimum. Its last ``LMOptions.polish`` steps therefore go back to the closest iterate
so far and take classic Levenberg-Marquardt steps without restarts: a step that raises
the (weighted) error is undone and its damping quadrupled, one that does not is kept
and its damping divided by three. The error then falls monotonically to a local
minimum of the task's residual: the closest answer, reported with ``success=False``.
A run that succeeds before them never polishes; a run of fewer than ``2 polish`` steps
does not either.
"""

import math

from numba import njit

from ccik._kernels.params import PARAM_LM_FLOOR, PARAM_LM_SCALE

# Layout of the polish record (4,).
POLISH_ACTIVE = 0
POLISH_DAMPING2 = 1  # lambda^2 of the next step
POLISH_ERROR = 2  # error of the kept iterate
POLISH_UNDONE = 3  # the last step was undone: the iterate is the kept one again
N_POLISH = 4


@njit(cache=True)
def reset_polish(pol):
    for k in range(N_POLISH):
        pol[k] = 0.0


@njit(cache=True)
def start_polish(pol, params, x_best, best_err, xn, x_keep):
    """Go back to the closest iterate ``x_best`` (error ``best_err``) and start polishing."""
    for j in range(xn.shape[0]):
        xn[j] = x_best[j]
        x_keep[j] = x_best[j]
    pol[POLISH_ACTIVE] = 1.0
    pol[POLISH_DAMPING2] = (params[PARAM_LM_SCALE] * 0.5 * best_err * best_err
                            + params[PARAM_LM_FLOOR])
    pol[POLISH_ERROR] = best_err
    pol[POLISH_UNDONE] = 1.0  # xn is the kept iterate: step from it


@njit(cache=True)
def judge_step(pol, params, err, xn, x_keep):
    """Judge the last step, whose iterate ``xn`` has error ``err``: undo it (False:
    take no step this iteration) or keep it; returns whether to step from ``xn``."""
    if pol[POLISH_UNDONE] != 0.0:
        pol[POLISH_UNDONE] = 0.0
        return True
    if err > pol[POLISH_ERROR] or not math.isfinite(err):
        for j in range(xn.shape[0]):
            xn[j] = x_keep[j]
        pol[POLISH_DAMPING2] *= 4.0
        pol[POLISH_UNDONE] = 1.0
        return False
    pol[POLISH_DAMPING2] = max(pol[POLISH_DAMPING2] / 3.0, params[PARAM_LM_FLOOR])
    pol[POLISH_ERROR] = err
    for j in range(xn.shape[0]):
        x_keep[j] = xn[j]
    return True
