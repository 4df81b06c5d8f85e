"""Write ``report.md`` and its figures into a results directory.

The stored results are read once (:class:`ccik.study.data.StudyData`), and so are the
experiments that ``ccik study`` stored beside them (:func:`ccik.experiments.stored.
load_runs`); every table, figure and claim below only reads them: nothing here solves.
The sections of an experiment whose file is missing or fails its checks are left out,
and the report says which and the command that computes them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ccik.errors import StudyError
from ccik.experiments.report_runs import EXPERIMENTS, ReportRuns
from ccik.experiments.stored import experiment_path, load_runs
from ccik.experiments.validation_case import BETAS, ValidationCase
from ccik.report.beyond import section as beyond_section
from ccik.report.claims import Claim, all_claims
from ccik.report.figure_cache import FigureCache
from ccik.report.figures.failures import criteria_comparison, failure_split
from ccik.report.figures.iterations import iterations_ecdf
from ccik.report.figures.mechanism import mechanism
from ccik.report.figures.success_bars import success_bars
from ccik.report.figures.success_curves import success_curves
from ccik.report.figures.workspace import workspace_failures
from ccik.study.chunks import plan
from ccik.study.data import StudyData
from ccik.study.storage import write_text_file
from ccik.study.summary import summarize_store

REPORT_FILE = "report.md"


@dataclass(frozen=True)
class FigureSpec:
    """A figure of the report: file name, title, how to draw it, caption."""

    file: str
    title: str
    draw: Callable[[StudyData, ReportRuns], Figure]
    caption: str


def figure_specs(data: StudyData, validation: bool = True) -> list[FigureSpec]:
    """Every figure of the report for this study (the mechanism figure only with the
    ``validation`` case's runs)."""
    p = data.protocol
    loose = max(p.tolerances)
    strict = min(p.tolerances)
    limits = tuple(sorted({min(p.iteration_limits), max(p.iteration_limits)}))
    differ = criteria_differ(data)
    return [
        *([FigureSpec("mechanism.png", "How the methods move on the paper's 4-segment example "
                      "(its mechanism figure)",
                      lambda d, r: mechanism(_case(r)),
                      "The 4-segment validation case. Snapshots every 6 iterations (lighter = "
                      "earlier), target in green, any segment bent past 2 pi in vermillion; "
                      "every 3D panel has the same axes, fitted to what they show. (b) "
                      "benchmark Jacobian from the straight start; (c) from a start bending away "
                      "from the target (half the target curvatures in the opposite planes); (d) "
                      "its first coiled configuration; (e) VVL from the straight start with "
                      "lengths L/3; (f) pose error per iteration and VVL's mean virtual length.")]
          if validation else []),
        FigureSpec("workspace.png", "Where the targets lie and which ones failed (as the "
                   "paper's workspace figures)",
                   lambda d, r: workspace_failures(d, max(p.iteration_limits), loose),
                   f"Tips of the targets of group 0 (blue) and the trials not solved within "
                   f"{max(p.iteration_limits)} iterations at tol {loose:g} (vermillion), per "
                   f"method (rows) and n (columns)."),
        FigureSpec("success_curves.png", "Success rate against the iteration limit (as the "
                   "paper's first results figure)",
                   lambda d, r: success_curves(d, "success"),
                   "Success rate against the iteration limit for every n, method (colour) "
                   "and tolerance (line style), ccik's criterion (pose and lengths back at L); "
                   "bands are 95% Wilson intervals; pale vertical bars mark the protocol's "
                   "limits."),
        *([FigureSpec("success_curves_pose.png", "Success versus iterations, the paper's "
                      "criterion", lambda d, r: success_curves(d, "pose"),
                      "As above with the paper's criterion (pose error only): for VVL it "
                      "counts iterates whose virtual lengths are not yet back at L.")]
          if differ else []),
        FigureSpec("success_bars.png", "Success rate at the smallest and largest iteration "
                   "limit, per n (as the paper's bar figure)",
                   lambda d, r: success_bars(d, limits, loose),
                   f"Success within {limits[0]} and {limits[-1]} iterations at tol {loose:g} "
                   "across n (ccik's criterion), with 95% Wilson error bars."),
        FigureSpec("iterations_ecdf.png", "Beyond the paper: iterations to converge",
                   lambda d, r: iterations_ecdf(d, strict),
                   f"Share of all trials converged by each iteration at tol {strict:g}; each "
                   "curve ends at the method's success rate; the legend gives the median of "
                   "the converged trials."),
        FigureSpec("failures.png", "Beyond the paper: coiled and other failures",
                   lambda d, r: failure_split(d, max(p.iteration_limits), strict),
                   "Trials not solved within the largest limit at the smallest tolerance, "
                   "split into those ending coiled (some |kappa l| > 2 pi; hatched) and the "
                   "rest."),
        *([FigureSpec("criteria.png", "Beyond the paper: ccik's criterion against the "
                      "paper's", lambda d, r: criteria_comparison(d, strict, limits),
                      "Success under ccik's criterion (solid) and the paper's pose-only "
                      "criterion (hatched): they differ only for methods with virtual "
                      "lengths.")] if differ else []),
    ]


INTRODUCTION = [
    "This report reproduces the statistical study of *\"A Virtual-Variable-Length method for "
    "robust Inverse Kinematics of multi-segment continuum robots\"* (Feng, Renda, Yang, "
    "Giorgio-Serchi) with ccik, and says which of the paper's claims hold. Terms used below:",
    "",
    "- **e_V**: the norm of the error twist `V_D = log(T_D T_e^-1)` between the target pose "
    "`T_D` and the tip's `T_e` (radians and lengths added, lengths in units of the mean "
    "segment length); a run succeeds when `e_V < tol` (and, for ccik's criterion, the "
    "lengths are back at their nominal values).",
    "- **benchmark Jacobian** (`jacobian`): the paper's baseline, steps `dx = beta J^+ V_D` with "
    "the pseudo-inverse of the Jacobian over curvatures and bending planes.",
    "- **DLS** (`dls`): damped least squares, `dx = beta J^T (J J^T + lambda^2 I)^-1 V_D`, "
    "which trades accuracy for stability near singularities.",
    "- **VVL** (`vvl`): the paper's Virtual-Variable-Length method: the segment lengths become "
    "virtual unknowns that start shorter (at a fraction of L) and are driven back to L.",
    "- **lm**: ccik's method beyond the paper (Levenberg-Marquardt with error-scaled damping "
    "and seeded restarts).",
    "",
]
"""The report's opening: the paper named, and its terms defined in a sentence each."""

CRITERIA_FIGURES = ("success_curves_pose.png", "criteria.png")
"""The figures of the paper's criterion, left out where it agrees with ccik's."""
OPTIONAL_FIGURES = ("mechanism.png", *CRITERIA_FIGURES)
"""The figures a report may leave out (an earlier report's copy is then removed)."""


def _case(runs: ReportRuns) -> ValidationCase:
    if runs.validation is None:  # figure_specs leaves the figure out then
        raise StudyError("the validation case is not stored")
    return runs.validation


def criteria_differ(data: StudyData) -> bool:
    """Whether ccik's criterion and the paper's disagree on some stored trial (they can
    only for methods with virtual lengths); if not, their figures would be the same."""
    p = data.protocol
    return any(not np.array_equal(data.runs(n, m).first_hit, data.runs(n, m).pose_first_hit)
               for n in p.segments for m in p.methods if data.has(n, m))


_TASK_TEXT = {
    "pose": "pose (position and orientation; the paper's)",
    "position": "position only (e_V is the tip's distance in units of the mean segment "
                "length; rotation free)",
    "pointing": "position and the direction of the tip's z axis (rotation about it free)",
}


def _protocol_section(data: StudyData) -> list[str]:
    p = data.store.protocol  # as planned: a partial study's absent n too
    absent = (f" (no chunk of n = {', '.join(map(str, data.absent_segments))} stored yet)"
              if data.absent_segments else "")
    lines = [
        "## Protocol", "",
        "| field | value |", "| --- | --- |",
        f"| segments n | {', '.join(map(str, p.segments))}{absent}, lengths L = "
        f"{_lengths_text(p.segment_lengths)} |",
        f"| methods | {', '.join(p.methods)} |",
        f"| trials | {p.groups} groups x {p.trials:,} per n ({p.solves:,} solves) |",
        f"| targets | FK of theta_i ~ U({p.theta_range[0]:.4g}, {p.theta_range[1]:.4g}) rad, "
        f"phi_i ~ U({p.phi_range[0]:.4g}, {p.phi_range[1]:.4g}) rad (the paper does not "
        "state its ranges) |",
        f"| task | {_TASK_TEXT[p.options.task]} |",
        f"| start | straight (kappa = phi = 0); vvl lengths at "
        f"{p.options.vvl.length_ratio:.4g} L |",
        f"| step factor beta | {p.options.beta:g} (not given by the paper) |",
        f"| DLS damping | {p.options.dls.damping:g} |",
        f"| pseudo-inverse | NumPy's rule, rcond = {p.options.rcond:g} |",
        f"| iteration limits | {', '.join(map(str, sorted(p.iteration_limits)))} |",
        f"| tolerances | {', '.join(f'{t:g}' for t in p.tolerances)} |",
        "| success (ccik) | e_V < tol and max abs(l - L) < tol within the limit |",
        "| success (paper) | e_V < tol within the limit (pose only) |",
        f"| seed | {p.seed} |", "",
    ]
    return lines


def _robot_section(data: StudyData) -> list[str]:
    """The robot of a ``--robot`` study: its description and how many answers lie within
    its limits (the IK keeps them all inside; this checks the stored answers)."""
    p = data.protocol
    if p.robot_description is None:
        return []
    robot = p.robot(p.segments[0])
    lines = ["## Robot", "", f"`{robot!r}`", "",
             "Targets are forward kinematics of configurations drawn uniformly within the "
             "robot's limits (bending angles in theta_range cut to each segment's bounds, "
             "lengths of extensible segments uniform in their ranges, rows outside the "
             "actuator limits drawn again).", "",
             "| method | answers within the limits | success within limits at the largest "
             "limit, smallest tol |", "| --- | --- | --- |"]
    n = robot.n_segments
    tol = data.tol_index(min(p.tolerances))
    for method in p.methods:
        if not data.has(n, method):
            continue
        r = data.runs(n, method)
        inside = r.within_limits
        ok = r.solved(p.max_iter, tol) & inside
        lines.append(f"| {method} | {inside.sum():,} of {inside.size:,} | "
                     f"{100 * ok.mean():.2f}% |")
    return [*lines, ""]


def _scene_section(data: StudyData) -> list[str]:
    """The scene of a ``--scene`` study: what is in it and each method's success, which
    counts only answers that keep the margin."""
    p = data.protocol
    scene = p.scene
    if scene is None:
        return []
    kinds: dict[str, int] = {}
    for ob in scene:
        kinds[ob.kind] = kinds.get(ob.kind, 0) + 1
    what = ", ".join(f"{count} {kind}" for kind, count in kinds.items())
    lines = ["## Scene", "", f"{len(scene)} obstacles ({what}); margin "
             f"{p.options.margin:g}. Targets are forward kinematics of configurations at "
             "least the margin clear of the scene (drawn again until they are). lm solves "
             "with the scene (an answer kept only when clear); the paper's methods take no scene "
             "and solve as in free space. A run counts as a success, at every iteration "
             "limit and tolerance, only when its answer keeps the margin (the exact "
             "clearance); an answer that does not is stored with status COLLISION.", "",
             "| n | method | success at the largest limit, smallest tol |",
             "| --- | --- | --- |"]
    tol = data.tol_index(min(p.tolerances))
    for n in p.segments:
        for method in p.methods:
            if data.has(n, method):
                ok = data.runs(n, method).solved(p.max_iter, tol)
                lines.append(f"| {n} | {method} | {100 * ok.mean():.2f}% |")
    return [*lines, ""]


def _lengths_text(lengths: tuple[float, ...]) -> str:
    if len(lengths) == 1:
        return f"{lengths[0]:g} for every segment"
    return "[" + ", ".join(f"{v:g}" for v in lengths) + "] (the first n for n segments)"


def _claims_section(claims: list[Claim], data: StudyData) -> list[str]:
    p = data.protocol
    if p.scene_description is not None:
        return ["## Which of the paper's claims hold", "",
                "Not judged on this study: the paper's claims are about free space, and in "
                "this study's scene a success must also keep clear of the obstacles. The "
                "study without a scene judges them.", ""]
    if p.options.task != "pose":
        return ["## Which of the paper's claims hold", "",
                f"Not judged on this study: the paper's claims are about full-pose targets, "
                f"and this study's task is {p.options.task!r}. The study with the pose task "
                "(the default) judges them.", ""]
    lines = ["## Which of the paper's claims hold", "",
             f"Measured on this study (beta = {p.options.beta:g}, theta ~ "
             f"U({p.theta_range[0]:.3g}, {p.theta_range[1]:.3g}), straight start, vvl lengths "
             f"from {p.options.vvl.length_ratio:.3g} L), under the paper's pose-only "
             "criterion unless stated. "
             "Differences between methods are paired (same targets): intervals are 95%, "
             "significance is McNemar's exact test at p < 0.01. Each verdict follows the rule "
             "listed below the table: the rules are code (`ccik/report/claims.py`) applied to "
             "the stored results, not a judgement made after looking at them.", ""]
    lines += claims_table(claims)
    lines += ["", "Rules:", ""]
    lines += [f"{i}. {c.rule}" for i, c in enumerate(claims, 1)]
    lines.append("")
    return lines


def claims_table(claims: list[Claim]) -> list[str]:
    """The claims as a Markdown table (number, source, claim, measurement, verdict)."""
    lines = ["| # | source | claim | measured | verdict |", "| --- | --- | --- | --- | --- |"]
    for i, c in enumerate(claims, 1):
        lines.append(f"| {i} | {c.source} | {c.claim} | {c.measurement} | **{c.verdict}** |")
    return lines


def _summary_section(data: StudyData) -> list[str]:
    p = data.protocol
    summary = summarize_store(data.store)
    limits = sorted(p.iteration_limits)
    lines = ["## Success rates", "",
             "ccik's criterion, % of trials (95% Wilson interval); the full table is "
             "`summary.csv`.", ""]
    header = "| n | method | " + " | ".join(
        f"tol {t:g}, <= {lim}" for t in p.tolerances for lim in (limits[0], limits[-1])) + " |"
    lines += [header, "| --- " * (2 + 2 * len(p.tolerances)) + "|"]
    s = summary[summary.criterion == "success"]
    for n in p.segments:
        for method in p.methods:
            cells = []
            for t in p.tolerances:
                for lim in (limits[0], limits[-1]):
                    r = s[(s.n_segments == n) & (s.method == method) & (s.tol == t)
                          & (s.max_iter == lim)]
                    if r.empty:
                        cells.append("-")
                        continue
                    rate, lo, hi = (float(r.success_rate.iloc[0]), float(r.ci_low.iloc[0]),
                                    float(r.ci_high.iloc[0]))
                    cells.append(f"{100 * rate:.1f} ({100 * lo:.1f}-{100 * hi:.1f})")
            lines.append(f"| {n} | {method} | " + " | ".join(cells) + " |")
    lines.append("")
    coiled_ok = []
    for n in p.segments:
        for method in p.methods:
            runs = data.runs(n, method)
            solved = runs.solved(max(limits), p.tolerances.index(min(p.tolerances)))
            if solved.any():
                coiled_ok.append(f"{method} n = {n}: {100 * runs.coiled[solved].mean():.1f}%")
    lines += ["Solutions that are themselves coiled (a segment bent past 2 pi while the pose "
              f"matches; share of the trials solved at tol {min(p.tolerances):g}): "
              + ", ".join(coiled_ok) + ".", ""]
    return lines


def _validation_section(data: StudyData, case: ValidationCase) -> list[str]:
    methods = data.protocol.methods
    sweep = case.sweep
    lines = ["## The validation case against the step factor", "",
             "The paper's iteration counts for its 4-segment example depend on beta, which it "
             "does not give; ccik does not tune beta to them. Straight start, tol 1e-8, at "
             "most 500 iterations (iterations, or the final e_V of a failure; lm ignores "
             "beta):", "",
             "| method | " + " | ".join(f"beta {b:g}" for b in BETAS) + " |",
             "| --- " * (1 + len(BETAS)) + "|"]
    for m in methods:
        cells = []
        for b in BETAS:
            r = sweep[(m, b)]
            cells.append(f"{r.iterations}" if r.success else f"fails ({r.error:.2g})")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", f"Sensitivity at beta = {case.beta:g}: the same runs from the straight "
              "start with its bending planes perturbed by 1e-12 rad (8 seeded draws). The "
              "exactly straight start with equal planes has a Jacobian of rank exactly 2; "
              "perturbing the planes leaves singular values of about 1e-12, which NumPy's "
              "cutoff (1e-15) keeps, so the pseudo-inverse takes a first step of order 1e12 in "
              "curvature. The paper's undamped methods then depend on rounding-level details "
              "of the start; damped steps (dls, lm) are less or not affected:",
              "", "| method | outcomes (iterations, or fails) |", "| --- | --- |"]
    for m in methods:
        outcomes = ", ".join(str(r.iterations) if r.success else "fails"
                             for r in case.perturbed[m])
        lines.append(f"| {m} | {outcomes} |")
    lines.append("")
    return lines


