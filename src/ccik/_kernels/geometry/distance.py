"""Exact distances between points and straight segments (the chords of the arcs, the
axes of capsules, the edges of triangles), and from a segment to a box."""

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


@njit(cache=True)
def segment_box(p0, p1, p2, d0, d1, d2, h0, h1, h2, W):
    """``(signed distance, u)``: the smallest signed distance from the segment
    ``p + u d`` (0 <= u <= 1; box coordinates) to the box ``|x_k| <= h_k`` (negative
    inside) and the fraction ``u`` where it is attained; exact to rounding. ``W`` (6,)
    is scratch.

    Outside, the squared distance ``f(u) = sum_k max(|p_k + u d_k| - h_k, 0)^2`` is
    convex and quadratic between the fractions where a coordinate crosses a face's
    plane (at most six): its minimum is the smallest of each piece's clamped minimiser.
    If that is zero the segment reaches the box, whose signed distance inside is the
    largest of the six affine ``+-(p_k + u d_k) - h_k``: convex and piecewise linear, so
    least at an end or where two of them cross."""
    p = (p0, p1, p2)
    d = (d0, d1, d2)
    h = (h0, h1, h2)
    count = 0
    for k in range(3):
        if d[k] != 0.0:
            for side in (-1.0, 1.0):
                u = (side * h[k] - p[k]) / d[k]
                if 0.0 < u < 1.0:  # sorted in as it comes
                    at = count
                    while at > 0 and W[at - 1] > u:
                        W[at] = W[at - 1]
                        at -= 1
                    W[at] = u
                    count += 1
    best = math.inf
    best_u = 0.0
    a = 0.0
    for piece in range(count + 1):
        b = W[piece] if piece < count else 1.0
        mid = 0.5 * (a + b)
        aa = 0.0
        ab = 0.0
        for k in range(3):  # the coordinates outside on this piece: (alpha + u beta)^2
            q = p[k] + mid * d[k]
            if q > h[k]:
                aa += d[k] * d[k]
                ab += (p[k] - h[k]) * d[k]
            elif q < -h[k]:
                aa += d[k] * d[k]
                ab += (p[k] + h[k]) * d[k]
        u = min(b, max(a, -ab / aa)) if aa > 0.0 else mid  # aa = 0: constant
        f = 0.0
        for k in range(3):
            e = abs(p[k] + u * d[k]) - h[k]
            if e > 0.0:
                f += e * e
        if f < best:
            best, best_u = f, u
        a = b
    if best > 0.0:
        return math.sqrt(best), best_u
    best = math.inf  # it reaches the box: its deepest point
    for end in (0.0, 1.0):
        g = -math.inf
        for k in range(3):
            g = max(g, abs(p[k] + end * d[k]) - h[k])
        if g < best:
            best, best_u = g, end
    for i in range(6):  # piece i: s_i (p_k + u d_k) - h_k, k = i // 2, s_i = -1, +1
        ki, si = i // 2, 2.0 * (i % 2) - 1.0
        for j in range(i + 1, 6):
            kj, sj = j // 2, 2.0 * (j % 2) - 1.0
            slope = si * d[ki] - sj * d[kj]
            if slope == 0.0:
                continue
            u = ((h[ki] - h[kj]) - (si * p[ki] - sj * p[kj])) / slope
            if not 0.0 < u < 1.0:
                continue
            g = -math.inf
            for k in range(3):
                g = max(g, abs(p[k] + u * d[k]) - h[k])
            if g < best:
                best, best_u = g, u
    return best, best_u
