"""Signed distances from a segment's circular arc to convex obstacles.

A segment of curvature ``kappa`` and length ``l`` is the arc
``c(s) = x(s) b + z(s) t`` (``0 <= s <= l``) from its base ``o``, with ``b`` the
bending direction, ``t`` the tangent at the base, ``x(s) = (1 - cos kappa s) / kappa``
and ``z(s) = sin(kappa s) / kappa`` (:func:`arc_point`: exact through kappa = 0). A
point is described in the segment's frame ``(b, a, t)`` (``a = t x b``) by its
coordinates ``(qx, qy, qz)``.

Obstacles are rows of :data:`N_OBSTACLE` floats (:data:`KIND` first):

- a sphere: centre (3), radius; a capsule: end points a, b (3 each), radius;
- an oriented box: centre (3), half extents (3), rotation (9, row major: its columns
  are the box's axes);
- a half-space: a point on its plane (3), the unit normal pointing to the free side.

The signed distance of a point to an obstacle is negative inside it. The distance from
an arc to a sphere or a half-space is in closed form (:func:`point_arc`,
:func:`plane_arc`). For a capsule or a box (signed distance functions that are convex
and 1-Lipschitz) the arc is cut into pieces, each replaced by its chord: the chord lies
within the piece's sagitta ``(1 - cos(kappa w / 2)) / |kappa|`` of the arc (w the
piece's length) and the arc within it of the chord, so the piece's distance lies
within the sagitta of the chord's, computed exactly (a capsule: two segments). A box
bounds a piece tighter (:func:`_piece_box`: the chord moved to the middle of the piece's
sagitta, against the box grown along each axis by that axis' share of the half
sagitta; exact where the piece's plane is parallel to the nearest face, which the
sagitta's bound is not, however short the piece), each by
:func:`ccik._kernels.geometry.distance.segment_box`. A branch and bound halves the
pieces whose lower bound may beat the best distance found at an arc point until the two
agree to ``tol``: the result is never more than ``tol`` above the true distance (to
rounding) and never below it.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.distance import point_segment, segment_box, segment_segment
from ccik._kernels.geometry.mesh import (
    CLOSED,
    COUNT,
    inside,
    listed_point,
    mesh_point,
    mesh_segment,
    mesh_triangles,
    near_triangles,
)

KIND = 0
SPHERE = 0
CAPSULE = 1
BOX = 2
HALF_SPACE = 3
MESH = 4
TRIANGLE = 5
N_OBSTACLE = 16

TWO_PI = 2.0 * math.pi
PIECE_ANGLE = math.pi / 4  # the largest bending angle of a first piece
FIRST_PIECES = 4  # the fewest first pieces of an arc
LIST_LEVELS = 24  # a mesh's triangles are narrowed down to pieces this many halvings deep
MAX_DEPTH = 200  # halvings of a piece at most (its length reaches rounding long before)


@njit(cache=True, inline="always")
def _sinc(u):
    if abs(u) < 1e-4:
        return 1.0 - u * u / 6.0
    return math.sin(u) / u


@njit(cache=True)
def arc_point(kappa, s):
    """``(x(s), z(s))``: the point at arc length ``s`` in the bending plane."""
    h = 0.5 * kappa * s
    sh = _sinc(h)
    return s * h * sh * sh, s * _sinc(kappa * s)


@njit(cache=True)
def point_arc(qx, qy, qz, kappa, length):
    """``(distance, s)``: the distance from the point ``(qx, qy, qz)`` (segment frame)
    to the arc and the arc length of its closest point, in closed form. The closest
    point of the whole circle lies in the direction of the point's projection from the
    circle's centre ``b / kappa``; if that angle is off the arc, the nearest end is
    closest (the distance grows with the angle from it up to pi)."""
    if kappa == 0.0:
        s = qz
    else:
        t = math.atan2(kappa * qz, 1.0 - kappa * qx)
        if kappa > 0.0 and t < 0.0:
            t += TWO_PI
        elif kappa < 0.0 and t > 0.0:
            t -= TWO_PI
        s = t / kappa
    if 0.0 <= s <= length:
        rho = math.hypot(1.0 - kappa * qx, kappa * qz)
        # |q - centre| - 1/|kappa| in the plane, without cancellation as kappa -> 0
        dp = (kappa * (qx * qx + qz * qz) - 2.0 * qx) / (rho + 1.0)
        return math.sqrt(qy * qy + dp * dp), s
    d0 = math.sqrt(qx * qx + qy * qy + qz * qz)
    x1, z1 = arc_point(kappa, length)
    d1 = math.sqrt((qx - x1) ** 2 + qy * qy + (qz - z1) ** 2)
    if d0 <= d1:
        return d0, 0.0
    return d1, length


@njit(cache=True)
def plane_arc(h0, mb, mz, kappa, length):
    """``(smallest value, s)`` of ``h0 + mb x(s) + mz z(s)`` over the arc: the signed
    distance to a plane whose unit normal has components ``mb``, ``mz`` along b and t
    and on which the base lies at ``h0``. Its derivative ``mb sin + mz cos`` of
    ``kappa s`` vanishes at a minimum where ``kappa s = atan2(-mz, mb)`` (mod 2 pi,
    mirrored for kappa < 0)."""
    best = h0
    best_s = 0.0
    x1, z1 = arc_point(kappa, length)
    end = h0 + mb * x1 + mz * z1
    if end < best:
        best, best_s = end, length
    if kappa != 0.0:
        k = abs(kappa)
        b = mb if kappa > 0.0 else -mb  # x(s) is odd in kappa, z(s) even
        t = math.atan2(-mz, b)
        if t < 0.0:
            t += TWO_PI
        if t <= k * length:
            s = t / k
            x, z = arc_point(kappa, s)
            v = h0 + mb * x + mz * z
            if v < best:
                best, best_s = v, s
    return best, best_s


@njit(cache=True, inline="always")
def _local(q0, q1, q2, frame):
    """Coordinates in the segment frame ``frame`` (4, 3) = (origin, b, a, t)."""
    d0 = q0 - frame[0, 0]
    d1 = q1 - frame[0, 1]
    d2 = q2 - frame[0, 2]
    return (d0 * frame[1, 0] + d1 * frame[1, 1] + d2 * frame[1, 2],
            d0 * frame[2, 0] + d1 * frame[2, 1] + d2 * frame[2, 2],
            d0 * frame[3, 0] + d1 * frame[3, 1] + d2 * frame[3, 2])


@njit(cache=True)
def arc_world(frame, kappa, s, out):
    """The arc's point at arc length ``s`` in the world frame into ``out`` (3,)."""
    x, z = arc_point(kappa, s)
    for i in range(3):
        out[i] = frame[0, i] + x * frame[1, i] + z * frame[3, i]


