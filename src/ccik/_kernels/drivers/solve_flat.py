"""The one compiled IK solver for one and many targets, through two flat buffers.

Passing a namedtuple of arrays to a compiled function costs about half a microsecond
per array at every call (unboxing). A solver therefore packs its settings and one
target's inputs and outputs into one float64 buffer and one int64 buffer, laid out by
:func:`flat_offsets`, so a call unboxes two arrays; :func:`solve_flat` takes views of
them and runs :func:`ccik._kernels.solve.loop.solve_one`, the same code as every batch.

Int buffer: ``[method, n, T, K, start, status, iterations, batch, from, to, step,
batch float address, batch int address, history rows, M, first_hit (T), pose_first_hit
(T)]`` (the batch's fields are 0 for one target). Float buffer: ``[params, thresholds
(T, 4), segments (n, N_SEG), matrix (K, 3n), bounds (K, N_ACT), gram (K, K), obstacles
(M, N_OBSTACLE), lengths (n), target
(4, 4), start (3n), x (3n), measures (5), rigid tolerance, deviation (4), the farthest
target coordinate, the straight start's lengths (n), the solve's workspace]``
(:func:`ccik._kernels.solve.workspace.workspace_size` long); the measures are ``[e_V, length
error, position error, rotation error, largest |kappa_i l_i|]``. The start mode says
where the solve starts: :data:`START_GIVEN` the start in the buffer,
:data:`START_STRAIGHT` straight (zero curvatures and planes, the straight start's
lengths), :data:`START_WARM` the previous answer ``x`` (a path's warm start without a
copy in Python). A target that is not a finite rigid transform within the tolerance
(:func:`ccik._kernels.geometry.rigid_check.rigid_deviation`), or with a coordinate
farther from the base than the buffer's bound, is not solved: status :data:`NOT_RIGID`,
and the caller explains it.

Many targets (a batch): with ``I_BATCH`` = N > 0 the same entry solves the targets
``range(I_FROM, I_TO, I_STEP)`` of a batch held in two more buffers, given by their
addresses (``I_BATCH_F``, ``I_BATCH_I``; the caller keeps them alive), laid out by
:func:`batch_offsets`: float ``[targets (N, 4, 4), starts (N, 3n), x (N, 3n),
measures (N, 4), history (N, H, 3n + 1)]``, int ``[first_hit (N, T), pose_first_hit
(N, T), status (N), iterations (N)]`` (``I_HISTORY`` = H rows of history per target, or
0), with one workspace per call; the targets were checked by the caller. Each target
is solved by the same ``solve_one`` as a single target, so its result is bitwise
independent of the batch, its position in it and how the batch is chunked over threads
(:func:`ccik._threads.run_batch`: each chunk calls with its own copy of the int buffer).
The entry is ``nogil``: chunks run in parallel on Python threads, and the first batch
compiles nothing the first single solve has not.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from ccik._kernels.geometry.clearance import N_OBSTACLE
from ccik._kernels.geometry.rigid_check import rigid_deviation
from ccik._kernels.pointers import address, int_view, view
from ccik._kernels.solve.convergence import N_BOUNDS
from ccik._kernels.solve.limits import N_ACT, N_SEG
from ccik._kernels.solve.loop import solve_one
from ccik._kernels.solve.params import N_PARAMS, Settings

I_METHOD = 0
I_N = 1
I_T = 2
I_K = 3
I_START = 4
I_STATUS = 5
I_ITERATIONS = 6
I_BATCH = 7  # 0: one target; N > 0: a batch of N targets
I_FROM = 8
I_TO = 9
I_STEP = 10
I_BATCH_F = 11
I_BATCH_I = 12
I_HISTORY = 13
I_M = 14  # obstacles of the scene
I_HITS = 15  # first_hit (T), then pose_first_hit (T)

NOT_RIGID = -1

START_GIVEN = 0
START_STRAIGHT = 1
START_WARM = 2


@njit(cache=True)
def flat_offsets(n, T, K, M):
    """Offsets of the float buffer's parts: ``(thresholds, segments, matrix, bounds,
    gram, obstacles, lengths, target, start, x, measures, check, straight, workspace)``; params
    start at 0; ``check`` holds the rigid tolerance and the target's deviation (4),
    and the farthest target coordinate allowed, ``straight`` the lengths of the straight
    start (n); the workspace runs to the end of the buffer."""
    thresholds = N_PARAMS
    segments = thresholds + T * N_BOUNDS
    matrix = segments + n * N_SEG
    bounds = matrix + K * 3 * n
    gram = bounds + K * N_ACT
    obstacles = gram + K * K
    lengths = obstacles + M * N_OBSTACLE
    target = lengths + n
    start = target + 16
    x = start + 3 * n
    measures = x + 3 * n
    check = measures + 5
    straight = check + 6
    return (thresholds, segments, matrix, bounds, gram, obstacles, lengths, target, start,
            x, measures, check, straight, straight + n)


FlatLayout = namedtuple("FlatLayout", "thresholds segments matrix bounds gram obstacles "
                                      "lengths target start x measures check straight "
                                      "workspace")
"""The float buffer's offsets by name (:func:`layout`); params start at 0."""


def layout(n, T, K, M):
    """The :class:`FlatLayout` of :func:`flat_offsets` (for the Python side, which fills
    the buffer by name)."""
    return FlatLayout(*flat_offsets(n, T, K, M))


