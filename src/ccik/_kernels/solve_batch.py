"""Drivers of :func:`ccik._kernels.solver.solve_one` over a batch of targets.

``solve_parallel`` spreads targets over numba's threads; ``solve_serial``
runs them in order on the calling thread (used for a single target, where a
parallel launch costs more than the solve). Both call the same compiled
``solve_one`` on each target with its own workspace, so a target's result
is bitwise independent of the batch size, its position and the thread count.
"""

from numba import njit, prange

from ccik._kernels.solver import solve_one


@njit(cache=True)
def _solve_target(t, method, L, targets, x0, beta, damping, rcond, max_iter, thresholds,
                  x_out, first_hit, pose_first_hit, history, status, iterations, measures,
                  params):
    h = history[t] if history.shape[1] > 0 else history[0]
    st, it, err, lerr, pos, rot = solve_one(
        method, L, targets[t], x0[t], beta, damping, rcond, max_iter, thresholds,
        x_out[t], first_hit[t], pose_first_hit[t], h, params)
    status[t] = st
    iterations[t] = it
    measures[t, 0] = err
    measures[t, 1] = lerr
    measures[t, 2] = pos
    measures[t, 3] = rot


@njit(cache=True, parallel=True)
def solve_parallel(method, L, targets, x0, beta, damping, rcond, max_iter, thresholds,
                   x_out, first_hit, pose_first_hit, history, status, iterations, measures,
                   params, n_items):
    """Solve every target; outputs are (N, ...) arrays filled in place.

    ``measures`` (N, 4) receives ``[e_V, length error, position error, rotation
    error]`` of each returned configuration.

    ``history`` is (N, max_iter + 1, 3n + 1), or (1, 0, 3n + 1) for none.
    Targets are dealt round-robin to ``n_items`` work items (a few per
    thread), which balances the load when iteration counts differ.
    """
    n_targets = targets.shape[0]
    for item in prange(n_items):
        for t in range(item, n_targets, n_items):
            _solve_target(t, method, L, targets, x0, beta, damping, rcond, max_iter,
                          thresholds, x_out, first_hit, pose_first_hit, history, status,
                          iterations, measures, params)


@njit(cache=True)
def solve_serial(method, L, targets, x0, beta, damping, rcond, max_iter, thresholds,
                 x_out, first_hit, pose_first_hit, history, status, iterations, measures,
                 params):
    """As :func:`solve_parallel`, on the calling thread."""
    for t in range(targets.shape[0]):
        _solve_target(t, method, L, targets, x0, beta, damping, rcond, max_iter, thresholds,
                      x_out, first_hit, pose_first_hit, history, status, iterations,
                      measures, params)