@njit(cache=True)
def point_sdf(row, p0, p1, p2):
    """The signed distance of a world point to a capsule or box row."""
    if row[KIND] == CAPSULE:
        return point_segment(p0, p1, p2, row[1], row[2], row[3], row[4], row[5],
                              row[6]) - row[7]
    # box: in its frame, |p| - h per axis
    d0 = p0 - row[1]
    d1 = p1 - row[2]
    d2 = p2 - row[3]
    outside = 0.0
    inside = -math.inf
    for k in range(3):
        local = d0 * row[7 + k] + d1 * row[10 + k] + d2 * row[13 + k]
        e = abs(local) - row[4 + k]
        if e > 0.0:
            outside += e * e
        if e > inside:
            inside = e
    if outside > 0.0:
        return math.sqrt(outside)
    return inside


@njit(cache=True)
def _piece_box(row, P, Q, X, W):
    """``(lower bound, u)`` of the signed distance from the box ``row`` to an arc piece
    with ends P, Q and middle point X (its angle at most pi), ``u`` the fraction along
    the chord of the bound's closest point. Every point of the piece is ``c(u) + t o``
    (``c`` the chord, ``o = X - (P + Q) / 2`` the sagitta's vector, 0 <= t <= 1), so it
    lies within ``|o . e_k| / 2`` along each box axis ``e_k`` of the chord moved by
    ``o / 2``; a box's signed distance does not decrease with each coordinate's excess
    ``|x_k| - h_k``, so the moved chord's distance to the box grown by those half
    widths bounds the piece's below. Exact where the piece's plane is parallel to the
    nearest face (no growth across it), where the sagitta's bound is not."""
    o0 = X[0] - 0.5 * (P[0] + Q[0])
    o1 = X[1] - 0.5 * (P[1] + Q[1])
    o2 = X[2] - 0.5 * (P[2] + Q[2])
    c0, c1, c2 = P[0] + 0.5 * o0 - row[1], P[1] + 0.5 * o1 - row[2], P[2] + 0.5 * o2 - row[3]
    e0, e1, e2 = Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]
    return segment_box(c0 * row[7] + c1 * row[10] + c2 * row[13],
                       c0 * row[8] + c1 * row[11] + c2 * row[14],
                       c0 * row[9] + c1 * row[12] + c2 * row[15],
                       e0 * row[7] + e1 * row[10] + e2 * row[13],
                       e0 * row[8] + e1 * row[11] + e2 * row[14],
                       e0 * row[9] + e1 * row[12] + e2 * row[15],
                       row[4] + 0.5 * abs(o0 * row[7] + o1 * row[10] + o2 * row[13]),
                       row[5] + 0.5 * abs(o0 * row[8] + o1 * row[11] + o2 * row[14]),
                       row[6] + 0.5 * abs(o0 * row[9] + o1 * row[12] + o2 * row[15]), W)


