"""The canonical form of a configuration: every arc with kappa >= 0, phi in (-pi, pi]."""

import math

from numba import njit


@njit(cache=True)
def canonical_arc(kappa, phi):
    """``(|kappa|, plane)`` of the arc ``(kappa, phi)`` with the plane in (-pi, pi].

    ``(kappa, phi)`` and ``(-kappa, phi + pi)`` are the same arc. An angle
    already in range is shifted by pi at most; one outside (a run's planes can
    drift to 1e8 rad) is reduced by ``atan2(sin, cos)``, whose argument
    reduction is exact, unlike subtracting multiples of a rounded 2 pi. A
    straight segment keeps its plane, wrapped.
    """
    flip = kappa < 0.0
    if -math.pi < phi <= math.pi:
        if flip:
            phi = phi + math.pi if phi <= 0.0 else phi - math.pi
    else:
        s = math.sin(phi)
        c = math.cos(phi)
        if flip:
            s = -s
            c = -c
        phi = math.atan2(s, c)
    if phi <= -math.pi:
        phi = math.pi
    return abs(kappa), phi


@njit(cache=True)
def canonicalize(x, n):
    """Every segment of ``x = [kappa, phi, l]`` in canonical form; returns whether
    ``x`` changed."""
    changed = False
    for i in range(n):
        kappa, phi = canonical_arc(x[i], x[n + i])
        if kappa != x[i] or phi != x[n + i]:
            changed = True
        x[i] = kappa
        x[n + i] = phi
    return changed
