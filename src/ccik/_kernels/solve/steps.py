"""Update rules of the paper's methods.

With ``A = [J_kappa J_phi]`` (6 x 2n), ``B = J_l`` (6 x n), ``V`` the error
twist and ``d = L - l``, the steps (before the factor beta) are

* benchmark Jacobian: ``dy = A^+ V``;
* DLS: ``dy = A^T (A A^T + lambda^2 I)^-1 V``;
* VVL: ``[dy; dl] = J_a^+ [V; d]`` with ``J_a = [[A, B], [0, I]]``;

where ``X^+`` is the Moore-Penrose pseudo-inverse with NumPy's rule
(``np.linalg.pinv``): singular values ``<= rcond * max(s)`` count as zero.

Wide Jacobians (n >= 3, 2n >= 6): a Householder QR ``A^T = Q R`` reduces
every step to the 6 x 6 factor R. When a rigorous bound certifies that
the matrix is far from NumPy's cutoff (condition number <= 1e10, five
orders of magnitude away), the pseudo-inverse keeps every singular value
and equals the minimum-norm solution, computed from R directly:
``A^+ V = Q R^-T V`` and, for VVL, ``dl = d``, ``dy = Q R^-T (V - B d)``
(the virtual lengths then return to L geometrically, at rate 1 - beta).
Otherwise the rank is decided by a Jacobi SVD of a 6 x 6 matrix:

* benchmark Jacobian: ``R^T``, which has the singular values of A since
  ``A = R^T Q^T``, so ``A^+ V = Q (R^T)^+ V`` (computed from a one-sided
  Jacobi of R itself, see :func:`ccik._kernels.linalg.jacobi_svd.transpose_pinv_apply`);
* VVL: ``J_a = G diag(Q^T, I)`` with ``G = [[S, C], [0, I]]``, ``S = R^T``,
  ``C = B``, so ``J_a^+ = diag(Q, I) G^+`` and J_a has G's singular values.
  Eliminating the lengths in closed form (``min_l |S u + C l - w|^2 +
  |l - d|^2 = (S u - w0)^T (I + C C^T)^-1 (S u - w0)``, ``w0 = V - C d``)
  leaves the 6 x 6 problem ``min |L^-1 (S u - w0)|`` (solved from a one-sided
  Jacobi of the upper-triangular ``(L^-1 S)^T``) with
  ``L L^T = I + C C^T``, whose solution and null space are G's, and whose
  small singular values equal G's to second order; the lengths follow as
  ``l = d + C^T (I + C C^T)^-1 (w0 - S u)``. The cutoff is NumPy's,
  ``rcond * sigma_max(G)``; sigma_max(G) is bracketed between G's largest
  column norm and its Frobenius norm, and refined by a converged power
  iteration only when a singular value falls inside the bracket. ``L``
  comes from a Householder QR of ``[I; C^T]``, never from forming
  ``I + C C^T`` (whose identity is lost when C is huge).

DLS with lambda > 0 needs no rank decision: its step comes from the normal equations
``(A A^T + lambda^2 I) z = V`` where a bound certifies them, else from a QR of
``[A^T; lambda I]`` (:mod:`ccik._kernels.linalg.damped`).

Tall Jacobians (n <= 2): a thin SVD of A (or of J_a for VVL) directly.

:func:`step_rule` is the one place where a method's update rule is chosen (lm is
DLS with Sugihara's ``lambda^2 = lm_scale e_V^2 / 2 + lm_floor``, recomputed every step:
:mod:`ccik._kernels.solve.lm`); :func:`take_step` computes it (:func:`wide_step`,
:func:`tall_step` or :func:`augmented_pinv_step`); :func:`advance` applies it:
``x += beta dx`` for the paper's methods, full steps with every bending angle clamped
to the bending limit for lm.
"""

import math
from collections import namedtuple

from numba import njit

