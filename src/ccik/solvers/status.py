"""Outcome of an IK solve."""

from __future__ import annotations

import enum

from ccik._kernels.solve import loop as _kernel


class Status(enum.IntEnum):
    """How an IK run ended (the values are the kernel's status codes)."""

    CONVERGED = _kernel.STATUS_CONVERGED
    """The final configuration meets the success criterion at ``tol``."""
    MAX_ITERATIONS = _kernel.STATUS_MAX_ITERATIONS
    """``max_iter`` steps were taken without meeting it."""
    NON_FINITE = _kernel.STATUS_NON_FINITE
    """A step produced NaN or infinity; the last finite configuration is returned."""
    COILED = _kernel.STATUS_COILED
    """The pose converged, but a segment without a bending limit is bent past a turn
    (``|kappa l| > 2 pi``, coiled onto itself): no configuration a real segment takes, so
    not a success (``SolveOptions(coiled_success=True)``, the paper's convention, counts
    it as one)."""

    COLLISION = _kernel.STATUS_COLLISION
    """No start clear of the scene was found (the straight start and every restart drawn
    collide; the configuration returned collides): the target was not attempted. An
    answer that does not keep ``margin`` from the scene is never a success."""

    def __str__(self) -> str:
        return self.name
