"""The validation case's claims judged on runs from perturbed starts (issue 26, item 23):
the starts, the stored outcomes against an independent vvl, and the verdict rule."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.stats import binomtest

import ccik
from ccik import paper_case
from ccik.experiments import codec
from ccik.experiments.perturbation import RUNS, perturbed_runs
from ccik.experiments.validation_case import CaseRun, ValidationCase, validation_case
from ccik.report.claims import (
    FAILS,
    HOLDS,
    NA,
    PARTLY,
    THIRTY_CLAIM,
    claim_validation,
    share_verdict,
)
from ccik.study.protocol import Protocol
from tests.oracles import fk_webster_jones, log_se3
from tests.solver_oracles import vvl_run

TOL = 1e-8
"""The validation case's tolerance."""


def case_options(beta: float, ratio: float) -> ccik.SolveOptions:
    """The study's options as the validation case uses them."""
    return Protocol().options.replace(beta=beta, tol=TOL, tols=(),
                                      vvl=ccik.VVLOptions(length_ratio=ratio))


def stored_case(options: ccik.SolveOptions) -> ValidationCase:
    """The validation case of ``options`` after a trip through its JSON file format."""
    case = validation_case(("vvl",), options)
    return codec.decode_case(json.loads(json.dumps(codec.encode_case(case))))


def starts(method: str, options: ccik.SolveOptions, kappa0: np.ndarray | None = None,
           phi0: np.ndarray | None = None) -> np.ndarray:
    """(RUNS, 3n) starts of the perturbed runs: the first rows of their traces."""
    runs = perturbed_runs(paper_case.robot(), paper_case.target(), method,
                          options.replace(max_iter=0), kappa0, phi0, history=True)
    assert all(r.history is not None for r in runs)
    return np.array([np.concatenate([r.history.kappa[0], r.history.phi[0],
                                     r.history.lengths[0]]) for r in runs if r.history])


def test_perturbed_starts_are_relative_seeded_and_keep_the_zeros() -> None:
    options = case_options(0.5, 1 / 3)
    away = paper_case.OPPOSITE_KAPPA0, paper_case.OPPOSITE_PHI0
    x = starts("jacobian", options, *away)
    nominal = np.concatenate([*away, paper_case.LENGTHS])
    change = x / nominal - 1.0
    assert x.shape == (RUNS, 12)
    assert 1e-13 < np.abs(change[:, :8]).max() < 1e-11  # 1e-12 relative, every run moved
    assert np.unique(x[:, 0]).size == RUNS
    assert np.all(x[:, 8:] == 1.0)  # the jacobian's lengths are the robot's
    np.testing.assert_array_equal(x, starts("jacobian", options, *away))  # seeded

    straight = starts("vvl", options)
    assert np.all(straight[:, :8] == 0.0)  # exactly straight, equal planes
    ratio = straight[:, 8:] / (paper_case.LENGTHS / 3)
    assert 1e-13 < np.abs(ratio - 1.0).max() < 1e-11
    np.testing.assert_array_equal(ratio, ratio[:, :1].repeat(4, axis=1))  # one factor