from ccik._kernels.linalg.damped import damped_step
from ccik._kernels.linalg.householder import (
    apply_q,
    inverse_upper,
    qr_of_transpose,
    solve_upper,
    solve_upper_transpose,
)
from ccik._kernels.linalg.jacobi_svd import (
    factor_rows,
    largest_singular_value,
    set_identity,
    thin_svd,
    transpose_pinv_apply,
)
from ccik._kernels.solve.lm import clamp_bending, lm_damping
from ccik._kernels.solve.methods import (
    METHOD_DLS,
    METHOD_LM,
    bounds_bending,
    full_steps,
    varies_lengths,
)
from ccik._kernels.solve.params import PARAM_BETA, PARAM_DAMPING, PARAM_FREE_LENGTHS, PARAM_RCOND
from ccik._kernels.solve.polish import POLISH_DAMPING2

# Certified condition-number bound below which the QR solution is used.
QR_COND_LIMIT = 1e10

StepRule = namedtuple("StepRule", "vvl damped damping rcond")
"""How a method steps at an iterate (:func:`step_rule`): VVL's augmented step or not,
damped or pseudo-inverse, ``lambda`` and NumPy's ``rcond``."""


@njit(cache=True)
def cutoff(s, r, rcond):
    """``rcond * max(s[:r])``: singular values at or below it count as zero."""
    smax = 0.0
    for k in range(r):
        if s[k] > smax:
            smax = s[k]
    return rcond * smax


@njit(cache=True)
def _dot_row(Ut, k, rhs, p):
    acc = 0.0
    for i in range(p):
        acc += Ut[k, i] * rhs[i]
    return acc


@njit(cache=True)
def pinv_apply(Ut, s, Vt, r, p, m, rhs, cut, out):
    """``out[:m] = A^+ rhs`` for A (p, m) given by its thin SVD; s <= cut count as 0."""
    for j in range(m):
        out[j] = 0.0
    for k in range(r):
        if s[k] > cut:
            coef = _dot_row(Ut, k, rhs, p) / s[k]
            for j in range(m):
                out[j] += coef * Vt[k, j]


@njit(cache=True)
def dls_apply(Ut, s, Vt, r, m, rhs, damping, out):
    """``out[:m] = A^T (A A^T + damping^2 I)^-1 rhs`` for A (6, m) given by its thin SVD."""
    lam2 = damping * damping
    for j in range(m):
        out[j] = 0.0
    for k in range(r):
        sk = s[k]
        coef = _dot_row(Ut, k, rhs, rhs.shape[0]) * sk / (sk * sk + lam2)
        for j in range(m):
            out[j] += coef * Vt[k, j]


@njit(cache=True, inline="always")
def take_step(rule, J, V, d, scratch, dy, dl, paper):
    """The step of ``rule`` (:class:`StepRule`) for the Jacobian ``J`` and residual ``V``:
    ``dy`` (m,) and, for VVL, ``dl`` (n,) towards ``d = L - l`` (n,); ``scratch`` a
    :class:`ccik._kernels.solve.workspace.StepScratch`. :func:`wide_step` for m >= 6,
    else :func:`augmented_pinv_step` (VVL) or :func:`tall_step`.

    ``paper`` None compiles lm's steps only (damped: :func:`damped_wide_step` or
    :func:`tall_step`), the same arithmetic as the general path for lm; True compiles
    every method's (:mod:`ccik._kernels.solve.variants`; numba prunes the branch inlined
    too). Inlined: a call would copy the scratch's tuple of arrays at every step (20 %
    per iteration, measured)."""
    if paper is None:
        if dy.shape[0] >= 6:
            damped_wide_step(rule, J, V, scratch.wide, dy)
        else:
            tall_step(rule, J, V, scratch.tall, dy)
    elif dy.shape[0] >= 6:
        wide_step(rule, J, V, d, scratch.wide, scratch.reduced, dy, dl)
    elif rule.vvl:
        augmented_pinv_step(rule, J, V, d, scratch.aug, dy, dl)
    else:
        tall_step(rule, J, V, scratch.tall, dy)


@njit(cache=True, inline="always")
def damped_wide_step(rule, J, V, wide, dy):
    """The damped step of ``rule`` for a wide Jacobian (:func:`damped_step`)."""
    damped_step(J, dy.shape[0], V, rule.damping, wide.H, wide.R, wide.tau, wide.D, wide.Rh,
                wide.w, wide.b, wide.z, dy)