@njit(cache=True)
def _chord(row, P, Q, A, B, W):
    """The signed distance from a capsule to the segment PQ (exact), and the fraction
    of its closest point."""
    d, u = segment_segment(P, Q, A, B)
    return d - row[7], u


@njit(cache=True)
def convex_arc(obstacles, j, frame, kappa, length, tol):
    """``(distance, s)`` from the arc (segment frame ``frame`` (4, 3)) to the capsule or
    box of row ``j`` (to the surface of the mesh whose header it is), at most ``tol``
    above the true distance and never below it, and the arc length of the point where it
    is attained (branch and bound over chords). For a mesh, each piece that is split
    hands its halves the triangles that may come nearer it (the ball of half its length
    around its middle) than the best distance so far, and a chord skips the triangles
    that cannot change whether its piece is kept."""
    row = obstacles[j]
    mesh = row[KIND] == MESH
    box = row[KIND] == BOX
    # past one turn the arc repeats its points: its first turn is the whole set
    span = length if abs(kappa) * length <= TWO_PI else TWO_PI / abs(kappa)
    first = max(FIRST_PIECES, math.ceil(abs(kappa) * span / PIECE_ANGLE))
    cap = first + MAX_DEPTH + 2
    lo = np.empty(cap)
    hi = np.empty(cap)
    depth = np.empty(cap, dtype=np.int64)
    top = 0
    for k in range(first - 1, -1, -1):
        lo[top] = span * k / first
        hi[top] = span * (k + 1) / first
        depth[top] = 0
        top += 1
    P = np.empty(3)
    Q = np.empty(3)
    X = np.empty(3)
    A = np.empty(3)
    B = np.empty(3)
    Y = np.empty(3)
    W = np.empty(6)
    for i in range(3):
        A[i] = row[1 + i]
        B[i] = row[4 + i]
    best = math.inf
    best_s = 0.0
    T = int(row[COUNT]) if mesh else 0
    lists = np.empty((LIST_LEVELS + 1, T), dtype=np.int64)  # the triangles of each level
    counts = np.zeros(LIST_LEVELS + 1, dtype=np.int64)
    if mesh:
        everything = mesh_triangles(obstacles, j, lists[LIST_LEVELS])
        for s in (0.0, 0.5 * span, span):
            arc_world(frame, kappa, s, X)
            value = listed_point(obstacles, lists[LIST_LEVELS], everything, X[0], X[1],
                                 X[2], Y)
            if value < best:
                best, best_s = value, s
        arc_world(frame, kappa, 0.5 * span, X)
        counts[0] = near_triangles(obstacles, lists[LIST_LEVELS], everything, X[0], X[1],
                                   X[2], 0.5 * span, best, lists[0])
    while top > 0:
        top -= 1
        a, b, level = lo[top], hi[top], depth[top]
        arc_world(frame, kappa, a, P)
        arc_world(frame, kappa, b, Q)
        w = b - a
        c = 0.25 * kappa * w
        sag = 0.125 * abs(kappa) * w * w * _sinc(c) ** 2
        here = min(level, LIST_LEVELS)
        if mesh:
            lower, u = mesh_segment(obstacles, lists[here], counts[here], P, Q,
                                    best - tol + sag, A, B, Y)
        elif box:  # the piece's own bound: no sagitta to take off
            arc_world(frame, kappa, 0.5 * (a + b), X)
            lower, u = _piece_box(row, P, Q, X, W)
            sag = 0.0
        else:
            lower, u = _chord(row, P, Q, A, B, W)
        if lower - sag >= best - tol:
            continue
        # an arc point: the one closest to the chord's best point, on this piece
        for i in range(3):
            X[i] = P[i] + u * (Q[i] - P[i])
        qx, qy, qz = _local(X[0], X[1], X[2], frame)
        _, s = point_arc(qx, qy, qz, kappa, span)
        s = min(b, max(a, s))
        arc_world(frame, kappa, s, X)
        if mesh:
            value = listed_point(obstacles, lists[here], counts[here], X[0], X[1], X[2], Y)
        else:
            value = point_sdf(row, X[0], X[1], X[2])
        if value < best:
            best, best_s = value, s
        if lower - sag < best - tol and level < MAX_DEPTH and top + 2 <= cap:
            m = 0.5 * (a + b)
            if a < m < b:
                lo[top], hi[top], depth[top] = m, b, level + 1
                lo[top + 1], hi[top + 1], depth[top + 1] = a, m, level + 1
                top += 2
                if mesh and level < LIST_LEVELS:  # the halves' triangles
                    arc_world(frame, kappa, m, X)
                    counts[level + 1] = near_triangles(obstacles, lists[level],
                                                       counts[level], X[0], X[1], X[2],
                                                       0.5 * w, best, lists[level + 1])
    return best, best_s