def partial_notice(data: StudyData) -> list[str]:
    """The report's warning that chunks are missing (none for a complete study)."""
    if not data.missing:
        return []
    total = len(plan(data.store.protocol, data.store.chunk_trials))
    shown = ", ".join(data.missing[:12]) + (", ..." if len(data.missing) > 12 else "")
    absent = data.absent_segments
    left_out = (f" n = {', '.join(map(str, absent))} {'has' if len(absent) == 1 else 'have'} "
                f"no stored chunk and {'is' if len(absent) == 1 else 'are'} left out of them;"
                if absent else "")
    return [f"**Partial results: {len(data.missing)} of {total} chunks are missing or failed "
            f"their checksum** ({shown}). Every table, figure and verdict below uses only the "
            f"{total - len(data.missing)} chunks stored;{left_out} `ccik study --resume "
            f"{data.root}` (or `ccik study` with the same options and `--out`) completes "
            f"them.", ""]


def experiments_notice(data: StudyData, runs: ReportRuns) -> list[str]:
    """The report's notice of the experiments whose outputs are not stored, naming the
    sections left out and the command that computes them (none when all are stored)."""
    if not runs.absent:
        return []
    by_name = {e.name: e for e in EXPERIMENTS}
    files = "; ".join(f"`{experiment_path(data.root, name).relative_to(data.root)}` "
                      f"({'not computed' if why == 'no file' else why})"
                      for name, why in runs.absent.items())
    left_out = "; ".join(by_name[name].sections for name in runs.absent)
    command = f"`ccik study --resume {data.root}`"
    how = (f"they are computed once every chunk is stored: {command} completes the chunks, "
           "then computes them" if data.missing else
           f"{command} computes them (the stored chunks are kept)")
    return [f"**Missing sections: {len(runs.absent)} of the report's experiments are not "
            f"stored** ({files}). Left out: {left_out}. The report only reads stored "
            f"results; {how}, then writes this report again.", ""]