@njit(cache=True)
def wide_step(rule, J, V, d, wide, reduced, dy, dl):
    """Step of ``rule`` for a wide Jacobian (m = 2n >= 6, or 3n with free lengths); see
    the module doc.

    ``J`` (6, 2n or 3n) holds ``[A B]``; ``d`` (n,). ``wide`` is the scratch
    :class:`ccik._kernels.solve.workspace.Wide` ``(H (6, m), R, Rinv, Rh (6, 6), tau, w,
    z (6,), c6 (6,), W6 (6, 6), D (6, 12), b (12,))``; ``reduced`` (VVL only) the
    scratch of :func:`reduced_vvl_step`. Writes ``dy`` (m,) and, for VVL, ``dl`` (n,).
    Returns True if the certified QR solution was used.
    """
    H, R, Rinv, Rh, tau, w, z, c6, W6, _, _ = wide
    m = dy.shape[0]
    n = d.shape[0]
    method_is_vvl = rule.vvl
    rcond = rule.rcond
    if rule.damped:
        damped_wide_step(rule, J, V, wide, dy)
        return True
    qr_of_transpose(J, m, H, R, tau)
    inv_f = inverse_upper(R, Rinv)
    cond = math.inf
    a2 = 0.0
    for i in range(6):
        for j in range(m):
            a2 += J[i, j] * J[i, j]
    if not math.isfinite(inv_f):
        pass
    elif method_is_vvl:
        # J_a = [[R^T, B], [0, I]] P has right inverse X = [[R^-T, -R^-T B], [0, I]],
        # so sigma_min(J_a) >= 1/|X|_F; sigma_max(J_a) <= |J_a|_F.
        x2 = float(n)
        b2 = 0.0
        for j in range(n):
            for i in range(6):
                acc = 0.0
                for k in range(i + 1):
                    acc += Rinv[k, i] * J[k, m + j]
                x2 += acc * acc
                b2 += J[i, m + j] * J[i, m + j]
        for i in range(6):
            for k in range(i, 6):
                x2 += Rinv[i, k] * Rinv[i, k]
        cond = math.sqrt(x2 * (a2 + b2 + n))
    else:
        cond = inv_f * math.sqrt(a2)

    if cond <= QR_COND_LIMIT:
        for i in range(6):
            acc = V[i]
            if method_is_vvl:
                for j in range(n):
                    acc -= J[i, m + j] * d[j]
            z[i] = acc
        for i in range(6):
            acc = 0.0
            for k in range(i + 1):
                acc += Rinv[k, i] * z[k]
            w[i] = acc
        apply_q(H, tau, m, w, dy)
        if method_is_vvl:
            for j in range(n):
                dl[j] = d[j]
        return True

    if not method_is_vvl:
        p = R.shape[0]  # 6, not a literal: one compiled specialisation per kernel
        factor_rows(R, p, W6, Rh, z)
        transpose_pinv_apply(W6, Rh, z, p, V, rcond * largest_singular_value(z, p), c6, w)
        apply_q(H, tau, m, w, dy)
        return False
    reduced_vvl_step(J, V, d, rcond, R, reduced, w, dl)
    apply_q(H, tau, m, w, dy)
    return False


@njit(cache=True)
def _g_times(S, C, n, xu, xl, y1, y2):
    """``[y1; y2] = G [xu; xl]`` for ``G = [[S, C], [0, I]]``."""
    for i in range(6):
        acc = 0.0
        for k in range(6):
            acc += S[i, k] * xu[k]
        for j in range(n):
            acc += C[i, j] * xl[j]
        y1[i] = acc
    for j in range(n):
        y2[j] = xl[j]


@njit(cache=True)
def sigma_max_g(S, C, n, xu, xl, y1, y2):
    """Largest singular value of ``G = [[S, C], [0, I]]`` by power iteration on G^T G.

    Iterates until the estimate |G x| (a lower bound) changes by less than
    1e-7 relative, at most 200 times; starts from the all-ones vector. (A
    singular value within 1e-6 of NumPy's cutoff is decided by rounding in
    LAPACK too.)
    """
    for k in range(6):
        xu[k] = 1.0
    for j in range(n):
        xl[j] = 1.0
    est = 0.0
    for _ in range(200):
        norm = 0.0
        for k in range(6):
            norm += xu[k] * xu[k]
        for j in range(n):
            norm += xl[j] * xl[j]
        norm = math.sqrt(norm)
        if norm == 0.0:
            return est
        for k in range(6):
            xu[k] /= norm
        for j in range(n):
            xl[j] /= norm
        _g_times(S, C, n, xu, xl, y1, y2)
        new = 0.0
        for i in range(6):
            new += y1[i] * y1[i]
        for j in range(n):
            new += y2[j] * y2[j]
        new = math.sqrt(new)
        converged = abs(new - est) <= 1e-7 * new
        est = new
        if converged:
            break
        # x = G^T y
        for k in range(6):
            acc = 0.0
            for i in range(6):
                acc += S[i, k] * y1[i]
            xu[k] = acc
        for j in range(n):
            acc = y2[j]
            for i in range(6):
                acc += C[i, j] * y1[i]
            xl[j] = acc
    return est


