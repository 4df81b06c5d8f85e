"""Scalar coefficient functions of the SO(3)/SE(3) exponential and logarithm.

Each function is evaluated from its closed form when the rotation angle is
large and from its Taylor series (8 terms in theta^2) when ``theta < 0.5``,
where the closed forms lose accuracy to cancellation. At the switch the
series' truncation error is below 1e-16 relative; the closed forms are
accurate to a few 1e-16 there, except for the ad^3/ad^4 coefficients of the
SE(3) left Jacobian (about 1e-14), whose terms are scaled by theta^3 and
theta^4 and contribute negligibly.
"""

import math

from numba import njit

SERIES_THRESHOLD_SQ = 0.25  # theta^2 below which the series are used

# sin(t)/t
_A = (1.0, -0.16666666666666666, 0.008333333333333333, -0.0001984126984126984,
      2.7557319223985893e-06, -2.505210838544172e-08, 1.6059043836821613e-10,
      -7.647163731819816e-13)
# (1 - cos t)/t^2
_B = (0.5, -0.041666666666666664, 0.001388888888888889, -2.48015873015873e-05,
      2.755731922398589e-07, -2.08767569878681e-09, 1.1470745597729725e-11,
      -4.779477332387385e-14)
# (t - sin t)/t^3
_C = (0.16666666666666666, -0.008333333333333333, 0.0001984126984126984,
      -2.7557319223985893e-06, 2.505210838544172e-08, -1.6059043836821613e-10,
      7.647163731819816e-13, -2.8114572543455206e-15)
# (1 - (t/2) cot(t/2))/t^2
_D = (0.08333333333333333, 0.001388888888888889, 3.306878306878307e-05,
      8.267195767195768e-07, 2.08767569878681e-08, 5.284190138687493e-10,
      1.3382536530684679e-11, 3.3896802963225827e-13)
# Coefficients of ad^1..ad^4 in the SE(3) left Jacobian (Selig's closed form).
_G1 = (0.5, 0.0, -0.001388888888888889, 4.96031746031746e-05,
       -8.267195767195768e-07, 8.35070279514724e-09, -5.735372798864862e-11,
       2.867686399432431e-13)
_G2 = (0.16666666666666666, 0.0, -0.0001984126984126984, 5.5114638447971785e-06,
       -7.515632515632516e-08, 6.423617534728645e-10, -3.823581865909908e-12,
       1.6868743526073125e-14)
_G3 = (0.041666666666666664, -0.002777777777777778, 7.440476190476191e-05,
       -1.1022927689594355e-06, 1.043837849393405e-08, -6.882447358637835e-11,
       3.3456341326711696e-13, -1.249536557486898e-15)
_G4 = (0.008333333333333333, -0.0003968253968253968, 8.267195767195768e-06,
       -1.0020843354176688e-07, 8.029521918410807e-10, -4.58829823909189e-12,
       1.9680200780418645e-14, -6.576508197299464e-17)


@njit(cache=True)
def _horner(c, x):
    return c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * (
        c[5] + x * (c[6] + x * c[7]))))))


@njit(cache=True)
def exp_coefficients(theta_sq):
    """Return ``(sin t / t, (1 - cos t)/t^2, (t - sin t)/t^3, cos t)``.

    ``theta_sq`` is t^2 >= 0; the functions are even in t.
    """
    if theta_sq < SERIES_THRESHOLD_SQ:
        a = _horner(_A, theta_sq)
        b = _horner(_B, theta_sq)
        c = _horner(_C, theta_sq)
        return a, b, c, 1.0 - theta_sq * b
    t = math.sqrt(theta_sq)
    s = math.sin(t)
    co = math.cos(t)
    h = math.sin(0.5 * t)
    return s / t, 2.0 * h * h / theta_sq, (t - s) / (theta_sq * t), co


@njit(cache=True)
def log_coefficient(theta):
    """Return ``(1 - (t/2) cot(t/2)) / t^2`` for 0 <= t <= pi (finite at pi)."""
    t2 = theta * theta
    if t2 < SERIES_THRESHOLD_SQ:
        return _horner(_D, t2)
    half = 0.5 * theta
    return (1.0 - half * math.cos(half) / math.sin(half)) / t2


@njit(cache=True)
def theta_over_sin(theta):
    """Return ``t / sin t`` for 0 <= t < pi."""
    t2 = theta * theta
    if t2 < SERIES_THRESHOLD_SQ:
        return 1.0 / _horner(_A, t2)
    return theta / math.sin(theta)


@njit(cache=True)
def dexp_coefficients(theta_sq):
    """Return the coefficients of ad^1..ad^4 in the SE(3) left Jacobian.

    ``dexp(V) = I + g1 ad + g2 ad^2 + g3 ad^3 + g4 ad^4`` with
    ``g1 = (4 - t sin t - 4 cos t) / (2 t^2)``,
    ``g2 = (4 t - 5 sin t + t cos t) / (2 t^3)``,
    ``g3 = (2 - t sin t - 2 cos t) / (2 t^4)``,
    ``g4 = (2 t - 3 sin t + t cos t) / (2 t^5)``, t the rotation angle
    (Selig, *Geometric Fundamentals of Robotics*; the paper's eq. (vp)).
    """
    if theta_sq < SERIES_THRESHOLD_SQ:
        return (_horner(_G1, theta_sq), _horner(_G2, theta_sq),
                _horner(_G3, theta_sq), _horner(_G4, theta_sq))
    t = math.sqrt(theta_sq)
    s = math.sin(t)
    c = math.cos(t)
    t3 = theta_sq * t
    return ((4.0 - t * s - 4.0 * c) / (2.0 * theta_sq),
            (4.0 * t - 5.0 * s + t * c) / (2.0 * t3),
            (2.0 - t * s - 2.0 * c) / (2.0 * theta_sq * theta_sq),
            (2.0 * t - 3.0 * s + t * c) / (2.0 * t3 * theta_sq))
