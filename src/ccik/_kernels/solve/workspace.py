"""The scratch arrays of one IK solve: views of one buffer, carved by :func:`carve_workspace`.

Every array a solve touches lives here, grouped by what uses it, so the loop in
:mod:`ccik._kernels.solve.loop` allocates nothing (a scene's contacts scratch,
:func:`carve_contacts`, follows the workspace in the same buffer); the batch drivers
allocate one buffer per target (one allocation, not fifty) and :class:`ccik.Solver`
keeps one. Shapes
depend on n and on whether the method varies the lengths (VVL); parts a method does not
use are allocated at size 1.

The shapes are written once, in :func:`_carve`: :func:`carve_workspace` runs it compiled
over a buffer's address, and :func:`workspace_size` runs the same function body in Python
with views that only count their length (nothing to compile), so the two cannot disagree.

The views carry no reference count (:mod:`ccik._kernels.pointers`), so taking one out
of these named tuples costs no reference update, and the loop's helpers take the tuples.
Two costs remain, both measured: an array *with* a reference count (the settings'
arrays) taken out of a tuple inside the loop costs a reference update that numba does
not always remove (twice the time per iteration, once); and a tuple of many arrays
passed to a helper that is not inlined is copied at every call (helpers taking
:class:`State` per iteration cost 9-25 % per iteration). So the loop takes the
segment limits out once, and its per-iteration helpers that take tuples are
``inline="always"``; helpers called once per target or off the hot path take tuples
freely.
"""

import functools
import types
from collections import namedtuple

from numba import njit

from ccik._kernels.geometry.segment import N_CACHE
from ccik._kernels.pointers import address, view
from ccik._kernels.solve.collisions import Contacts
from ccik._kernels.solve.methods import varies_lengths
from ccik._kernels.solve.polish import N_POLISH

Frames = namedtuple("Frames", "Rs ps cache Rseg pseg")
"""Frames of the chain (:func:`ccik._kernels.geometry.chain.chain_frames`)."""
Pose = namedtuple("Pose", "RD pD M3 V")
"""The target in kernel units (``RD`` (3, 3), ``pD`` (3,)), scratch ``M3`` and the
error twist ``V`` (6,)."""
Jac = namedtuple("Jac", "J local glob")
"""The Jacobian ``J`` (6, 2n or 3n) and the scratch of :func:`chain_jacobian`."""
Wide = namedtuple("Wide", "H R Rinv Rh tau w z c6 W6 D b")
"""Scratch of :func:`ccik._kernels.solve.steps.wide_step` (m >= 6): ``H`` (6, m), ``R``,
``Rinv``, ``Rh`` (6, 6), ``tau``, ``w``, ``z``, ``c6`` (6,), ``W6`` (6, 6), ``D``
(6, 12), ``b`` (12,)."""
Reduced = namedtuple("Reduced", "AC H2 R2 S Sh W6 G6 tau2 w0 wh t y1 xu c6 xl y2")
"""Scratch of VVL's :func:`ccik._kernels.solve.steps.reduced_vvl_step` (m >= 6)."""
Tall = namedtuple("Tall", "Q W norms U s Vt")
"""Scratch of the thin SVD of a tall ``A`` (6 x 2n, 2n < 6)."""
Augmented = namedtuple("Augmented", "J Q W norms U s Vt rhs dx")
"""Scratch of the thin SVD of VVL's ``J_a`` when 2n < 6."""
StepScratch = namedtuple("StepScratch", "wide reduced tall aug")
"""Scratch of the steps (:func:`ccik._kernels.solve.steps.take_step`)."""
State = namedtuple("State", "L x x_new x_best x_keep dy dl d best stall polish")
"""Lengths ``L`` and iterate ``x`` in kernel units, the next iterate, the closest
iterate to success and its record ``best`` = [distance, e_V, position, rotation,
lengths], the step ``dy`` (2n, or 3n with free lengths), ``dl`` (n,), ``d = L - l``,
lm's stall record, the iterate kept by its polish and the polish record
(:mod:`ccik._kernels.solve.polish`)."""
LimitScratch = namedtuple("LimitScratch", "z za zt xt anchor disp slack reach c q active")
"""Scratch (3n,) each of :func:`ccik._kernels.solve.limits.enforce_limits`, the displacements
``disp`` (K,) of K actuator limits it leaves, their ``slack`` (K,), its ``reach``
(n + 1,), and the scratch of :func:`ccik._kernels.solve.limits.hold_actuators`: ``c`` (3n,),
``q`` (K, 3n), ``active`` (K,)."""
PolishScratch = namedtuple("PolishScratch", "g0 gp gm H A xt")
"""Scratch of lm's Newton steps (:func:`ccik._kernels.solve.polish.newton_step`): the
gradients ``g0``, ``gp``, ``gm`` (2n,), the Hessian ``H`` and its damped copy ``A``
(2n, 2n), the displaced configuration ``xt`` (3n,)."""
Workspace = namedtuple("Workspace", "frames pose jac step state lim polish")