@njit(cache=True)
def batch_offsets(N, n, T, H):
    """Offsets of a batch's buffers (module doc): float ``(targets, starts, x, measures,
    history, end)``, int ``(first_hit, pose_first_hit, status, iterations, end)``."""
    starts = 16 * N
    x = starts + 3 * n * N
    measures = x + 3 * n * N
    history = measures + 4 * N
    pose_first_hit = T * N
    status = pose_first_hit + T * N
    iterations = status + N
    return ((0, starts, x, measures, history, history + N * H * (3 * n + 1)),
            (0, pose_first_hit, status, iterations, iterations + N))


@njit(cache=True, nogil=True)
def solve_flat(fbuf, ibuf, limited, paper, scene):
    """Solve the target in ``fbuf`` (layout in the module doc), or the batch's targets
    of ``ibuf``'s range; writes the answer, its measures, status, iterations and first
    hits into the buffers. ``limited``, ``paper`` and ``scene`` (None or True) choose the
    compiled variant (:mod:`ccik._kernels.solve.variants`). ``solve_one`` is inlined at its one
    call: as a dispatcher of its own, numba would optimise and emit the whole solver
    twice (for it, then for this entry that links it)."""
    n = ibuf[I_N]
    T = ibuf[I_T]
    K = ibuf[I_K]
    M = ibuf[I_M]
    th, sg, mx, bd, gr, ob, ln, tg, st, xo, ms, ck, sl, ws = flat_offsets(n, T, K, M)
    f = address(fbuf)  # views without references (pointers): ~20 ns saved per part
    i = address(ibuf)
    N = ibuf[I_BATCH]
    if N == 0:  # one target: check it, set its start
        target = view(f, tg, (4, 4))
        deviation = view(f, ck + 1, (1, 4))
        rigid_deviation(view(f, tg, (1, 4, 4)), deviation)
        if deviation[0, 0] != 0.0 or max(deviation[0, 1], deviation[0, 2],
                                         deviation[0, 3]) > fbuf[ck]:
            ibuf[I_STATUS] = NOT_RIGID
            return
        far = fbuf[ck + 5]
        if abs(target[0, 3]) > far or abs(target[1, 3]) > far or abs(target[2, 3]) > far:
            ibuf[I_STATUS] = NOT_RIGID
            return
        _start(fbuf, view(f, st, (3 * n,)), view(f, xo, (3 * n,)), ibuf[I_START], n, sl)
    settings = Settings(ibuf[I_METHOD], view(f, 0, (th,)), view(f, th, (T, N_BOUNDS)),
                        view(f, sg, (n, N_SEG)), view(f, mx, (K, 3 * n)),
                        view(f, bd, (K, N_ACT)), view(f, gr, (K, K)),
                        view(f, ob, (M, N_OBSTACLE)))
    H = ibuf[I_HISTORY]
    W = 3 * n + 1
    (btg, bs0, bxo, bme, bhi, _), (bfh, bph, bst, bit, _) = batch_offsets(N, n, T, H)
    b = np.uint64(ibuf[I_BATCH_F])
    bi = np.uint64(ibuf[I_BATCH_I])
    size = fbuf.shape[0] - ws
    scratch = np.empty(size if N > 0 else 0)  # a batch's chunk: a workspace of its own
    lengths = view(f, ln, (n,))
    first, stop, step = (ibuf[I_FROM], ibuf[I_TO], ibuf[I_STEP]) if N > 0 else (0, 1, 1)
    for t in range(first, stop, step):
        if N > 0:
            target = view(b, btg + 16 * t, (4, 4))
            x0 = view(b, bs0 + 3 * n * t, (3 * n,))
            x = view(b, bxo + 3 * n * t, (3 * n,))
            hits = int_view(bi, bfh + T * t, (T,))
            pose_hits = int_view(bi, bph + T * t, (T,))
            history = view(b, bhi + t * H * W, (H, W)) if H > 0 else view(f, 0, (0, W))
            work = view(address(scratch), 0, (size,))
        else:
            target = view(f, tg, (4, 4))
            x0 = view(f, st, (3 * n,))
            x = view(f, xo, (3 * n,))
            hits = int_view(i, I_HITS, (T,))
            pose_hits = int_view(i, I_HITS + T, (T,))
            history = view(f, 0, (0, W))
            work = view(f, ws, (size,))
        code, it, err, lerr, pos, rot = solve_one(settings, lengths, target, x0, x, hits,
                                                  pose_hits, history, work, limited, paper,
                                                  scene)
        if N > 0:
            int_view(bi, bst, (N,))[t] = code
            int_view(bi, bit, (N,))[t] = it
            out = view(b, bme + 4 * t, (4,))
        else:
            ibuf[I_STATUS] = code
            ibuf[I_ITERATIONS] = it
            out = view(f, ms, (4,))
            bending = 0.0
            for j in range(n):
                bending = max(bending, abs(x[j] * x[2 * n + j]))
            fbuf[ms + 4] = bending
        out[0] = err
        out[1] = lerr
        out[2] = pos
        out[3] = rot


@njit(cache=True, inline="always")
def _start(fbuf, x0, x, mode, n, straight):
    """The single target's start ``x0`` of start ``mode`` (module doc); ``x`` the previous
    answer, ``fbuf[straight:]`` the straight start's lengths."""
    if mode == START_WARM:
        for j in range(3 * n):
            x0[j] = x[j]
    elif mode == START_STRAIGHT:
        for j in range(2 * n):
            x0[j] = 0.0
        for j in range(n):
            x0[2 * n + j] = fbuf[straight + j]
