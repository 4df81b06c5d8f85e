"""SO(3) and SE(3) kernels with twists ordered ``[omega; v]``.

A pose is passed as a rotation ``R`` (3, 3) and a translation ``p`` (3,);
a twist ``xi`` is a (6,) array, angular part first, as in the paper.
Outputs are written into caller-provided arrays.
"""

import math

from numba import njit

from ccik._kernels.geometry.series import (
    dexp_coefficients,
    exp_coefficients,
    log_coefficient,
    theta_over_sin,
)

# cos(theta) below which the rotation axis is read from the symmetric part
# of R (theta > 2.09 rad), where the antisymmetric part (2 sin(theta) axis)
# is too small to give the axis accurately.
_NEAR_PI_COS = -0.5


@njit(cache=True)
def exp_with_coefficients(w0, w1, w2, v0, v1, v2, a, b, c, R, p):
    """exp of the twist [w; v] given ``a, b, c`` of :func:`exp_coefficients`.

    ``R = I + a W + b W^2`` (Rodrigues) and ``p = (I + b W + c W^2) v``
    with ``W = skew(w)``.
    """
    x00 = w0 * w0
    x11 = w1 * w1
    x22 = w2 * w2
    x01 = w0 * w1
    x02 = w0 * w2
    x12 = w1 * w2
    R[0, 0] = 1.0 - b * (x11 + x22)
    R[0, 1] = b * x01 - a * w2
    R[0, 2] = b * x02 + a * w1
    R[1, 0] = b * x01 + a * w2
    R[1, 1] = 1.0 - b * (x00 + x22)
    R[1, 2] = b * x12 - a * w0
    R[2, 0] = b * x02 - a * w1
    R[2, 1] = b * x12 + a * w0
    R[2, 2] = 1.0 - b * (x00 + x11)
    # w x v and w x (w x v)
    u0 = w1 * v2 - w2 * v1
    u1 = w2 * v0 - w0 * v2
    u2 = w0 * v1 - w1 * v0
    p[0] = v0 + b * u0 + c * (w1 * u2 - w2 * u1)
    p[1] = v1 + b * u1 + c * (w2 * u0 - w0 * u2)
    p[2] = v2 + b * u2 + c * (w0 * u1 - w1 * u0)


@njit(cache=True)
def se3_exp(xi, R, p):
    """Write ``exp(hat(xi))`` into ``R``, ``p``."""
    t2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]
    a, b, c, _ = exp_coefficients(t2)
    exp_with_coefficients(xi[0], xi[1], xi[2], xi[3], xi[4], xi[5], a, b, c, R, p)


@njit(cache=True)
def so3_log(R, w):
    """Write the rotation vector ``w`` (|w| in [0, pi]) of rotation ``R``.

    Robust at 0 (series) and near pi (axis from the symmetric part, sign
    from the antisymmetric part); tolerates matrices that are rotations
    only to rounding.
    """
    s0 = 0.5 * (R[2, 1] - R[1, 2])
    s1 = 0.5 * (R[0, 2] - R[2, 0])
    s2 = 0.5 * (R[1, 0] - R[0, 1])
    sin_t = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    cos_t = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    theta = math.atan2(sin_t, cos_t)
    if cos_t > _NEAR_PI_COS:
        k = theta_over_sin(theta)
        w[0] = k * s0
        w[1] = k * s1
        w[2] = k * s2
        return
    # (R + R^T)/2 - cos(t) I = (1 - cos t) a a^T: take its largest column.
    d0 = R[0, 0] - cos_t
    d1 = R[1, 1] - cos_t
    d2 = R[2, 2] - cos_t
    if d0 >= d1 and d0 >= d2:
        a0 = d0
        a1 = 0.5 * (R[0, 1] + R[1, 0])
        a2 = 0.5 * (R[0, 2] + R[2, 0])
    elif d1 >= d2:
        a0 = 0.5 * (R[0, 1] + R[1, 0])
        a1 = d1
        a2 = 0.5 * (R[1, 2] + R[2, 1])
    else:
        a0 = 0.5 * (R[0, 2] + R[2, 0])
        a1 = 0.5 * (R[1, 2] + R[2, 1])
        a2 = d2
    norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    if a0 * s0 + a1 * s1 + a2 * s2 < 0.0:
        norm = -norm
    k = theta / norm
    w[0] = k * a0
    w[1] = k * a1
    w[2] = k * a2


@njit(cache=True)
def se3_log_parts(R, p0, p1, p2, xi):
    """Write ``log`` of the pose (R, p) into the twist ``xi``.

    ``v = (I - W/2 + D(t) W^2) p`` with ``D = (1 - (t/2) cot(t/2)) / t^2``,
    the inverse of the SO(3) left Jacobian, finite up to and at t = pi.
    """
    so3_log(R, xi)
    w0 = xi[0]
    w1 = xi[1]
    w2 = xi[2]
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    d = log_coefficient(theta)
    u0 = w1 * p2 - w2 * p1
    u1 = w2 * p0 - w0 * p2
    u2 = w0 * p1 - w1 * p0
    xi[3] = p0 - 0.5 * u0 + d * (w1 * u2 - w2 * u1)
    xi[4] = p1 - 0.5 * u1 + d * (w2 * u0 - w0 * u2)
    xi[5] = p2 - 0.5 * u2 + d * (w0 * u1 - w1 * u0)