@njit(cache=True, inline="always")
def _vec(buf, at, k):
    return view(buf, at, (k,)), at + k


@njit(cache=True, inline="always")
def _mat(buf, at, r, c):
    return view(buf, at, (r, c)), at + r * c


@njit(cache=True, inline="always")
def _cube(buf, at, a, r, c):
    return view(buf, at, (a, r, c)), at + a * r * c


@njit(cache=True, inline="always")
def carve_workspace(method, n, free_lengths, n_actuators, buf):
    """Every scratch array of one solve of ``method`` for n segments, as views of
    ``buf`` (at least :func:`workspace_size` long, alive while they are used:
    :mod:`ccik._kernels.pointers`); with ``free_lengths`` the step has 3n unknowns
    (extensible segments); ``n_actuators`` actuator limits. Returns ``(workspace,
    used)``, ``used`` the length taken."""
    return _carve(method, n, free_lengths, n_actuators, address(buf))


@njit(cache=True, inline="always")
def _carve(method, n, free_lengths, n_actuators, buf):
    """The workspace's one table of shapes: its views at address ``buf``, and the length."""
    vvl = varies_lengths(method)
    m = 3 * n if (free_lengths and not vvl) else 2 * n
    K = n_actuators
    at = 0
    Rs, at = _cube(buf, at, n + 1, 3, 3)
    ps, at = _mat(buf, at, n + 1, 3)
    cache, at = _mat(buf, at, n, N_CACHE)
    Rseg, at = _mat(buf, at, 3, 3)
    pseg, at = _vec(buf, at, 3)
    frames = Frames(Rs, ps, cache, Rseg, pseg)
    RD, at = _mat(buf, at, 3, 3)
    pD, at = _vec(buf, at, 3)
    M3, at = _mat(buf, at, 3, 3)
    V, at = _vec(buf, at, 6)
    pose = Pose(RD, pD, M3, V)
    J, at = _mat(buf, at, 6, 3 * n if vvl else m)
    local, at = _mat(buf, at, 3, 6)
    glob, at = _vec(buf, at, 6)
    jac = Jac(J, local, glob)
    wide = m >= 6
    mw = m if wide else 6
    nv = n if vvl else 1
    H, at = _mat(buf, at, 6, mw)
    R6, at = _mat(buf, at, 6, 6)
    Rinv6, at = _mat(buf, at, 6, 6)
    Rh6, at = _mat(buf, at, 6, 6)
    tau6, at = _vec(buf, at, 6)
    w6, at = _vec(buf, at, 6)
    z6, at = _vec(buf, at, 6)
    c6w, at = _vec(buf, at, 6)
    W6, at = _mat(buf, at, 6, 6)
    D6, at = _mat(buf, at, 6, 12)
    b12, at = _vec(buf, at, 12)
    ws6 = Wide(H, R6, Rinv6, Rh6, tau6, w6, z6, c6w, W6, D6, b12)
    v0, at = _mat(buf, at, 6, 6 + nv)
    v1, at = _mat(buf, at, 6, 6 + nv)
    v2, at = _mat(buf, at, 6, 6)
    v3, at = _mat(buf, at, 6, 6)
    v4, at = _mat(buf, at, 6, 6)
    v5, at = _mat(buf, at, 6, 6)
    v6, at = _mat(buf, at, 6, 6)
    v7, at = _vec(buf, at, 6)
    v8, at = _vec(buf, at, 6)
    v9, at = _vec(buf, at, 6)
    v10, at = _vec(buf, at, 6)
    v11, at = _vec(buf, at, 6)
    v12, at = _vec(buf, at, 6)
    v13, at = _vec(buf, at, 6)
    v14, at = _vec(buf, at, nv)
    v15, at = _vec(buf, at, nv)
    wsv = Reduced(v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11, v12, v13, v14, v15)
    mt = 6 if wide else m
    tQ, at = _mat(buf, at, mt, mt)
    tW, at = _mat(buf, at, mt, 6)
    tn, at = _vec(buf, at, 6)
    tU, at = _mat(buf, at, mt, 6)
    ts, at = _vec(buf, at, mt)
    tV, at = _mat(buf, at, mt, mt)
    tall = Tall(tQ, tW, tn, tU, ts, tV)
    pa = 6 + n if (vvl and not wide) else 1
    ma = 3 * n if (vvl and not wide) else 1
    ra = min(pa, ma)
    aJ, at = _mat(buf, at, pa, ma)
    aQ, at = _mat(buf, at, ra, ra)
    aW, at = _mat(buf, at, ra, max(pa, ma))
    an, at = _vec(buf, at, ra)
    aU, at = _mat(buf, at, ra, pa)
    a_s, at = _vec(buf, at, ra)
    aV, at = _mat(buf, at, ra, ma)
    arhs, at = _vec(buf, at, pa)
    adx, at = _vec(buf, at, ma)
    aug = Augmented(aJ, aQ, aW, an, aU, a_s, aV, arhs, adx)
    sL, at = _vec(buf, at, n)
    sx, at = _vec(buf, at, 3 * n)
    sxn, at = _vec(buf, at, 3 * n)
    sxb, at = _vec(buf, at, 3 * n)
    sxk, at = _vec(buf, at, 3 * n)
    sdy, at = _vec(buf, at, m)
    sdl, at = _vec(buf, at, n)
    sd, at = _vec(buf, at, n)
    sbest, at = _vec(buf, at, 5)
    sstall, at = _vec(buf, at, 3)
    spol, at = _vec(buf, at, N_POLISH)
    state = State(sL, sx, sxn, sxb, sxk, sdy, sdl, sd, sbest, sstall, spol)
    lz, at = _vec(buf, at, 3 * n)
    lza, at = _vec(buf, at, 3 * n)
    lzt, at = _vec(buf, at, 3 * n)
    lxt, at = _vec(buf, at, 3 * n)
    lanchor, at = _vec(buf, at, 3 * n)
    ldisp, at = _vec(buf, at, K)
    lslack, at = _vec(buf, at, K)
    lreach, at = _vec(buf, at, n + 1)
    lc, at = _vec(buf, at, 3 * n)
    lq, at = _mat(buf, at, K, 3 * n)
    lactive, at = _vec(buf, at, K)
    lim = LimitScratch(lz, lza, lzt, lxt, lanchor, ldisp, lslack, lreach, lc, lq, lactive)
    pg0, at = _vec(buf, at, 2 * n)
    pgp, at = _vec(buf, at, 2 * n)
    pgm, at = _vec(buf, at, 2 * n)
    pH, at = _mat(buf, at, 2 * n, 2 * n)
    pA, at = _mat(buf, at, 2 * n, 2 * n)
    pxt, at = _vec(buf, at, 3 * n)
    polish = PolishScratch(pg0, pgp, pgm, pH, pA, pxt)
    step = StepScratch(ws6, wsv, tall, aug)
    return Workspace(frames, pose, jac, step, state, lim, polish), at


