"""Exact distances between points and straight segments (the chords of the arcs, the
axes of capsules, the edges of triangles)."""

import math

from numba import njit


@njit(cache=True)
def point_segment(p0, p1, p2, a0, a1, a2, b0, b1, b2):
    """The distance from the point ``p`` to the segment ``ab`` (scalars)."""
    e0, e1, e2 = b0 - a0, b1 - a1, b2 - a2
    w0, w1, w2 = p0 - a0, p1 - a1, p2 - a2
    ee = e0 * e0 + e1 * e1 + e2 * e2
    u = 0.0
    if ee > 0.0:
        u = min(1.0, max(0.0, (w0 * e0 + w1 * e1 + w2 * e2) / ee))
    return math.sqrt((w0 - u * e0) ** 2 + (w1 - u * e1) ** 2 + (w2 - u * e2) ** 2)


@njit(cache=True)
def segment_segment(P, Q, A, B):
    """``(distance, u)``: the distance between the segments PQ and AB (3,) each and the
    fraction along PQ of a closest point; exact (the clamped minimiser of a convex
    quadratic in the two fractions: the optimum of each given the other, clamped)."""
    d10, d11, d12 = Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]
    d20, d21, d22 = B[0] - A[0], B[1] - A[1], B[2] - A[2]
    r0, r1, r2 = P[0] - A[0], P[1] - A[1], P[2] - A[2]
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    f = d20 * r0 + d21 * r1 + d22 * r2
    if a <= 0.0 and e <= 0.0:
        u = 0.0
        v = 0.0
    elif a <= 0.0:
        u = 0.0
        v = min(1.0, max(0.0, f / e))
    else:
        c = d10 * r0 + d11 * r1 + d12 * r2
        if e <= 0.0:
            v = 0.0
            u = min(1.0, max(0.0, -c / a))
        else:
            b = d10 * d20 + d11 * d21 + d12 * d22
            denom = a * e - b * b
            u = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > 0.0 else 0.0
            v = (b * u + f) / e
            if v < 0.0:
                v = 0.0
                u = min(1.0, max(0.0, -c / a))
            elif v > 1.0:
                v = 1.0
                u = min(1.0, max(0.0, (b - c) / a))
    g0 = r0 + u * d10 - v * d20
    g1 = r1 + u * d11 - v * d21
    g2 = r2 + u * d12 - v * d22
    return math.sqrt(g0 * g0 + g1 * g1 + g2 * g2), u
