"""Redundancy resolution over a batch of solved targets, serially on the calling thread.

:func:`resolve_serial` runs :func:`ccik._kernels.solve.nullspace.resolve_one` on each
target marked ``todo`` (the converged ones), with one scratch for the whole call, so a
target's answer does not depend on the others. It releases the GIL (``nogil``), so a
caller may run slices of a batch on threads of its own.
"""

from numba import njit

from ccik._kernels.solve.nullspace import resolve_one, resolve_scratch


@njit(cache=True, nogil=True)
def resolve_serial(settings, L, start_lengths, targets, reference, iterations, todo, x,
                   first_hit, pose_first_hit, measures, accepted, solve_iterations, workspace,
                   limited, paper):
    """Resolve every target ``t`` of ``targets`` (N, 4, 4) with ``todo[t]`` from its
    answer ``x[t]`` (N, 3n) in place (with its ``first_hit``, ``pose_first_hit`` (N, T)
    and ``measures`` (N, 4) rows); ``accepted[t]`` receives the number of accepted
    steps and ``solve_iterations[t]`` the last accepted re-solve's iterations. The
    re-solves take a workspace of ``workspace`` and the variant ``limited``, ``paper``
    (:func:`ccik._kernels.solve.loop.solve_one`)."""
    n = L.shape[0]
    rs = resolve_scratch(settings, n, workspace)
    for t in range(targets.shape[0]):
        if not todo[t]:
            accepted[t] = 0
            solve_iterations[t] = 0
            continue
        a, it = resolve_one(settings, L, start_lengths, targets[t], reference, iterations,
                            x[t], first_hit[t], pose_first_hit[t], measures[t], rs, limited,
                            paper)
        accepted[t] = a
        solve_iterations[t] = it
