"""The scratch arrays of one IK solve, allocated once per target by :func:`solver_workspace`.

Every array a solve touches lives here, grouped by what uses it, so the loop in
:mod:`ccik._kernels.solver` allocates nothing. Shapes depend on n and on whether the
method varies the lengths (VVL); parts a method does not use are allocated at size 1.

The loop unpacks these named tuples once per target and passes plain arrays to its
per-iteration helpers: taking an array out of a tuple costs a reference-count
update, which numba does not always remove inside a long loop (measured: twice the
time per iteration when the helpers took the tuples).
"""

from collections import namedtuple

import numpy as np
from numba import njit

from ccik._kernels.chain import frames_workspace
from ccik._kernels.methods import varies_lengths
from ccik._kernels.polish import N_POLISH

Frames = namedtuple("Frames", "Rs ps cache Rseg pseg")
"""Frames of the chain (:func:`ccik._kernels.chain.chain_frames`)."""
Pose = namedtuple("Pose", "RD pD M3 V")
"""The target in kernel units (``RD`` (3, 3), ``pD`` (3,)), scratch ``M3`` and the
error twist ``V`` (6,)."""
Jac = namedtuple("Jac", "J local glob")
"""The Jacobian ``J`` (6, 2n or 3n) and the scratch of :func:`chain_jacobian`."""
Tall = namedtuple("Tall", "Q W norms U s Vt")
"""Scratch of the thin SVD of a tall ``A`` (6 x 2n, 2n < 6)."""
Augmented = namedtuple("Augmented", "J Q W norms U s Vt rhs dx")
"""Scratch of the thin SVD of VVL's ``J_a`` when 2n < 6."""
StepScratch = namedtuple("StepScratch", "ws6 wsv tall aug")
"""Scratch of the steps (:mod:`ccik._kernels.steps`): ``ws6``, ``wsv`` of
:func:`~ccik._kernels.steps.wide_step` (2n >= 6), ``tall``, ``aug`` of
:func:`~ccik._kernels.steps.tall_step` (2n < 6)."""
State = namedtuple("State", "L x x_new x_best x_keep dy dl d best stall polish")
"""Lengths ``L`` and iterate ``x`` in kernel units, the next iterate, the closest
iterate to success and its record ``best`` = [distance, e_V, position, rotation,
lengths], the step ``dy`` (2n, or 3n with free lengths), ``dl`` (n,), ``d = L - l``,
lm's stall record, the iterate kept by its polish and the polish record
(:mod:`ccik._kernels.polish`)."""
LimitScratch = namedtuple("LimitScratch", "z za zt xt anchor disp slack reach c q active")
"""Scratch (3n,) each of :func:`ccik._kernels.limits.enforce_limits`, the displacements
``disp`` (K,) of K actuator limits it leaves, their ``slack`` (K,), its ``reach``
(n + 1,), and the scratch of :func:`ccik._kernels.limits.hold_actuators`: ``c`` (3n,),
``q`` (K, 3n), ``active`` (K,)."""
Workspace = namedtuple("Workspace", "frames pose jac step state lim")


@njit(cache=True, inline="always")
def solver_workspace(method, n, free_lengths, n_actuators):
    """Every scratch array of one solve of ``method`` for n segments; with
    ``free_lengths`` the step has 3n unknowns (extensible segments); ``n_actuators``
    actuator limits."""
    vvl = varies_lengths(method)
    m = 3 * n if (free_lengths and not vvl) else 2 * n
    f = frames_workspace(n)
    frames = Frames(f[0], f[1], f[2], f[3], f[4])
    pose = Pose(np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty(6))
    jac = Jac(np.empty((6, 3 * n if vvl else m)), np.empty((3, 6)), np.empty(6))
    wide = m >= 6
    mw = m if wide else 6
    nv = n if vvl else 1
    ws6 = (np.empty((6, mw)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)),
           np.empty(6), np.empty(6), np.empty(6), np.empty((6, 1)), np.empty((6, 6)))
    wsv = (np.empty((6, 6 + nv)), np.empty((6, 6 + nv)), np.empty((6, 6)), np.empty((6, 6)),
           np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty(6), np.empty(6),
           np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(nv),
           np.empty(nv))
    mt = 6 if wide else m
    tall = Tall(np.empty((mt, mt)), np.empty((mt, 6)), np.empty(6), np.empty((mt, 6)),
                np.empty(mt), np.empty((mt, mt)))
    pa = 6 + n if (vvl and not wide) else 1
    ma = 3 * n if (vvl and not wide) else 1
    ra = min(pa, ma)
    aug = Augmented(np.empty((pa, ma)), np.empty((ra, ra)), np.empty((ra, max(pa, ma))),
                    np.empty(ra), np.empty((ra, pa)), np.empty(ra), np.empty((ra, ma)),
                    np.empty(pa), np.empty(ma))
    state = State(np.empty(n), np.empty(3 * n), np.empty(3 * n), np.empty(3 * n),
                  np.empty(3 * n), np.empty(m), np.empty(n), np.empty(n), np.empty(5),
                  np.empty(3), np.empty(N_POLISH))
    lim = LimitScratch(np.empty(3 * n), np.empty(3 * n), np.empty(3 * n), np.empty(3 * n),
                       np.empty(3 * n), np.empty(n_actuators), np.empty(n_actuators),
                       np.empty(n + 1), np.empty(3 * n),
                       np.empty((n_actuators, 3 * n)),
                       np.zeros(n_actuators, dtype=np.bool_))
    return Workspace(frames, pose, jac, StepScratch(ws6, wsv, tall, aug), state, lim)
