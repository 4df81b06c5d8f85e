"""The constant-curvature segment: strain twist, its exponential, and the
closed-form columns of its Jacobian in the segment's base frame.

Segment i has curvature ``kappa``, bending-plane angle ``phi`` and length
``l``. With ``a = R(phi) e_y``, ``b = R(phi) e_x`` and ``z = e_z`` (so
``b x a = z``, ``a x z = b``), the strain twist of the paper is

    V = l [kappa a ; z]            (bending angle theta = kappa l)

and ``exp(V)`` is the arc of length ``l`` bending towards ``b``. The
spatial derivative ``d exp(V) exp(-V) = hat(dexp(V) dV)`` of each
parameter, written out in closed form (``A = sin t / t``,
``B = (1 - cos t) / t^2``, ``C = (t - sin t) / t^3``):

    kappa:  [ l a ;  l^2 (-B b + theta C z) ]
    phi:    [ theta^2 B z - theta A b ;  -l theta B a ]
    l:      [ kappa a ;  z ]                  (= V / l, as dexp(V) V = V)

The kappa column corrects the paper's eq. (vk): its linear part is
``kappa^-2 R(phi) (exp(theta skew(e_y)) - theta skew(e_y) - I) e_x`` (the
paper prints ``kappa^-1``), whose limit at kappa = 0 is ``-(l^2/2) b``, not
0. All three are smooth through kappa = 0 (A, B, C use series there).
"""

import math

from numba import njit

from ccik._kernels.geometry.se3 import exp_with_coefficients
from ccik._kernels.geometry.series import exp_coefficients

# Per-segment cached quantities written by ``segment_exp`` and read by
# ``segment_columns``: A, B, C, sin(phi), cos(phi).
N_CACHE = 5


@njit(cache=True)
def strain_twist(kappa, phi, length, xi):
    """Write the strain twist ``l [kappa R(phi) e_y ; e_z]`` into ``xi``."""
    s = math.sin(phi)
    c = math.cos(phi)
    xi[0] = -length * kappa * s
    xi[1] = length * kappa * c
    xi[2] = 0.0
    xi[3] = 0.0
    xi[4] = 0.0
    xi[5] = length


@njit(cache=True)
def segment_exp(kappa, phi, length, R, p, cache):
    """Write ``exp(V)`` of one segment into ``R``, ``p``; fill ``cache`` (5,)."""
    s = math.sin(phi)
    c = math.cos(phi)
    theta = kappa * length
    a, b, cc, _ = exp_coefficients(theta * theta)
    exp_with_coefficients(-theta * s, theta * c, 0.0, 0.0, 0.0, length,
                          a, b, cc, R, p)
    cache[0] = a
    cache[1] = b
    cache[2] = cc
    cache[3] = s
    cache[4] = c


@njit(cache=True)
def segment_columns(kappa, length, cache, col_kappa, col_phi, col_length):
    """Write the three base-frame Jacobian columns of one segment (6,) each."""
    a = cache[0]
    b = cache[1]
    cc = cache[2]
    s = cache[3]
    c = cache[4]
    theta = kappa * length
    # axis a = (-s, c, 0), bending direction b = (c, s, 0)
    col_kappa[0] = -length * s
    col_kappa[1] = length * c
    col_kappa[2] = 0.0
    l2 = length * length
    col_kappa[3] = -l2 * b * c
    col_kappa[4] = -l2 * b * s
    col_kappa[5] = l2 * theta * cc
    ta = theta * a
    col_phi[0] = -ta * c
    col_phi[1] = -ta * s
    col_phi[2] = theta * theta * b
    ltb = length * theta * b
    col_phi[3] = ltb * s
    col_phi[4] = -ltb * c
    col_phi[5] = 0.0
    col_length[0] = -kappa * s
    col_length[1] = kappa * c
    col_length[2] = 0.0
    col_length[3] = 0.0
    col_length[4] = 0.0
    col_length[5] = 1.0