def test_stored_outcomes_match_an_independent_vvl_where_rounding_does_not_matter() -> None:
    """At beta 0.7 with lengths L/2 the outcome does not depend on the perturbation: an
    independent NumPy vvl from the same starts takes exactly the stored steps."""
    options = case_options(0.7, 0.5)
    vvl = stored_case(options).mechanism[2]
    assert len(vvl.around) == RUNS
    x0 = starts("vvl", options)
    for i in (0, RUNS // 2, RUNS - 1):
        converged, steps = vvl_run(paper_case.target(), paper_case.LENGTHS, x0[i], 0.7, TOL,
                                   options.max_iter)
        assert (vvl.around[i].success, vvl.around[i].iterations) == (converged, steps)
        assert converged
        assert steps <= 30


def test_stored_outcomes_are_borne_out_by_independent_kinematics_where_they_are_chaotic(
        ) -> None:
    """At the study's beta 0.5 with L/3 the runs are chaotic at rounding level, so no other
    implementation follows them step by step; instead each stored outcome is checked on
    its run's own trace with independent kinematics: a converged run meets the criterion
    after its last step and not before it, a failed one misses it at its end."""
    options = case_options(0.5, 1 / 3)
    around = stored_case(options).mechanism[2].around
    converged = [i for i, r in enumerate(around) if r.success]
    failed = [i for i, r in enumerate(around) if not r.success]
    assert converged
    assert failed  # the outcome depends on the perturbation
    x0 = starts("vvl", options)
    L, T = paper_case.LENGTHS, paper_case.target()

    def meets(kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray) -> bool:
        """The criterion by the closed-form arcs (a failed run ends coiled ~1e12 times,
        where only they stay meaningful) and scipy's logm."""
        V = log_se3(T @ np.linalg.inv(fk_webster_jones(kappa, phi, lengths)))
        return bool(np.linalg.norm(V) < TOL and np.abs(lengths - L).max() < TOL)

    for i in converged[:2] + failed[:2]:
        ratio = float(x0[i, 8] / L[0])
        traced = ccik.solve(paper_case.robot(), T, "vvl",
                            options.replace(vvl=ccik.VVLOptions(length_ratio=ratio)),
                            kappa0=np.zeros(4), phi0=np.zeros(4), history=True)
        assert (traced.success, traced.iterations) == (around[i].success, around[i].iterations)
        h, k = traced.history, traced.iterations
        assert h is not None
        np.testing.assert_array_equal(h.lengths[0], x0[i, 8:])
        assert meets(h.kappa[k], h.phi[k], h.lengths[k]) == around[i].success
        if around[i].success:
            assert not meets(h.kappa[k - 1], h.phi[k - 1], h.lengths[k - 1])


def test_share_verdict_follows_the_stated_rule() -> None:
    """holds: the 95% Wilson interval (scipy's) lies above 1/2; partly: some run; else
    does not hold."""
    for k in range(RUNS + 1):
        low = binomtest(k, RUNS).proportion_ci(0.95, method="wilson").low
        want = HOLDS if low > 0.5 else PARTLY if k else FAILS
        assert share_verdict(k, RUNS) == want
    assert (share_verdict(40, 64), share_verdict(39, 64)) == (HOLDS, PARTLY)  # lo .503, .487
    assert share_verdict(0, 0) == NA


def hand_built(nominal_iterations: int, around: list[int | None]) -> ValidationCase:
    """A validation case whose vvl run takes ``nominal_iterations`` and whose perturbed
    runs take the given iterations (None: fails)."""
    base = ccik.solve(paper_case.robot(), paper_case.target(), "jacobian")

    def run(its: int | None, coiled: bool = False) -> ccik.IKResult:
        return dataclasses.replace(base, success=its is not None, coiled=coiled,
                                   iterations=500 if its is None else its)

    return ValidationCase(0.5, (
        CaseRun("jacobian, straight start", "jacobian", run(41)),
        CaseRun("jacobian, start bending away", "jacobian", run(None, True),
                tuple(run(None, True) for _ in range(RUNS))),
        CaseRun("vvl, straight start, lengths L/3", "vvl", run(nominal_iterations),
                tuple(run(its) for its in around))), {}, {})


def test_within_30_is_judged_on_the_share_of_perturbed_runs_not_the_single_run() -> None:
    lucky = claim_validation(hand_built(20, [25] * 10 + [None] * 54))[2]
    assert lucky.claim == THIRTY_CLAIM
    assert lucky.verdict == PARTLY  # the one run within 30 is not the rule: 10 of 64
    ci = binomtest(10, 64).proportion_ci(0.95, method="wilson")
    assert f"within 30 iterations in 10 of 64 (16% [{100 * ci.low:.0f}%, " \
           f"{100 * ci.high:.0f}%])" in lucky.measurement
    assert "converged in 10 of 64" in lucky.measurement
    assert "in 25 iterations" in lucky.measurement
    assert "The unperturbed run: 20" in lucky.measurement
    assert "Wilson interval" in lucky.rule

    unlucky = claim_validation(hand_built(86, [20] * 30 + [28] * 20 + [70] * 4 + [None] * 10))
    thirty = unlucky[2]
    assert thirty.verdict == HOLDS  # 50 of 64 within 30, though the single run takes 86
    assert thirty.value == pytest.approx(50 / 64)
    assert "converged in 54 of 64" in thirty.measurement
    assert "in 20-70 iterations (median 20)" in thirty.measurement
    assert unlucky[1].verdict == HOLDS  # every run from the start bending away coils


def test_a_stored_case_without_perturbed_runs_does_not_decode() -> None:
    """A file of an older ccik holds no runs to judge the claims on: it is refused (and
    then recomputed by the next ``ccik study``, as any file that does not decode)."""
    record = codec.encode_case(stored_case(case_options(0.7, 0.5)))
    assert [len(r["around"]) for r in record["mechanism"]] == [0, RUNS, RUNS]
    for run in record["mechanism"]:
        del run["around"]
    with pytest.raises(ValueError, match="older ccik, without the runs from perturbed starts"):
        codec.decode_case(record)
