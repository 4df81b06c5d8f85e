"""Triangle meshes among the obstacle rows: distances to their surface and whether a
point lies inside.

A mesh is a header row followed by one row per triangle in the obstacles array (rows of
:data:`ccik._kernels.geometry.clearance.N_OBSTACLE` floats). The header holds the number
of triangles (:data:`COUNT`), a ball holding the whole mesh (:data:`CENTRE`,
:data:`BOUND`) and whether the mesh is closed (:data:`CLOSED`: watertight with its faces
wound anticlockwise seen from outside, so it has an inside). A triangle row holds its
corners (:data:`ccik._kernels.geometry.triangle.CORNERS`) and a ball holding it
(:data:`TRIANGLE_CENTRE`, :data:`TRIANGLE_BOUND`), by which a triangle that cannot beat
the nearest one found so far is skipped. Every query is exact: the minimum over the
triangles of exact point- or segment-triangle distances.
"""

import math

from numba import njit

from ccik._kernels.geometry.distance import point_segment
from ccik._kernels.geometry.triangle import point_triangle, segment_triangle, solid_angle

COUNT = 1
CENTRE = 2
BOUND = 5
CLOSED = 6
TRIANGLE_CENTRE = 10
TRIANGLE_BOUND = 13

FOUR_PI = 4.0 * math.pi


@njit(cache=True, inline="always")
def _closer(obstacles, t, p0, p1, p2, best, scratch):
    """The distance from ``p`` to triangle row ``t`` if it may beat ``best`` (its nearest
    point into ``scratch``), else inf."""
    row = obstacles[t]
    c0 = p0 - row[TRIANGLE_CENTRE]
    c1 = p1 - row[TRIANGLE_CENTRE + 1]
    c2 = p2 - row[TRIANGLE_CENTRE + 2]
    if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - row[TRIANGLE_BOUND] >= best:
        return math.inf
    return math.sqrt(point_triangle(p0, p1, p2, row, scratch))


@njit(cache=True)
def mesh_point(obstacles, j, p0, p1, p2, closest, scratch):
    """``(distance, row)``: the distance from the point ``p`` to the surface of the mesh
    whose header is row ``j``, and the row of a nearest triangle; its nearest point into
    ``closest`` (3,) (``scratch`` (3,))."""
    best = math.inf
    best_row = j + 1
    for t in range(j + 1, j + 1 + int(obstacles[j, COUNT])):
        d = _closer(obstacles, t, p0, p1, p2, best, scratch)
        if d < best:
            best, best_row = d, t
            closest[0], closest[1], closest[2] = scratch[0], scratch[1], scratch[2]
    return best, best_row


@njit(cache=True)
def listed_point(obstacles, rows, count, p0, p1, p2, scratch):
    """The distance from the point ``p`` to the nearest of the triangle rows
    ``rows[:count]`` (``scratch`` (3,))."""
    best = math.inf
    for i in range(count):
        best = min(best, _closer(obstacles, rows[i], p0, p1, p2, best, scratch))
    return best


@njit(cache=True)
def mesh_triangles(obstacles, j, out):
    """The triangle rows of the mesh whose header is row ``j`` into ``out``; how many."""
    count = int(obstacles[j, COUNT])
    for i in range(count):
        out[i] = j + 1 + i
    return count


@njit(cache=True)
def near_triangles(obstacles, rows, count, m0, m1, m2, reach, most, out):
    """Of the triangle rows ``rows[:count]``, those that may come within ``most`` of a
    point within ``reach`` of ``m`` (a ball's centre and radius), into ``out``; returns
    how many."""
    found = 0
    for i in range(count):
        row = obstacles[rows[i]]
        c0 = m0 - row[TRIANGLE_CENTRE]
        c1 = m1 - row[TRIANGLE_CENTRE + 1]
        c2 = m2 - row[TRIANGLE_CENTRE + 2]
        if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - row[TRIANGLE_BOUND] - reach <= most:
            out[found] = rows[i]
            found += 1
    return found


@njit(cache=True)
def mesh_segment(obstacles, rows, count, P, Q, cutoff, A, B, X):
    """``(distance, u)``: the distance between the segment PQ and the triangles
    ``rows[:count]`` of a mesh, and the fraction along PQ of a closest point; a distance
    of ``cutoff`` or more may be returned as ``cutoff`` (its triangles skipped). ``A``,
    ``B``, ``X`` (3,) scratch."""
    best = cutoff
    u = 0.0
    for i in range(count):
        row = obstacles[rows[i]]
        reach = point_segment(row[TRIANGLE_CENTRE], row[TRIANGLE_CENTRE + 1],
                              row[TRIANGLE_CENTRE + 2], P[0], P[1], P[2], Q[0], Q[1], Q[2])
        if reach - row[TRIANGLE_BOUND] >= best:
            continue
        d, f = segment_triangle(P, Q, row, A, B, X)
        if d < best:
            best, u = d, f
    return best, u


@njit(cache=True)
def inside(obstacles, j, p0, p1, p2):
    """Whether the point ``p`` lies inside the closed mesh whose header is row ``j``
    (never, for an open one): its winding number, the solid angles of the faces summed
    over 4 pi, is 1 inside and 0 outside."""
    if obstacles[j, CLOSED] == 0.0:
        return False
    c0 = p0 - obstacles[j, CENTRE]
    c1 = p1 - obstacles[j, CENTRE + 1]
    c2 = p2 - obstacles[j, CENTRE + 2]
    if c0 * c0 + c1 * c1 + c2 * c2 > obstacles[j, BOUND] ** 2:
        return False
    total = 0.0
    for t in range(j + 1, j + 1 + int(obstacles[j, COUNT])):
        total += solid_angle(p0, p1, p2, obstacles[t])
    return abs(total) > 0.5 * FOUR_PI  # either winding


@njit(cache=True)
def face_normal(row, out):
    """The unit normal of a triangle row into ``out`` (3,): outward for a closed mesh."""
    a0, a1, a2 = row[1], row[2], row[3]
    ab0, ab1, ab2 = row[4] - a0, row[5] - a1, row[6] - a2
    ac0, ac1, ac2 = row[7] - a0, row[8] - a1, row[9] - a2
    out[0] = ab1 * ac2 - ab2 * ac1
    out[1] = ab2 * ac0 - ab0 * ac2
    out[2] = ab0 * ac1 - ab1 * ac0
    norm = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
    for i in range(3):
        out[i] = out[i] / norm if norm > 0.0 else 0.0