def write_report(root: Path, *, figures: bool = True, data: StudyData | None = None,
                 runs: ReportRuns | None = None) -> Path:
    """Write ``root/report.md`` (and the PNG figures beside it) from ``data`` (default: the
    directory, loaded) and the experiments' ``runs`` (default: those stored in it, see
    :func:`ccik.experiments.stored.load_runs`); returns its path. A directory that cannot
    be written is a :class:`ccik.StudyError` saying so."""
    data = StudyData(root) if data is None else data
    try:
        return _write_report(Path(root), figures, data, load_runs(data) if runs is None
                             else runs)
    except OSError as exc:
        raise StudyError(f"cannot write the report into {root} ({exc.strerror or exc}); "
                         f"make the directory writable, or copy the results elsewhere") from exc


def _write_report(root: Path, figures: bool, data: StudyData, runs: ReportRuns) -> Path:
    p = data.protocol
    judged = p.options.task == "pose" and p.scene_description is None
    claims = all_claims(data, runs.validation) if judged else []
    lines = [f"# ccik study report: {root.name}", "", *INTRODUCTION]
    lines += partial_notice(data)
    lines += experiments_notice(data, runs)
    lines += [f"{data.table.num_rows:,} IK solves stored in `{root}` (chunks of Parquet, "
              "`protocol.json`); this report is generated by `ccik report` from those files.",
              ""]
    lines += _protocol_section(data)
    lines += _robot_section(data)
    lines += _scene_section(data)
    lines += _claims_section(claims, data)
    lines += _summary_section(data)
    if figures:
        lines += ["## Figures", ""]
        if not criteria_differ(data):
            lines += ["ccik's criterion (pose and lengths back at L) and the paper's (pose "
                      "only) agree on every stored trial (no method here has virtual lengths "
                      "away from L at a pose hit), so the figures of the paper's criterion "
                      "would repeat those below and are left out.", ""]
        specs = figure_specs(data, runs.validation is not None)
        cache = FigureCache(root, data)
        for stale in set(OPTIONAL_FIGURES) - {spec.file for spec in specs}:
            (root / stale).unlink(missing_ok=True)  # left by an earlier report
            cache.forget(stale)
        for spec in specs:
            if not cache.current(spec.file):  # drawn again only if its inputs changed
                fig = spec.draw(data, runs)
                fig.savefig(root / spec.file, dpi=150)
                cache.record(spec.file)
            lines += [f"### {spec.title}", "", f"![{spec.title}]({spec.file})", "",
                      spec.caption, ""]
        cache.save()
    if runs.validation is not None:
        lines += _validation_section(data, runs.validation)
    if runs.lm is not None:
        lines += beyond_section(data, runs.lm)
    lines += ["## Notes", "",
              "- The paper's printed V^kappa (eq. vk) has kappa^-1 where kappa^-2 is right, and "
              "its kappa -> 0 limit is -(l^2/2) R(phi) e_x, not 0; ccik uses the corrected form "
              "(checked against finite differences).",
              "- e_V adds radians and lengths: ccik measures lengths in units of the robot's "
              "mean segment length (`Robot.length_unit`), which is the paper's e_V for unit "
              "segments and makes every method independent of the unit of length.",
              f"- Every run goes to {p.max_iter} iterations (or until every tolerance is met); "
              "the success at a smaller limit is read from the first iteration at which the "
              "tolerance was met, so it is exactly what a run stopped at that limit would give.",
              ""]
    path = root / REPORT_FILE
    write_text_file(path, "\n".join(lines))
    return path
