"""SE(3) with twists ordered ``[omega; v]`` (angular part first), as in the paper.

Every function accepts leading batch axes: twists have shape ``(..., 6)``,
transforms ``(..., 4, 4)``, adjoint-type matrices ``(..., 6, 6)``. Angles are
in radians; translations in the caller's length unit.

``hat(xi) = [[skew(omega), v], [0, 0]]``, ``exp`` and ``log`` are the group
exponential and its inverse (``log`` returns rotation angles in [0, pi] and
is robust at 0 and at pi), ``adjoint(T) = [[R, 0], [skew(p) R, R]]``,
``ad(xi) = [[skew(omega), 0], [skew(v), skew(omega)]]`` and
``left_jacobian(xi) = sum_k ad(xi)^k / (k + 1)!`` (often written dexp), which
maps a change of twist to the spatial velocity
``d exp(xi) exp(-xi) = hat(left_jacobian(xi) d xi)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.drivers import se3_batch
from ccik._threads import run_batch
from ccik._validation import MAX_START_BENDING, as_float_array, check_finite, transforms
from ccik.errors import InvalidConfigurationError, ShapeError

__all__ = ["ad", "adjoint", "exp", "hat", "inverse", "left_jacobian", "log", "vee"]

FloatArray = NDArray[np.float64]


def _twists(xi: ArrayLike, name: str = "xi") -> FloatArray:
    arr = as_float_array(xi, name)
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise ShapeError(f"{name} must have shape (..., 6) ([omega; v]); got shape {arr.shape}")
    check_finite(arr, name)
    return arr


MAX_TRANSLATION = 1e100
"""Largest translational part ``|v|`` of a twist that :func:`exp` and
:func:`left_jacobian` accept (their products of ``v`` and ``omega`` stay finite)."""


def _bounded_twists(xi: ArrayLike) -> FloatArray:
    """:func:`_twists`, with ``|omega| <= MAX_START_BENDING`` rad and ``|v| <=``
    :data:`MAX_TRANSLATION` (beyond, ``exp`` and its Jacobian overflow to NaN)."""
    x = _twists(xi)
    w = np.sqrt(np.sum((x[..., :3] / MAX_START_BENDING) ** 2, axis=-1))
    v = np.sqrt(np.sum((x[..., 3:] / MAX_TRANSLATION) ** 2, axis=-1))
    if not (np.all(w <= 1.0) and np.all(v <= 1.0)):
        raise InvalidConfigurationError(
            f"twists xi = [omega; v] must have |omega| <= {MAX_START_BENDING:g} rad and |v| <= "
            f"{MAX_TRANSLATION:g} (beyond, the exponential overflows double precision); got "
            f"|omega| up to {np.max(w) * MAX_START_BENDING:.3g} and |v| up to "
            f"{np.max(v) * MAX_TRANSLATION:.3g}")
    return x


def hat(xi: ArrayLike) -> FloatArray:
    """The 4x4 matrix ``[[skew(omega), v], [0, 0]]`` of twists ``xi`` (..., 6)."""
    x = _twists(xi)
    out = np.zeros((*x.shape[:-1], 4, 4))
    w = x[..., :3]
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    out[..., :3, 3] = x[..., 3:]
    return out


def vee(X: ArrayLike) -> FloatArray:
    """The twist ``[omega; v]`` (..., 6) of 4x4 twist matrices (inverse of :func:`hat`)."""
    M = as_float_array(X, "X")
    if M.ndim < 2 or M.shape[-2:] != (4, 4):
        raise ShapeError(f"X must have shape (..., 4, 4); got shape {M.shape}")
    check_finite(M, "X")
    out = np.empty((*M.shape[:-2], 6))
    out[..., 0] = 0.5 * (M[..., 2, 1] - M[..., 1, 2])
    out[..., 1] = 0.5 * (M[..., 0, 2] - M[..., 2, 0])
    out[..., 2] = 0.5 * (M[..., 1, 0] - M[..., 0, 1])
    out[..., 3:] = M[..., :3, 3]
    return out


def exp(xi: ArrayLike) -> FloatArray:
    """``exp(hat(xi))``: transforms (..., 4, 4) of twists (..., 6)."""
    x = _bounded_twists(xi)
    flat = np.ascontiguousarray(x.reshape(-1, 6))
    out = np.empty((flat.shape[0], 4, 4))
    run_batch(se3_batch.exp_batch, (flat, out), flat.shape[0], None, "SE(3) exp")
    return out.reshape((*x.shape[:-1], 4, 4))


def log(T: ArrayLike) -> FloatArray:
    """Twists ``[omega; v]`` (..., 6) with ``exp(hat(xi)) = T``, |omega| in [0, pi].

    ``T`` must be rigid transforms to 1e-9. At a rotation angle of exactly pi
    the two opposite axes are equally valid; the one returned is deterministic.
    """
    M = transforms(T, "T")
    flat = np.ascontiguousarray(M.reshape(-1, 4, 4))
    out = np.empty((flat.shape[0], 6))
    run_batch(se3_batch.log_batch, (flat, out), flat.shape[0], None, "SE(3) log")
    return out.reshape((*M.shape[:-2], 6))


def inverse(T: ArrayLike) -> FloatArray:
    """``T^-1 = [[R^T, -R^T p], [0, 1]]`` of rigid transforms (..., 4, 4)."""
    M = transforms(T, "T")
    out = np.zeros_like(M)
    Rt = np.swapaxes(M[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, M[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def adjoint(T: ArrayLike) -> FloatArray:
    """``Ad_T = [[R, 0], [skew(p) R, R]]`` (..., 6, 6): ``hat(Ad_T xi) = T hat(xi) T^-1``."""
    M = transforms(T, "T")
    flat = np.ascontiguousarray(M.reshape(-1, 4, 4))
    out = np.empty((flat.shape[0], 6, 6))
    run_batch(se3_batch.adjoint_batch, (flat, out), flat.shape[0], None, "SE(3) adjoint")
    return out.reshape((*M.shape[:-2], 6, 6))


def ad(xi: ArrayLike) -> FloatArray:
    """``ad_xi = [[skew(omega), 0], [skew(v), skew(omega)]]`` (..., 6, 6): the Lie bracket."""
    x = _twists(xi)
    flat = np.ascontiguousarray(x.reshape(-1, 6))
    out = np.empty((flat.shape[0], 6, 6))
    run_batch(se3_batch.ad_batch, (flat, out), flat.shape[0], None, "SE(3) ad")
    return out.reshape((*x.shape[:-1], 6, 6))


def left_jacobian(xi: ArrayLike) -> FloatArray:
    """The SE(3) left Jacobian (dexp) ``sum_k ad(xi)^k / (k + 1)!`` (..., 6, 6).

    Evaluated in Selig's closed form ``I + g1 ad + g2 ad^2 + g3 ad^3 + g4 ad^4``
    (the paper's eq. (vp)), with series near a zero rotation angle.
    """
    x = _bounded_twists(xi)
    flat = np.ascontiguousarray(x.reshape(-1, 6))
    out = np.empty((flat.shape[0], 6, 6))
    run_batch(se3_batch.dexp_batch, (flat, out), flat.shape[0], None, "SE(3) dexp")
    return out.reshape((*x.shape[:-1], 6, 6))
