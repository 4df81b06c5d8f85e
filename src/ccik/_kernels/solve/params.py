"""What the kernel is told about a solve: the method, the options array and the bounds.

:class:`Settings` is built once per call by :func:`ccik.solvers.engine.kernel_settings`
and passed to every target's solve. ``params`` holds every numeric option at the
``PARAM_*`` index below (integers stored exactly as floats); ``thresholds`` is the
(T, 4) table of :mod:`ccik._kernels.solve.convergence`; ``limits`` the robot's limits
(:mod:`ccik._kernels.solve.limits`), enforced when ``PARAM_LIMITED`` is set; with
``PARAM_FREE_LENGTHS`` set the lengths of extensible segments are unknowns.
"""

from collections import namedtuple

Settings = namedtuple("Settings",
                      "method params thresholds segments matrix bounds gram obstacles")
"""``method`` (a ``METHOD_*`` id), ``params`` (N_PARAMS,), ``thresholds`` (T, 4),
the fields of a :class:`ccik._kernels.solve.limits.LimitArrays` (flat: one tuple of
arrays) and the scene's ``obstacles`` (M, N_OBSTACLE) in kernel units
(:mod:`ccik._kernels.solve.collisions`; M = 0 for none)."""

PARAM_MAX_ITER = 0
PARAM_BETA = 1
PARAM_RCOND = 2
PARAM_DAMPING = 3
PARAM_LENGTH_UNIT = 4
PARAM_MAIN_TOL = 5
PARAM_BEST = 6
PARAM_CANONICAL = 7
PARAM_LM_SEED = 8
PARAM_LM_PATIENCE = 9
PARAM_LM_BENDING_LIMIT = 10
PARAM_LM_SCALE = 11
PARAM_LM_FLOOR = 12
PARAM_LM_RESTART_RANGE = 13
PARAM_LIMITED = 14
PARAM_FREE_LENGTHS = 15
PARAM_TASK = 16  # a TASK_* of ccik._kernels.solve.tasks
PARAM_WEIGHT_ROTATION = 17
PARAM_WEIGHT_POSITION = 18
PARAM_LM_POLISH = 19
PARAM_COIL_SUCCESS = 20  # a coiled converged answer is a success (the paper's)
PARAM_MARGIN = 21  # the clearance kept from the scene's obstacles [kernel length]
N_PARAMS = 22