@njit(cache=True, inline="always")
def carve_contacts(M, n, buf, at):
    """The :class:`ccik._kernels.solve.collisions.Contacts` scratch of M obstacles and n
    segments as views of ``buf`` from ``at`` (the workspace's ``used``), reset as
    :func:`ccik._kernels.solve.collisions.contact_scratch` makes it fresh."""
    con, _ = _carve_contacts(M, n, address(buf), at)
    for j in range(M):
        con.seg[j] = 0.0
        con.frac[j] = 0.0
        con.active[j] = 0.0
        for i in range(3):
            con.normal[j, i] = 0.0
        for i in range(3 * n):
            con.q[j, i] = 0.0
    con.known[0] = 0.0
    return con


@njit(cache=True, inline="always")
def _carve_contacts(M, n, buf, at):
    """The contacts' one table of shapes: its views at address ``buf`` from ``at``, and
    the end."""
    g, at = _vec(buf, at, M)
    seg, at = _vec(buf, at, M)
    frac, at = _vec(buf, at, M)
    normal, at = _mat(buf, at, M, 3)
    active, at = _vec(buf, at, M)
    q, at = _mat(buf, at, M, 3 * n)
    xt, at = _vec(buf, at, 3 * n)
    xs, at = _vec(buf, at, 3 * n)
    frame, at = _mat(buf, at, 4, 3)
    point, at = _vec(buf, at, 3)
    c, at = _vec(buf, at, 3 * n)
    local, at = _mat(buf, at, 3, 6)
    glob, at = _vec(buf, at, 6)
    table, at = _mat(buf, at, n, M)
    x_last, at = _vec(buf, at, 3 * n)
    Rs_last, at = _cube(buf, at, n + 1, 3, 3)
    ps_last, at = _mat(buf, at, n + 1, 3)
    known, at = _vec(buf, at, 1)
    x0, at = _vec(buf, at, 3 * n)
    G, at = _mat(buf, at, 3 * n, 3 * n)
    b, at = _vec(buf, at, 3 * n)
    rows, at = _vec(buf, at, 3 * n)
    A, at = _mat(buf, at, 3 * n, 3 * n)
    S, at = _mat(buf, at, 3 * n, 3 * n)
    r, at = _vec(buf, at, 3 * n)
    y, at = _vec(buf, at, 3 * n)
    return Contacts(g, seg, frac, normal, active, q, xt, xs, frame, point, c, local, glob,
                    table, x_last, Rs_last, ps_last, known, x0, G, b, rows, A, S, r, y), at