@njit(cache=True)
def reduced_vvl_step(J, V, d, rcond, R, reduced, u, dl):
    """``[u; dl] = G^+ [V; d]`` for ``G = [[R^T, B], [0, I]]`` through the 6 x 6
    reduced problem (see the module doc); ``J`` (6, 3n) holds ``[A B]``, ``d`` (n,).
    ``u`` (6,) is in the basis of Q.

    ``reduced`` (:class:`ccik._kernels.solve.workspace.Reduced`) = ``(AC (6, 6+n),
    H2 (6, 6+n), R2, S, Sh, W6, G6 (6, 6), tau2, w0, wh, t, y1, xu, c6 (6,), xl, y2 (n,))``.
    """
    AC, H2, R2, S, Sh, W6, G6, tau2, w0, wh, t, y1, xu, c6, xl, y2 = reduced
    n = d.shape[0]
    m = 2 * n
    C = J[:, m:]
    for i in range(6):
        for k in range(6):
            S[i, k] = R[k, i]
            AC[i, k] = 1.0 if i == k else 0.0
        for j in range(n):
            AC[i, 6 + j] = C[i, j]
    # [I, C]^T = Q2 R2, so R2^T R2 = I + C C^T: L = R2^T.
    qr_of_transpose(AC, 6 + n, H2, R2, tau2)
    for i in range(6):
        acc = V[i]
        for j in range(n):
            acc -= C[i, j] * d[j]
        w0[i] = acc
    solve_upper_transpose(R2, w0, wh)
    # Sh^T where Sh = L^-1 S (lower triangular): Sh^T is upper triangular.
    for k in range(6):
        for i in range(6):
            y1[i] = S[i, k]
        solve_upper_transpose(R2, y1, t)
        for i in range(6):
            Sh[k, i] = t[i]
    factor_rows(Sh, Sh.shape[0], W6, G6, t)
    # sigma_max(G) lies between G's largest column norm and its Frobenius norm.
    low2 = 1.0
    fro2 = float(n)
    for k in range(6):
        col = 0.0
        for i in range(6):
            col += S[i, k] * S[i, k]
        low2 = max(low2, col)
        fro2 += col
    for j in range(n):
        col = 1.0
        for i in range(6):
            col += C[i, j] * C[i, j]
        low2 = max(low2, col)
        fro2 += col - 1.0
    smax = math.sqrt(low2)
    for k in range(6):
        if low2 * rcond * rcond < t[k] <= fro2 * rcond * rcond:
            smax = max(smax, sigma_max_g(S, C, n, xu, xl, y1, y2))
            break
    transpose_pinv_apply(W6, G6, t, W6.shape[0], wh, rcond * smax, c6, u)
    # l = d + C^T (R2^T R2)^-1 (w0 - S u)
    for i in range(6):
        acc = w0[i]
        for k in range(6):
            acc -= S[i, k] * u[k]
        y1[i] = acc
    solve_upper_transpose(R2, y1, t)
    solve_upper(R2, t, y1)
    for j in range(n):
        acc = d[j]
        for i in range(6):
            acc += C[i, j] * y1[i]
        dl[j] = acc