@njit(cache=True)
def se3_log(R, p, xi):
    """Write ``log(T)`` of the pose ``T = (R, p)`` into ``xi``."""
    se3_log_parts(R, p[0], p[1], p[2], xi)


@njit(cache=True)
def error_twist(RD, pD, Re, pe, M, xi):
    """Write ``log(T_D T_e^-1)`` into ``xi`` (spatial twist); ``M`` is (3, 3) scratch.

    ``T_D T_e^-1 = (R_D R_e^T, p_D - R_D R_e^T p_e)``.
    """
    for i in range(3):
        for j in range(3):
            M[i, j] = RD[i, 0] * Re[j, 0] + RD[i, 1] * Re[j, 1] + RD[i, 2] * Re[j, 2]
    q0 = pD[0] - (M[0, 0] * pe[0] + M[0, 1] * pe[1] + M[0, 2] * pe[2])
    q1 = pD[1] - (M[1, 0] * pe[0] + M[1, 1] * pe[1] + M[1, 2] * pe[2])
    q2 = pD[2] - (M[2, 0] * pe[0] + M[2, 1] * pe[1] + M[2, 2] * pe[2])
    se3_log_parts(M, q0, q1, q2, xi)


@njit(cache=True)
def adjoint_apply(R, p, xi, out):
    """Write ``Ad_T xi = [R w; p x (R w) + R v]`` for ``T = (R, p)``."""
    r0 = R[0, 0] * xi[0] + R[0, 1] * xi[1] + R[0, 2] * xi[2]
    r1 = R[1, 0] * xi[0] + R[1, 1] * xi[1] + R[1, 2] * xi[2]
    r2 = R[2, 0] * xi[0] + R[2, 1] * xi[1] + R[2, 2] * xi[2]
    out[0] = r0
    out[1] = r1
    out[2] = r2
    out[3] = p[1] * r2 - p[2] * r1 + R[0, 0] * xi[3] + R[0, 1] * xi[4] + R[0, 2] * xi[5]
    out[4] = p[2] * r0 - p[0] * r2 + R[1, 0] * xi[3] + R[1, 1] * xi[4] + R[1, 2] * xi[5]
    out[5] = p[0] * r1 - p[1] * r0 + R[2, 0] * xi[3] + R[2, 1] * xi[4] + R[2, 2] * xi[5]


@njit(cache=True)
def adjoint_matrix(R, p, out):
    """Write the 6x6 ``Ad_T = [[R, 0], [skew(p) R, R]]``."""
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
    for i in range(3):
        for j in range(3):
            out[i, j] = R[i, j]
            out[i + 3, j + 3] = R[i, j]
    for j in range(3):
        out[3, j] = p[1] * R[2, j] - p[2] * R[1, j]
        out[4, j] = p[2] * R[0, j] - p[0] * R[2, j]
        out[5, j] = p[0] * R[1, j] - p[1] * R[0, j]


@njit(cache=True)
def ad_matrix(xi, out):
    """Write the 6x6 ``ad_xi = [[skew(w), 0], [skew(v), skew(w)]]``."""
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
    for blk in range(2):
        o = 3 * blk
        out[o + 0, o + 1] = -xi[2]
        out[o + 0, o + 2] = xi[1]
        out[o + 1, o + 0] = xi[2]
        out[o + 1, o + 2] = -xi[0]
        out[o + 2, o + 0] = -xi[1]
        out[o + 2, o + 1] = xi[0]
    out[3, 1] = -xi[5]
    out[3, 2] = xi[4]
    out[4, 0] = xi[5]
    out[4, 2] = -xi[3]
    out[5, 0] = -xi[4]
    out[5, 1] = xi[3]


@njit(cache=True)
def dexp_matrix(xi, ad, ad_k, tmp, out):
    """Write the SE(3) left Jacobian ``sum_k ad^k / (k+1)!`` into ``out`` (6, 6).

    Closed form ``I + g1 ad + g2 ad^2 + g3 ad^3 + g4 ad^4`` (valid for any
    twist, pitch included); ``ad``, ``ad_k``, ``tmp`` are (6, 6) scratch.
    """
    t2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]
    g = dexp_coefficients(t2)
    ad_matrix(xi, ad)
    for i in range(6):
        for j in range(6):
            ad_k[i, j] = ad[i, j]
            out[i, j] = (1.0 if i == j else 0.0) + g[0] * ad[i, j]
    for power in range(1, 4):
        for i in range(6):
            for j in range(6):
                acc = 0.0
                for k in range(6):
                    acc += ad_k[i, k] * ad[k, j]
                tmp[i, j] = acc
        gk = g[power]
        for i in range(6):
            for j in range(6):
                ad_k[i, j] = tmp[i, j]
                out[i, j] += gk * tmp[i, j]