def _length_vec(buf, at, k):
    return None, at + k


def _length_mat(buf, at, r, c):
    return None, at + r * c


def _length_cube(buf, at, a, r, c):
    return None, at + a * r * c


_carve_lengths = types.FunctionType(
    _carve.py_func.__code__,
    {**_carve.py_func.__globals__, "_vec": _length_vec, "_mat": _length_mat,
     "_cube": _length_cube, "varies_lengths": varies_lengths.py_func},
    "_carve_lengths")
""":func:`_carve`'s body in Python over views that are only lengths."""

_carve_contacts_lengths = types.FunctionType(
    _carve_contacts.py_func.__code__,
    {**_carve_contacts.py_func.__globals__, "_vec": _length_vec, "_mat": _length_mat,
     "_cube": _length_cube, "Contacts": lambda *fields: None},
    "_carve_contacts_lengths")
""":func:`_carve_contacts`' body in Python over views that are only lengths."""


@functools.lru_cache(maxsize=1024)
def workspace_size(method: int, n: int, free_lengths: bool, n_actuators: int,
                   n_obstacles: int = 0) -> int:
    """The length of the buffer :func:`carve_workspace` takes for ``method``, n segments,
    free lengths or not and ``n_actuators`` actuator limits, followed with ``n_obstacles``
    > 0 by :func:`carve_contacts`' scratch: the tables of shapes run in Python (no
    compile; remembered, since every ``ccik.solve`` asks)."""
    used: int = _carve_lengths(int(method), int(n), bool(free_lengths), int(n_actuators), 0)[1]
    if n_obstacles > 0:
        used = _carve_contacts_lengths(int(n_obstacles), int(n), 0, used)[1]
    return used