@njit(cache=True)
def augmented_pinv_step(rule, J, V, d, aug, dy, dl):
    """VVL step ``J_a^+ [V; d]`` from a thin SVD of ``J_a = [J_new; 0 I]`` (n <= 2);
    ``aug``: the scratch :class:`ccik._kernels.solve.workspace.Augmented`."""
    Ja, Q, W, norms, U, s, Vt, rhs, dx = aug
    n = d.shape[0]
    m = 2 * n
    pa = 6 + n
    ma = 3 * n
    for i in range(6):
        rhs[i] = V[i]
        for j in range(ma):
            Ja[i, j] = J[i, j]
    for i in range(n):
        rhs[6 + i] = d[i]
        for j in range(ma):
            Ja[6 + i, j] = 1.0 if j == m + i else 0.0
    set_identity(Q, Q.shape[0])
    ra = thin_svd(Ja, pa, ma, Q, W, norms, U, s, Vt)
    pinv_apply(U, s, Vt, ra, pa, ma, rhs, cutoff(s, ra, rule.rcond), dx)
    for j in range(m):
        dy[j] = dx[j]
    for i in range(n):
        dl[i] = dx[m + i]


@njit(cache=True)
def tall_step(rule, J, V, tall, dy):
    """Step of the benchmark Jacobian, DLS or lm for a tall Jacobian (m = 2n < 6) from a
    thin SVD of J; ``tall``: the scratch :class:`ccik._kernels.solve.workspace.Tall`.
    (VVL's tall step is :func:`augmented_pinv_step`.)"""
    Q, W, norms, U, s, Vt = tall
    m = dy.shape[0]
    set_identity(Q, m)
    p = J.shape[0]  # 6, not a literal: one compiled specialisation per kernel
    r = thin_svd(J, p, m, Q, W, norms, U, s, Vt)
    if rule.damped:
        dls_apply(U, s, Vt, r, m, V, rule.damping, dy)
    else:
        pinv_apply(U, s, Vt, r, p, m, V, cutoff(s, r, rule.rcond), dy)


@njit(cache=True, inline="always")
def step_rule(method, params, err, polishing, pol):
    """The :class:`StepRule` of ``method`` at an iterate of error ``err``.

    The one place where a method's update rule is chosen: the benchmark Jacobian
    and VVL take pseudo-inverse steps (VVL on ``J_a``, see ``varies_lengths``),
    DLS damped steps with its fixed lambda (pseudo-inverse ones at lambda = 0), lm
    damped steps with ``lambda = sqrt(scale e_V^2 / 2 + floor)`` (Sugihara's rule,
    :func:`ccik._kernels.solve.lm.lm_damping`); while ``polishing``, lm's damping is the
    polish record's (``pol``, :mod:`ccik._kernels.solve.polish`). The loop then calls
    :func:`take_step` with it.
    """
    damping = params[PARAM_DAMPING]
    damped = method == METHOD_DLS and damping > 0.0
    if method == METHOD_LM:
        damped = True
        damping = lm_damping(params, err)
    if polishing:
        damping = math.sqrt(pol[POLISH_DAMPING2])
    return StepRule(varies_lengths(method), damped, damping, params[PARAM_RCOND])


@njit(cache=True)
def advance(method, params, x, x_new, dy, dl, L):
    """The next iterate ``x_new = x + beta dx`` (lm: full steps, bending clamped to
    ``|kappa_i l_i| <= limit``); returns False if it is not finite. VVL's virtual
    lengths move by ``beta dl``; with free lengths (``PARAM_FREE_LENGTHS``) ``dy`` is in
    ``(theta, phi, l)`` (bending angles; :func:`ccik._kernels.solve.limits.bending_coordinates`)."""
    n = L.shape[0]
    m = 2 * n
    finite = True
    step = 1.0 if full_steps(method) else params[PARAM_BETA]
    for j in range(m):
        x_new[j] = x[j] + step * dy[j]
        if not math.isfinite(x_new[j]):
            finite = False
    vvl = varies_lengths(method)
    free = params[PARAM_FREE_LENGTHS] != 0.0
    beta = params[PARAM_BETA]
    for i in range(n):
        if vvl:
            x_new[m + i] = x[m + i] + beta * dl[i]
        elif free:  # dy in (theta, phi, l): see limits.bending_coordinates
            x_new[m + i] = x[m + i] + step * dy[m + i]
            x_new[i] = (x[i] * x[m + i] + step * dy[i]) / x_new[m + i]
        else:
            x_new[m + i] = x[m + i]
        if not math.isfinite(x_new[m + i]) or not math.isfinite(x_new[i]):
            finite = False
    if bounds_bending(method):
        clamp_bending(x_new, n, params)
    return finite