@njit(cache=True)
def segment_frame(R, p, phi, frame):
    """The segment frame (4, 3) = (origin, b, a, t) of a segment with base frame
    ``R`` (3, 3), ``p`` (3,) and bending-plane angle ``phi``."""
    c = math.cos(phi)
    s = math.sin(phi)
    for i in range(3):
        frame[0, i] = p[i]
        frame[1, i] = R[i, 0] * c + R[i, 1] * s
        frame[2, i] = -R[i, 0] * s + R[i, 1] * c
        frame[3, i] = R[i, 2]


@njit(cache=True)
def arc_obstacle(obstacles, j, frame, kappa, length, tol):
    """``(signed distance, s)`` from the arc (its frame ``frame``) to the obstacle of
    row ``j`` (a sphere, capsule, box, half-space or a mesh's header; not a triangle
    row): the backbone's distance (a body radius is subtracted by the caller). For a
    mesh, the distance to its surface, negated when the arc lies inside a closed mesh
    without touching it; an arc within ``tol`` of the surface (touching or crossing it)
    gets a value in [0, tol] (:func:`mesh_depth` measures how deep it goes)."""
    row = obstacles[j]
    kind = row[KIND]
    if kind == SPHERE:
        qx, qy, qz = _local(row[1], row[2], row[3], frame)
        d, s = point_arc(qx, qy, qz, kappa, length)
        return d - row[4], s
    if kind == HALF_SPACE:
        n0, n1, n2 = row[4], row[5], row[6]
        h0 = ((frame[0, 0] - row[1]) * n0 + (frame[0, 1] - row[2]) * n1
              + (frame[0, 2] - row[3]) * n2)
        mb = frame[1, 0] * n0 + frame[1, 1] * n1 + frame[1, 2] * n2
        mz = frame[3, 0] * n0 + frame[3, 1] * n1 + frame[3, 2] * n2
        return plane_arc(h0, mb, mz, kappa, length)
    d, s = convex_arc(obstacles, j, frame, kappa, length, tol)
    if kind == MESH and d > tol and row[CLOSED] != 0.0:
        x, z = arc_point(kappa, s)
        if inside(obstacles, j, frame[0, 0] + x * frame[1, 0] + z * frame[3, 0],
                  frame[0, 1] + x * frame[1, 1] + z * frame[3, 1],
                  frame[0, 2] + x * frame[1, 2] + z * frame[3, 2]):
            d = -d
    return d, s


@njit(cache=True)
def mesh_depth(obstacles, j, frame, kappa, length, tol):
    """``(depth, s)``: how deep the arc goes into the closed mesh whose header is row
    ``j``, the largest distance to its surface of an arc point inside it (0 if none, and
    for an open mesh), at most ``tol`` below the truth, and the arc length where it is
    found. The depth along the arc is 1-Lipschitz in arc length, so a piece of length
    ``w`` goes at most ``w / 2`` deeper than its midpoint (branch and bound)."""
    span = length if abs(kappa) * length <= TWO_PI else TWO_PI / abs(kappa)
    cap = FIRST_PIECES + MAX_DEPTH + 2
    lo = np.empty(cap)
    hi = np.empty(cap)
    depth = np.empty(cap, dtype=np.int64)
    top = 0
    for k in range(FIRST_PIECES - 1, -1, -1):
        lo[top] = span * k / FIRST_PIECES
        hi[top] = span * (k + 1) / FIRST_PIECES
        depth[top] = 0
        top += 1
    X = np.empty(3)
    Y = np.empty(3)
    Z = np.empty(3)
    best = 0.0
    best_s = 0.0
    if obstacles[j, CLOSED] == 0.0:
        return best, best_s
    while top > 0:
        top -= 1
        a, b, level = lo[top], hi[top], depth[top]
        m = 0.5 * (a + b)
        arc_world(frame, kappa, m, X)
        value = 0.0
        if inside(obstacles, j, X[0], X[1], X[2]):
            value, _ = mesh_point(obstacles, j, X[0], X[1], X[2], Y, Z)
        if value > best:
            best, best_s = value, m
        if (value + 0.5 * (b - a) > best + tol and level < MAX_DEPTH and top + 2 <= cap
                and a < m < b):
            lo[top], hi[top], depth[top] = m, b, level + 1
            lo[top + 1], hi[top + 1], depth[top + 1] = a, m, level + 1
            top += 2
    return best, best_s
