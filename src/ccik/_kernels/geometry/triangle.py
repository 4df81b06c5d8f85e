"""Exact distances from points and straight segments to a triangle, and the solid angle
a triangle subtends (the winding number of a closed mesh is their sum over 4 pi).

A triangle is a row of floats: ``row[a:a + 9]`` its corners ``A, B, C`` (3 each) from
index ``a`` (:data:`CORNERS`); the callers' rows keep the kind at 0.
"""

import math

from numba import njit

from ccik._kernels.geometry.distance import segment_segment

CORNERS = 1


@njit(cache=True)
def point_triangle(p0, p1, p2, row, out):
    """The squared distance from the point ``p`` to the triangle ``row`` and its closest
    point into ``out`` (3,), by the Voronoi regions of its corners, edges and face
    (Ericson, Real-Time Collision Detection, 5.1.5)."""
    a0, a1, a2 = row[CORNERS], row[CORNERS + 1], row[CORNERS + 2]
    ab0, ab1, ab2 = row[CORNERS + 3] - a0, row[CORNERS + 4] - a1, row[CORNERS + 5] - a2
    ac0, ac1, ac2 = row[CORNERS + 6] - a0, row[CORNERS + 7] - a1, row[CORNERS + 8] - a2
    ap0, ap1, ap2 = p0 - a0, p1 - a1, p2 - a2
    d1 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2
    d2 = ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    v = -1.0
    w = -1.0
    if d1 <= 0.0 and d2 <= 0.0:
        v, w = 0.0, 0.0  # corner A
    if v < 0.0:
        bp0, bp1, bp2 = ap0 - ab0, ap1 - ab1, ap2 - ab2
        d3 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2
        d4 = ac0 * bp0 + ac1 * bp1 + ac2 * bp2
        cp0, cp1, cp2 = ap0 - ac0, ap1 - ac1, ap2 - ac2
        d5 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2
        d6 = ac0 * cp0 + ac1 * cp1 + ac2 * cp2
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            v, w = 1.0, 0.0  # corner B
        elif d6 >= 0.0 and d5 <= d6:
            v, w = 0.0, 1.0  # corner C
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            v, w = d1 / (d1 - d3), 0.0  # edge AB
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            v, w = 0.0, d2 / (d2 - d6)  # edge AC
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            w = (d4 - d3) / ((d4 - d3) + (d5 - d6))  # edge BC
            v = 1.0 - w
        else:
            total = va + vb + vc
            if total > 0.0:
                v, w = vb / total, vc / total  # the face
            else:  # a degenerate triangle (ccik.Mesh drops them): corner A
                v, w = 0.0, 0.0
    out[0] = a0 + v * ab0 + w * ac0
    out[1] = a1 + v * ab1 + w * ac1
    out[2] = a2 + v * ab2 + w * ac2
    e0, e1, e2 = p0 - out[0], p1 - out[1], p2 - out[2]
    return e0 * e0 + e1 * e1 + e2 * e2


@njit(cache=True, inline="always")
def _on_face(X, row, n0, n1, n2):
    """Whether the point ``X`` of the triangle's plane (normal ``n``) lies on its face:
    on the inner side of all three edges."""
    for edge in range(3):
        first = CORNERS + 3 * edge
        second = CORNERS + 3 * ((edge + 1) % 3)
        e0 = row[second] - row[first]
        e1 = row[second + 1] - row[first + 1]
        e2 = row[second + 2] - row[first + 2]
        w0 = X[0] - row[first]
        w1 = X[1] - row[first + 1]
        w2 = X[2] - row[first + 2]
        side = (n0 * (e1 * w2 - e2 * w1) + n1 * (e2 * w0 - e0 * w2)
                + n2 * (e0 * w1 - e1 * w0))
        if side < 0.0:
            return False
    return True


@njit(cache=True)
def segment_triangle(P, Q, row, A, B, X):
    """``(distance, u)``: the distance between the segment PQ (3,) each and the triangle
    ``row``, and the fraction along PQ of a closest point; exact. A segment that pierces
    the face is at distance 0; otherwise a closest pair has an end of PQ against the
    triangle or a point of PQ against one of its edges. ``A``, ``B``, ``X`` (3,) scratch."""
    a0, a1, a2 = row[CORNERS], row[CORNERS + 1], row[CORNERS + 2]
    ab0, ab1, ab2 = row[CORNERS + 3] - a0, row[CORNERS + 4] - a1, row[CORNERS + 5] - a2
    ac0, ac1, ac2 = row[CORNERS + 6] - a0, row[CORNERS + 7] - a1, row[CORNERS + 8] - a2
    n0 = ab1 * ac2 - ab2 * ac1
    n1 = ab2 * ac0 - ab0 * ac2
    n2 = ab0 * ac1 - ab1 * ac0
    hp = n0 * (P[0] - a0) + n1 * (P[1] - a1) + n2 * (P[2] - a2)
    hq = n0 * (Q[0] - a0) + n1 * (Q[1] - a1) + n2 * (Q[2] - a2)
    if (hp <= 0.0 <= hq or hq <= 0.0 <= hp) and hp != hq:
        u = hp / (hp - hq)
        for i in range(3):
            X[i] = P[i] + u * (Q[i] - P[i])
        if _on_face(X, row, n0, n1, n2):
            return 0.0, u
    best = math.sqrt(point_triangle(P[0], P[1], P[2], row, X))
    u = 0.0
    dq = math.sqrt(point_triangle(Q[0], Q[1], Q[2], row, X))
    if dq < best:
        best, u = dq, 1.0
    for edge in range(3):
        first = CORNERS + 3 * edge
        second = CORNERS + 3 * ((edge + 1) % 3)
        for i in range(3):
            A[i] = row[first + i]
            B[i] = row[second + i]
        d, f = segment_segment(P, Q, A, B)
        if d < best:
            best, u = d, f
    return best, u


@njit(cache=True)
def solid_angle(p0, p1, p2, row):
    """The signed solid angle the triangle ``row`` subtends at ``p``: positive when its
    corners run anticlockwise seen from ``p`` (Van Oosterom and Strackee 1983)."""
    x0, x1, x2 = row[CORNERS] - p0, row[CORNERS + 1] - p1, row[CORNERS + 2] - p2
    y0, y1, y2 = row[CORNERS + 3] - p0, row[CORNERS + 4] - p1, row[CORNERS + 5] - p2
    z0, z1, z2 = row[CORNERS + 6] - p0, row[CORNERS + 7] - p1, row[CORNERS + 8] - p2
    lx = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    ly = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    lz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    det = (x0 * (y1 * z2 - y2 * z1) - x1 * (y0 * z2 - y2 * z0) + x2 * (y0 * z1 - y1 * z0))
    den = (lx * ly * lz + (x0 * y0 + x1 * y1 + x2 * y2) * lz
           + (x0 * z0 + x1 * z1 + x2 * z2) * ly + (y0 * z0 + y1 * z1 + y2 * z2) * lx)
    return 2.0 * math.atan2(det, den)
