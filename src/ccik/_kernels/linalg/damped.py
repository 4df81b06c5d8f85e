"""The damped least-squares step ``dy = A^T (A A^T + lambda^2 I)^-1 V`` of a wide ``A``.

``A`` (6, m), m >= 6, is the Jacobian of DLS and lm; ``dy`` minimises ``|A dy - V|^2 +
lambda^2 |dy|^2``. Two ways:

* Normal equations (fast, about a fifth of the time of the QR below): the Gram matrix
  ``G = A A^T`` (21 dot products), a Cholesky factorisation of ``G + lambda^2 I``, two
  triangular solves for z and ``dy = A^T z``. Forming G, factorising and solving perturb
  ``G + lambda^2 I`` by ``E`` with ``|E|_2 <= (m + 20) eps (|A|_F^2 + 6 lambda^2)``
  (Higham, *Accuracy and Stability of Numerical Algorithms*, thms 3.5, 8.5, 10.3;
  ``|A|_F^2 = trace G``). They are used only when that bound is at most ``lambda^2 /
  2``: the factorisation then cannot break down and z solves the system of a damping
  matrix between ``lambda^2 / 2`` and ``3 lambda^2 / 2``. Where A is well conditioned
  (the usual case) the step is accurate to ``cond(A)^2 eps``; where it is near
  singular, its part along the near-null directions, which the damping alone governs,
  is accurate to a factor of order 1, as from a different but equally valid damping.
* Otherwise (or if a pivot is not positive anyway), the backward-stable route: the QR
  ``A^T = Q R``; ``dy = Q y`` with ``y`` the least-squares solution of ``[R^T; lambda
  I] y = [V; 0]`` by a second, banded QR
  (:func:`ccik._kernels.linalg.householder.qr_of_damped_transpose`), accurate to
  ``cond([A; lambda I]) eps``.

At lm's damping floor (``lambda^2 >= 1e-12``, kernel units) the bound holds for
``|A|_F^2`` up to about 70-90 (m = 14..6): every step of the study's robots up to 5
segments, and all but the last steps of most 6- and 7-segment solves (``|A|_F^2`` there
is about 70 and 90 at the solutions); DLS's fixed lambda keeps it for any reasonable
Jacobian. Checked against NumPy's least squares (tests/test_damped_step.py), and lm's
iteration counts are unchanged on the study's targets (n = 2..7, pose, position and
pointing tasks) from the QR-only step this replaced.
"""

import math

from numba import njit

from ccik._kernels.linalg.householder import (
    apply_q,
    apply_qt_damped,
    qr_of_damped_transpose,
    qr_of_transpose,
    solve_upper,
)

EPS = 2.220446049250313e-16


@njit(cache=True)
def damped_step(A, m, V, damping, H, R, tau, D, R2, tau2, b, y, dy):
    """``dy[:m] = A^T (A A^T + damping^2 I)^-1 V`` for ``A`` (6, >= m), damping > 0.

    Scratch: ``H`` (6, >= m), ``D`` (6, 12), ``R``, ``R2`` (6, 6), ``tau``, ``tau2``,
    ``y`` (6,), ``b`` (12,). Returns True if the normal equations were used (their bound
    held), False if the QR was.
    """
    if normal_equations_solve(A, m, V, damping, R2, y):
        for j in range(m):
            acc = 0.0
            for i in range(6):
                acc += A[i, j] * y[i]
            dy[j] = acc
        return True
    qr_of_transpose(A, m, H, R, tau)
    qr_of_damped_transpose(R, R.shape[0], damping, D, R2, tau2)
    for i in range(6):
        b[i] = V[i]
        b[6 + i] = 0.0
    apply_qt_damped(D, tau2, R.shape[0], b)
    solve_upper(R2, b, y)
    apply_q(H, tau, m, y, dy)
    return False


@njit(cache=True)
def normal_equations_solve(A, m, V, damping, G, z):
    """``z = (A A^T + damping^2 I)^-1 V`` by Cholesky, if the bound of the module doc
    holds (returns False, ``z`` undefined, otherwise). ``G`` (6, 6) receives the factor
    ``L`` in its lower triangle and ``1 / L_ii`` on its diagonal."""
    lam2 = damping * damping
    trace = 0.0
    for i in range(6):
        for j in range(i + 1):
            acc = 0.0
            for k in range(m):
                acc += A[i, k] * A[j, k]
            G[i, j] = acc
        trace += G[i, i]
    if not (m + 20) * EPS * (trace + 6.0 * lam2) <= 0.5 * lam2:
        return False
    for i in range(6):
        G[i, i] += lam2
    for j in range(6):
        pivot = G[j, j]
        for k in range(j):
            pivot -= G[j, k] * G[j, k]
        if not pivot > 0.0:
            return False
        inv = 1.0 / math.sqrt(pivot)
        G[j, j] = inv
        for i in range(j + 1, 6):
            acc = G[i, j]
            for k in range(j):
                acc -= G[i, k] * G[j, k]
            G[i, j] = acc * inv
    for i in range(6):  # L y = V
        acc = V[i]
        for k in range(i):
            acc -= G[i, k] * z[k]
        z[i] = acc * G[i, i]
    for i in range(5, -1, -1):  # L^T z = y
        acc = z[i]
        for k in range(i + 1, 6):
            acc -= G[k, i] * z[k]
        z[i] = acc * G[i, i]
    return True
