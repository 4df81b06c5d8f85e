"""Category 2: bad input to the public API.

A case is a Python snippet: ``setup`` builds the input (numbers, arrays, robots; an
error here is the campaign's, reported as ``campaign error``), then ``call`` makes
one call of the public API and keeps its value as ``out``. Every case has an
expectation:

* ``bad`` (NaN, infinity, None, {}, strings, booleans, complex, datetime64, wrong
  shapes, values outside a documented range): must raise a :class:`ccik.CcikError`;
  returning is a ``silent acceptance``;
* ``good`` (a valid value, also float32, integers, big-endian, views): must return;
  a ``CcikError`` is a ``wrong refusal``;
* ``either`` (undocumented corners: a scalar for an (n,) array, denormals, lengths of
  1e-300 or 1e300 units): a ``CcikError`` or a sane return are both right;
* ``far`` (a target out of any reach, e.g. 1e155 robot lengths away): a ``CcikError``
  or a result with ``success`` False; ``success`` True is a ``wrong success``;
* ``near`` (a rotation off by at most 1e-5: rounded to 6 decimals, float32): a refusal
  is right, an acceptance is counted as ``accepted near-rotation`` (not a fault).

Whatever returns is scanned (numbers in arrays, results, steps, robots, options;
histories are left out, their unused rows are NaN by design): a NaN, a finite value
beyond ``1e300 x scale`` or a non-zero one below ``1e-300 / scale`` (uninitialised
memory reads like 6.9e-310), or a status that is not a :class:`ccik.Status`, is
``garbage`` (``scale`` is 1, or the robot's size for robots of extreme units). Any
exception that is not a ``CcikError`` is a ``traceback``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.fault_cases.forking import Finished, Job, run_jobs
from benchmarks.fault_cases.outcome import (
    CAMPAIGN_ERROR,
    GARBAGE,
    HANG,
    NEAR_ROTATION,
    OK,
    SILENT,
    TRACEBACK,
    WRONG_REFUSAL,
    WRONG_SUCCESS,
    Outcome,
)
from benchmarks.fault_cases.robot_files import EITHER, INVALID, VALID, write_robot_files
from benchmarks.fault_cases.workspace import Workspace

CATEGORY = "2 API input"
BAD, GOOD, ANY, FAR, NEAR = "bad", "good", "either", "far", "near"
PREFIX = "@@case "

PRELUDE = """\
import numpy as np
import ccik
EXAMPLES = {examples!r}
R2 = ccik.Robot([0.05, 0.03])
R4 = ccik.Robot([1.0, 1.0, 1.0, 1.0])
RT = ccik.Robot.from_file(EXAMPLES + "/tendon-3section.toml")
K4 = np.array([0.5, 0.4, 0.3, 0.2]); P4 = np.array([0.1, 0.2, 0.3, 0.4])
K3 = np.array([2.0, 3.0, 1.0]); P3 = np.array([0.3, -1.0, 2.0])
T4 = R4.fk(K4, P4)
"""


@dataclass
class ApiCase:
    id: str
    family: str
    setup: str
    """Statements building the input (names for ``call``)."""
    call: str
    """One expression calling ccik: its value is the case's ``out``."""
    expect: str
    scale: float = 1.0
    """Size of the numbers a sane answer may hold (see the module doc); 0: NaN only."""
    group: str = ""
    """The call the case belongs to (distinct faults are counted per group)."""
    variant: str = ""
    """The value or setting that makes it this case."""

    def script(self, examples: str) -> str:
        """The case as a standalone script."""
        return (f"{PRELUDE.format(examples=examples)}{self.setup}\n"
                f"out = {self.call}\nprint(out)\n")


# -- the values ------------------------------------------------------------------------------


def array_values(n: int, role: str) -> dict[str, tuple[str, str]]:
    """Name -> (expression, expectation) for an (n,) argument: ``role`` kappa, phi or
    lengths (where zero and negative values are bad)."""
    lengths = role == "lengths"
    one = "np.ones" if lengths else "np.zeros"
    sign_bad = BAD if lengths else GOOD
    v: dict[str, tuple[str, str]] = {
        "valid": (f"np.full({n}, 0.5)", GOOD),
        "NaN": (f"np.full({n}, np.nan)", BAD),
        "one NaN": (f"np.r_[np.nan, {one}({n - 1})]", BAD),
        "inf": (f"np.full({n}, np.inf)", BAD),
        "-inf": (f"np.full({n}, -np.inf)", BAD),
        "None": ("None", GOOD if lengths else BAD),
        "{}": ("{}", BAD),
        "string": ("'abc'", BAD),
        "numeric strings": (f"['0.5'] * {n}", BAD),
        "bytes": ("b'x'", BAD),
        "[]": ("[]", BAD),
        "batch (1, n)": (f"np.full((1, {n}), 0.5)", GOOD),
        "(n, 1)": (f"np.full(({n}, 1), 0.5)", GOOD if n == 1 else BAD),
        "n + 1 entries": (f"np.full({n + 1}, 0.5)", BAD),
        "scalar": ("0.5", ANY),
        "True": ("True", BAD),
        "booleans": (f"[True] * {n}", BAD),
        "complex": (f"np.full({n}, 0.5 + 1j)", BAD),
        "object with a string": (f"np.array([0.5] * {n - 1} + ['a'], dtype=object)", BAD),
        "datetime64": (f"np.array(['2020-01-01'] * {n}, dtype='datetime64[D]')", BAD),
        "timedelta64": (f"np.array([1] * {n}, dtype='timedelta64[s]')", BAD),
        "string array": (f"np.array(['0.5'] * {n})", BAD),
        "float32": (f"np.full({n}, 0.3, dtype=np.float32)", GOOD),
        "float16": (f"np.full({n}, 0.3, dtype=np.float16)", GOOD),
        "longdouble": (f"np.full({n}, 0.3, dtype=np.longdouble)", GOOD),
        "integers": (f"np.arange(1, {n + 1})", GOOD),
        "int8": (f"np.ones({n}, dtype=np.int8)", GOOD),
        "uint64 max": (f"np.full({n}, 2**64 - 1, dtype=np.uint64)", ANY),
        "big-endian": (f"np.full({n}, 0.3, dtype='>f8')", GOOD),
        "strided view": (f"np.full({2 * n}, 0.3)[::2]", GOOD),
        "read-only": (f"np.full({n}, 0.3); x.flags.writeable = False", GOOD),
        "Fortran batch": (f"np.asfortranarray(np.full((3, {n}), 0.3))", GOOD),
        "1e308": (f"np.full({n}, 1e308)", ANY),
        "denormal": (f"np.full({n}, 1e-320)", ANY if lengths else GOOD),
        "-0.0": (f"np.full({n}, -0.0)", sign_bad),
        "negative": (f"np.full({n}, -0.5)", sign_bad),
        "zeros": (f"np.zeros({n})", sign_bad),
        "10**30 integers": (f"[10**30] * {n}", ANY),
        "ragged lists": ("[[0.5], [0.5, 0.5]]", BAD),
        "generator": (f"(0.5 for _ in range({n}))", BAD),
        "set": (f"set(range(1, {n + 1}))", BAD),
        "dict": (f"{{i: 0.5 for i in range({n})}}", BAD),
        "masked": (f"np.ma.masked_array(np.full({n}, 0.5), mask=[True] + [False] * {n - 1})",
                   ANY),
        "matrix": (f"np.matrix(np.full({n}, 0.5))", ANY),
        "empty batch (0, n)": (f"np.zeros((0, {n})) + 0.5", ANY),
    }
    return v


def scalar_values() -> dict[str, str]:
    """Name -> expression of single values an option may be given."""
    return {"NaN": "float('nan')", "inf": "float('inf')", "-inf": "-float('inf')",
            "-1": "-1", "0": "0", "-0.0": "-0.0", "None": "None", "string": "'abc'",
            "numeric string": "'1'", "True": "True", "[]": "[]", "{}": "{}",
            "1e300": "1e300", "1e-300": "1e-300", "10**30": "10**30",
            "np.float64 NaN": "np.float64('nan')", "np.int64(5)": "np.int64(5)",
            "2**53": "2**53", "complex": "1 + 1j", "array": "np.array([1.0])",
            "datetime64": "np.datetime64('2020-01-01')", "0.5": "0.5", "5": "5",
            "1.5": "1.5", "np.bool_": "np.bool_(True)"}


def target_values() -> dict[str, tuple[str, str]]:
    """Name -> (expression, expectation) for a single pose target (4, 4)."""
    return {
        "valid": ("T4", GOOD),
        "nested lists": ("T4.tolist()", GOOD),
        "integer identity": ("np.eye(4, dtype=int)", GOOD),
        "big-endian": ("T4.astype('>f8')", GOOD),
        "Fortran order": ("np.asfortranarray(T4)", GOOD),
        "read-only": ("T4.copy(); x.flags.writeable = False", GOOD),
        "float32": ("T4.astype(np.float32)", NEAR),
        "rounded to 6 decimals": ("np.round(T4, 6)", NEAR),
        "rotation off by 1e-9": ("T4.copy(); x[:3, :3] *= 1 + 1e-9", NEAR),
        "rotation off by 1e-12": ("T4.copy(); x[:3, :3] *= 1 + 1e-12", GOOD),
        "rotation off by 1e-7": ("T4.copy(); x[:3, :3] *= 1 + 1e-7", NEAR),
        "rotation off by 1e-5": ("T4.copy(); x[:3, :3] *= 1 + 1e-5", NEAR),
        "rotation off by 1e-3": ("T4.copy(); x[:3, :3] *= 1 + 1e-3", BAD),
        "rotation off by 1e-1": ("T4.copy(); x[:3, :3] *= 1.1", BAD),
        "rotation sheared 1e-6": ("T4.copy(); x[0, 1] += 1e-6", NEAR),
        "reflection": ("T4.copy(); x[:3, 0] *= -1", BAD),
        "last row 2": ("T4.copy(); x[3, 3] = 2.0", BAD),
        "last row 1e-17": ("T4.copy(); x[3, 0] = 1e-17", ANY),
        "transposed": ("T4.T.copy()", BAD),
        "zeros": ("np.zeros((4, 4))", BAD),
        "NaN entry": ("T4.copy(); x[0, 3] = np.nan", BAD),
        "NaN rotation": ("T4.copy(); x[0, 0] = np.nan", BAD),
        "inf translation": ("T4.copy(); x[0, 3] = np.inf", BAD),
        "translation 1e-300": ("np.eye(4); x[2, 3] = 1e-300", GOOD),
        "None": ("None", BAD),
        "{}": ("{}", BAD),
        "string": ("'abc'", BAD),
        "strings 4x4": ("np.full((4, 4), '1')", BAD),
        "booleans 4x4": ("np.eye(4, dtype=bool)", BAD),
        "complex 4x4": ("T4 + 0j", BAD),
        "datetime64 4x4": ("np.full((4, 4), np.datetime64('2020-01-01'))", BAD),
        "object 4x4": ("T4.astype(object)", ANY),
        "(3, 3)": ("T4[:3, :3].copy()", BAD),
        "(4, 3)": ("T4[:, :3].copy()", BAD),
        "(3, 4)": ("T4[:3].copy()", BAD),
        "(16,)": ("T4.ravel()", BAD),
        "ragged": ("[[1, 0, 0, 0], [0, 1, 0]]", BAD),
        "(1, 4, 4) for one target": ("T4[None]", ANY),
        "matrix": ("np.matrix(T4)", ANY),
    }


def twist_values() -> dict[str, tuple[str, str]]:
    """Name -> (expression, expectation) for a twist (6,)."""
    return {
        "valid": ("np.array([0.1, -0.2, 0.3, 0.5, 0.0, 1.0])", GOOD),
        "zero": ("np.zeros(6)", GOOD),
        "batch": ("np.full((5, 6), 0.1)", GOOD),
        "NaN": ("np.full(6, np.nan)", BAD),
        "inf": ("np.full(6, np.inf)", BAD),
        "1e300": ("np.full(6, 1e300)", ANY),
        "1e155": ("np.full(6, 1e155)", ANY),
        "denormal": ("np.full(6, 1e-320)", GOOD),
        "(5,)": ("np.zeros(5)", BAD),
        "(3,)": ("np.zeros(3)", BAD),
        "None": ("None", BAD),
        "string": ("'abc'", BAD),
        "booleans": ("[True] * 6", BAD),
        "complex": ("np.zeros(6) + 1j", BAD),
        "datetime64": ("np.array(['2020-01-01'] * 6, dtype='datetime64[D]')", BAD),
        "float32": ("np.full(6, 0.1, dtype=np.float32)", GOOD),
        "big-endian": ("np.full(6, 0.1, dtype='>f8')", GOOD),
    }


# -- the cases -------------------------------------------------------------------------------


EXTREME = ("1e308", "uint64", "10**30", "2**53", "denormal", "1e-300", "1e300", "1e155",
           "1e-200", "1e-320")
"""Values whose sane answers may hold extreme numbers: only NaN and statuses are checked."""


class Cases:
    def __init__(self) -> None:
        self.cases: list[ApiCase] = []

    def add(self, family: str, setup: str, call: str, expect: str,
            scale: float = 1.0, group: str = "", variant: str = "") -> None:
        if any(m in family for m in EXTREME):
            scale = 0.0
        if not group:
            group, _, variant = family.partition(" = ")
        self.cases.append(ApiCase(f"api-{len(self.cases):04d}", family, setup, call, expect,
                                  scale, group, variant))

    def values(self, family: str, values: dict[str, tuple[str, str]], call: str,
               scale: float = 1.0) -> None:
        """One case per value: ``x = value`` then ``call`` (which uses ``x``)."""
        for name, (expr, expect) in values.items():
            self.add(f"{family} = {name}", f"x = {expr}", call, expect,
                     0.0 if any(m in name for m in EXTREME) else scale)


def build(ws: Workspace) -> list[ApiCase]:
    """Every case of category 2."""
    c = Cases()
    _configurations(c)
    _robots(c, ws)
    _options(c)
    _targets(c)
    _magnitudes(c)
    _helpers(c)
    _se3(c)
    return c.cases


BATCHES = ("batch (1, n)", "Fortran batch", "empty batch (0, n)", "matrix")


def single(values: dict[str, tuple[str, str]], batch: str, none: str = BAD
           ) -> dict[str, tuple[str, str]]:
    """``values`` for an argument that takes one (n,) array: batches are ``batch``,
    None is ``none``."""
    out = {k: (e, batch if k in BATCHES else x) for k, (e, x) in values.items()}
    out["None"] = ("None", none)
    return out


def _configurations(c: Cases) -> None:
    for role in ("kappa", "phi", "lengths"):
        values = array_values(4, role)
        args = {"kappa": "x, P4", "phi": "K4, x", "lengths": "K4, P4, x"}[role]
        for fn in ("fk", "jacobian", "frames", "backbone"):
            c.values(f"Robot.{fn} {role}", values, f"R4.{fn}({args})")
        answers = {k: (e, ANY if role == "lengths" and k in ("-0.0", "negative", "zeros")
                       else x) for k, (e, x) in values.items()}
        c.values(f"Robot.within_limits {role}", answers, f"R4.within_limits({args})")
        c.values(f"Robot.jacobian(wrt_lengths=True) {role}", values,
                 f"R4.jacobian({args}, wrt_lengths=True)")
    c.values("Robot.actuator_lengths kappa", array_values(3, "kappa"),
             "RT.actuator_lengths(x, P3)")
    c.values("Robot.actuator_lengths phi", array_values(3, "phi"), "RT.actuator_lengths(K3, x)")
    kappa, phi = array_values(4, "kappa"), array_values(4, "phi")
    c.values("solve kappa0", single(kappa, ANY, GOOD), "ccik.solve(R4, T4, kappa0=x)")
    c.values("solve phi0", single(phi, ANY, ANY), "ccik.solve(R4, T4, kappa0=K4, phi0=x)")
    c.values("Solver.solve kappa0", single(kappa, ANY, GOOD),
             "ccik.Solver(R4, 'vvl').solve(T4, kappa0=x)")
    c.values("NearestTo kappa", single(kappa, BAD),
             "ccik.Solver(R4, secondary=ccik.NearestTo(x, P4)).solve(T4)")
    c.values("NearestTo phi", single(phi, BAD),
             "ccik.Solver(R4, secondary=ccik.NearestTo(K4, x)).solve(T4)")
    c.values("Robot lengths", single(array_values(4, "lengths"), BAD),
             "ccik.Robot(x).fk(K4, P4)")
    for name, expr in scalar_values().items():
        expect = GOOD if name in ("5", "np.int64(5)") else BAD
        c.add(f"Robot.backbone points_per_segment = {name}", f"x = {expr}",
              "R4.backbone(K4, P4, points_per_segment=x)", expect)
        expect = GOOD if name in ("True", "np.bool_") else BAD
        c.add(f"Robot.jacobian wrt_lengths = {name}", f"x = {expr}",
              "R4.jacobian(K4, P4, wrt_lengths=x)", expect)


def _robots(c: Cases, ws: Workspace) -> None:
    s = scalar_values()
    bend_good = {"0.5", "5", "np.int64(5)", "1.5", "1e-300"}
    for name, expr in {**s, "4 pi": "4 * np.pi", "4 pi + 0.01": "4 * np.pi + 0.01",
                       "120 (degrees)": "120.0", "per segment": "[1.0] * 4",
                       "wrong count": "[1.0] * 3"}.items():
        expect = GOOD if name in {*bend_good, "4 pi", "per segment", "None"} else (
            ANY if name in ("inf", "0", "-0.0", "array") else BAD)
        c.add(f"Robot max_bending = {name}", f"x = {expr}",
              "ccik.solve(ccik.Robot([1.0] * 4, max_bending=x), T4)", expect)
    for name, expr in {**s, "per segment": "[2.0] * 4", "wrong count": "[2.0] * 3"}.items():
        expect = GOOD if name in {"0.5", "5", "np.int64(5)", "1.5", "1e300", "per segment",
                                  "None"} \
            else (ANY if name in ("inf", "0", "-0.0", "array", "1e-300", "10**30", "2**53")
                  else BAD)
        c.add(f"Robot max_curvature = {name}", f"x = {expr}",
              "ccik.solve(ccik.Robot([1.0] * 4, max_curvature=x), T4)", expect)
    limits = {"valid": ("[0.5, 1.5]", GOOD), "per segment": ("[[0.5, 1.5]] * 4", GOOD),
              "reversed": ("[1.5, 0.5]", BAD), "negative": ("[-1.0, 1.5]", BAD),
              "zero low": ("[0.0, 1.5]", BAD), "excludes nominal": ("[1.2, 1.5]", BAD),
              "NaN": ("[np.nan, 1.5]", BAD), "inf high": ("[0.5, np.inf]", ANY),
              "one number": ("[0.5]", BAD), "scalar": ("0.5", BAD), "string": ("'x'", BAD),
              "None": ("None", GOOD), "wrong count": ("[[0.5, 1.5]] * 3", BAD),
              "booleans": ("[True, True]", BAD), "1e300 high": ("[0.5, 1e300]", ANY),
              "equal": ("[1.0, 1.0]", ANY)}
    c.values("Robot length_limits", limits,
             "ccik.solve(ccik.Robot([1.0] * 4, length_limits=x), T4)")
    acts = {"Tendons": ("ccik.Tendons(0.1)", GOOD), "Bellows": ("ccik.Bellows(0.1)", GOOD),
            "a string": ("'tendons'", BAD), "5": ("5", BAD), "{}": ("{}", BAD),
            "the Tendons class": ("ccik.Tendons", BAD), "a dict": ("{'radius': 0.1}", ANY),
            "None": ("None", GOOD)}
    c.values("Robot actuators", acts, "ccik.Robot([1.0] * 4, actuators=x).fk(K4, P4)")
    for field_name in ("name", "unit"):
        for name, expr in {"string": "'abc'", "5": "5", "None": "None", "bytes": "b'x'",
                           "long": "'x' * 100000", "1000 characters": "'x' * 1000",
                           "list": "['a']"}.items():
            c.add(f"Robot {field_name} = {name}", f"x = {expr}",  # labels: <= MAX_LABEL
                  f"ccik.Robot([1.0], {field_name}=x)",
                  GOOD if name in ("string", "1000 characters") else BAD)
    _routing(c)
    _robot_dicts(c)
    robots = write_robot_files(ws.inputs / "api-robots")
    for name, (path, kind) in robots.items():
        expect = {VALID: GOOD, INVALID: BAD, EITHER: ANY}[kind]
        c.add(f"Robot.from_file ({name})", f"x = {str(path)!r}", "ccik.Robot.from_file(x)",
              expect)
    for name, path in ws.bad_files().items():
        c.add(f"Robot.from_file {name}", f"x = {str(path)!r}", "ccik.Robot.from_file(x)", BAD)
    for name, expr in {"None": "None", "5": "5", "{}": "{}"}.items():
        c.add(f"Robot.from_file {name}", f"x = {expr}", "ccik.Robot.from_file(x)", BAD)
    for name, path in ws.bad_outputs(".toml").items():
        c.add(f"Robot.to_file {name}", f"x = {str(path)!r}", "R4.to_file(x)", BAD)
    c.add("Robot.to_file /dev/full", "x = '/dev/full'", "R4.to_file(x)", BAD)
    for name, expr in {"None": "None", "5": "5"}.items():
        c.add(f"Robot.to_file {name}", f"x = {expr}", "R4.to_file(x)", BAD)


def _routing(c: Cases) -> None:
    base = {"radius": "0.01", "offsets": "0.0", "count": "3", "limits": "[-0.02, 0.02]"}
    values: dict[str, dict[str, tuple[str, str]]] = {
        "radius": {"per segment": ("[0.01] * 3", GOOD), "0": ("0.0", BAD),
                   "negative": ("-0.01", BAD), "NaN": ("np.nan", BAD), "inf": ("np.inf", BAD),
                   "string": ("'r'", BAD), "None": ("None", BAD),
                   "wrong count": ("[0.01] * 2", BAD), "1e300": ("1e300", ANY),
                   "1e-300": ("1e-300", ANY), "booleans": ("True", BAD)},
        "offsets": {"per segment": ("[0.0, 1.0, 2.0]", GOOD), "NaN": ("np.nan", BAD),
                    "inf": ("np.inf", BAD), "string": ("'x'", BAD),
                    "wrong count": ("[0.0, 1.0]", BAD), "1e300": ("1e300", ANY),
                    "None": ("None", ANY)},
        "count": {"2": ("2", ANY), "64": ("64", GOOD), "0": ("0", BAD), "1": ("1", BAD),
                  "-1": ("-1", BAD), "10**7": ("10**7", BAD), "65": ("65", ANY),
                  "2.5": ("2.5", BAD), "'3'": ("'3'", BAD), "True": ("True", BAD),
                  "None": ("None", BAD), "np.int64(3)": ("np.int64(3)", GOOD),
                  "3.0": ("3.0", ANY)},
        "limits": {"None": ("None", GOOD), "per segment": ("[[-0.02, 0.02]] * 3", GOOD),
                   "reversed": ("[0.02, -0.02]", BAD), "exclude 0": ("[0.01, 0.02]", BAD),
                   "NaN": ("[np.nan, 0.02]", BAD), "string": ("'x'", BAD),
                   "one number": ("[0.02]", BAD), "scalar": ("5", BAD),
                   "wrong count": ("[[-0.02, 0.02]] * 2", BAD), "inf": ("[-np.inf, np.inf]",
                                                                        ANY)},
    }
    for kind in ("Tendons", "Bellows"):
        for key, options in values.items():
            for name, (expr, expect) in options.items():
                args = ", ".join(f"{k}={expr if k == key else v}" for k, v in base.items())
                c.add(f"{kind} {key} = {name}", "", f"ccik.solve(ccik.Robot([0.1] * 3, "
                      f"actuators=ccik.{kind}({args})), RT.fk(K3, P3))", expect)
    c.add("Bellows count 2 on extensible segments", "",
          "ccik.Robot([0.1] * 3, length_limits=[0.05, 0.15], actuators=ccik.Bellows(0.01, "
          "count=2))", BAD)
    for name, (expr, expect) in {"NaN": ("np.full((3, 3), np.nan)", BAD),
                                 "inf": ("np.full((3, 3), np.inf)", BAD),
                                 "string": ("'x'", BAD), "None": ("None", BAD),
                                 "(3, 2)": ("np.ones((3, 2))", BAD),
                                 "(3, 4)": ("np.ones((3, 4))", BAD),
                                 "(9,)": ("np.ones(9)", BAD),
                                 "valid": ("RT.actuator_lengths(K3, P3)", GOOD),
                                 "batch": ("RT.actuator_lengths(np.stack([K3] * 2), P3)",
                                           GOOD),
                                 "1e300": ("np.full((3, 3), 1e300)", ANY),
                                 "negative": ("-RT.actuator_lengths(K3, P3)", ANY),
                                 "zeros": ("np.zeros((3, 3))", ANY),
                                 "datetime64": ("np.full((3, 3), np.datetime64('2020'))",
                                                BAD)}.items():
        c.add(f"configuration_from_actuators = {name}", f"x = {expr}",
              "RT.configuration_from_actuators(x)", expect, 0.0 if name == "1e300" else 1.0)
    c.add("configuration_from_actuators without actuators", "x = np.ones((4, 3))",
          "R4.configuration_from_actuators(x)", BAD)
    c.add("actuator_lengths without actuators", "", "R4.actuator_lengths(K4, P4)", BAD)


def _robot_dicts(c: Cases) -> None:
    whole = {"{}": "{}", "None": "None", "[]": "[]", "string": "'lengths'", "5": "5",
             "unknown key": "{'lengths': [1.0], 'bogus': 1}",
             "tendons 5": "{'lengths': [1.0], 'tendons': 5}",
             "bellows without radius": "{'lengths': [1.0], 'bellows': {}}",
             "lengths missing": "{'name': 'x'}", "nested None": "{'lengths': None}",
             "max_bending_deg (a file key)": "{'lengths': [1.0], 'max_bending_deg': 90}",
             "to_dict": "RT.to_dict()"}
    for name, expr in whole.items():
        expect = GOOD if name == "to_dict" else (ANY if "file key" in name else BAD)
        c.add(f"Robot.from_dict {name}", f"x = {expr}", "ccik.Robot.from_dict(x)", expect)
    for name, (expr, expect) in single(array_values(2, "lengths"), BAD).items():
        if name in ("read-only", "None"):
            continue
        expect = GOOD if name == "n + 1 entries" else expect
        c.add(f"Robot.from_dict lengths = {name}", f"x = {{'lengths': {expr}}}",
              "ccik.Robot.from_dict(x)", expect)


def _options(c: Cases) -> None:
    s = scalar_values()
    num = {"0.5", "5", "np.int64(5)", "1.5", "1e-300", "1e300"}

    big = ("10**30", "2**53", "1e300")

    def rule(good: Collection[str], either: Collection[str] = big) -> Callable[[str], str]:
        return lambda name: GOOD if name in good else (ANY if name in either else BAD)

    fields: dict[str, Callable[[str], str]] = {
        "max_iter": rule({"0", "5", "np.int64(5)"}, ()),
        # tol is relative, in (0, 1) (documented: 1 or more accepts any configuration)
        "tol": rule({"0.5", "1e-300"}, ()),
        "position_tol": rule({"0.5", "5", "np.int64(5)", "1.5", "1e-300", "None"}),
        "rotation_tol": rule({"0.5", "5", "np.int64(5)", "1.5", "1e-300", "None"}),
        "beta": rule({"0.5", "1.5"}, {"1e-300"}),
        "rcond": rule({"0", "0.5", "1e-300", "-0.0"}, ()),
        "position_weight": rule({"0.5", "5", "np.int64(5)", "1.5"}, {"1e-300", *big}),
        "rotation_weight": rule({"0.5", "5", "np.int64(5)", "1.5"}, {"1e-300", *big}),
        "best_iterate": rule({"True", "np.bool_"}, ()),
        "canonical": rule({"True", "np.bool_"}, ()),
        "criterion": rule(set(), ()),
        "task": rule(set(), ()),
        "tols": rule({"[]"}, ()),  # "array" is np.array([1.0]): a tolerance in (0, 1)
        "dls": rule(set(), ()),
        "vvl": rule(set(), ()),
        "lm": rule(set(), ()),
    }
    for fld, expect_of in fields.items():
        for name, expr in s.items():
            c.add(f"SolveOptions {fld} = {name}", f"x = {expr}",
                  f"ccik.solve(R4, T4, 'auto', ccik.SolveOptions({fld}=x))", expect_of(name))
    for name, expr in {"tip": "'tip'", "twist": "'twist'", "TIP": "'TIP'"}.items():
        c.add(f"SolveOptions criterion = {name}", f"x = {expr}",
              "ccik.solve(R4, T4, 'auto', ccik.SolveOptions(criterion=x))",
              BAD if name == "TIP" else GOOD)
    for name, expr in {"(1e-4,)": "(1e-4,)", "[1e-4, 1e-6]": "[1e-4, 1e-6]",
                       "(0,)": "(0.0,)", "(NaN,)": "(float('nan'),)", "'abc'": "'abc'",
                       "1e-4": "1e-4", "(None,)": "(None,)", "({},)": "({},)",
                       "array": "np.array([1e-4])"}.items():
        c.add(f"SolveOptions tols = {name}", f"x = {expr}",
              "ccik.solve(R4, T4, 'auto', ccik.SolveOptions(tols=x))",
              GOOD if name in ("(1e-4,)", "[1e-4, 1e-6]", "array") else BAD)
    parts = {
        # damping 0 or >= 1e-150 (documented: a smaller square underflows)
        "DLSOptions damping": rule({"0", "0.5", "5", "np.int64(5)", "1.5", "-0.0"}),
        "VVLOptions length_ratio": rule({"0.5", "1.5", "np.int64(5)", "5"},
                                        {"1e-300", *big}),
        "LMOptions seed": rule({"0", "5", "np.int64(5)"}, ()),
        "LMOptions patience": rule({"0", "5", "np.int64(5)"}, ("10**30", "2**53")),
        "LMOptions bending_limit": rule(num | {"inf"}),
        "LMOptions scale": rule(num | {"0", "-0.0"}),
        "LMOptions floor": rule(num | {"0", "-0.0"}),
        "LMOptions restart_range": rule(num),
        "LMOptions polish": rule({"0", "5", "np.int64(5)"}, ("10**30", "2**53")),
    }
    method = {"DLSOptions": "dls", "VVLOptions": "vvl", "LMOptions": "lm"}
    for part, expect_of in parts.items():
        cls, fld = part.split()
        for name, expr in s.items():
            c.add(f"{part} = {name}", f"x = {expr}",
                  f"ccik.solve(R4, T4, {method[cls]!r}, ccik.SolveOptions("
                  f"{method[cls]}=ccik.{cls}({fld}=x)))", expect_of(name))
    for name, expr in {"bogus": "'bogus'", "None": "None", "5": "5", "empty": "''",
                       "upper case": "'LM'", "vvl": "'vvl'"}.items():
        expect = GOOD if name == "vvl" else (ANY if name in ("None", "upper case") else BAD)
        c.add(f"solve method = {name}", f"x = {expr}", "ccik.solve(R4, T4, x)", expect)
        c.add(f"Solver method = {name}", f"x = {expr}", "ccik.Solver(R4, x).solve(T4)", expect)
    for name, expr in {"{}": "{}", "string": "'x'", "DLSOptions": "ccik.DLSOptions()",
                       "None": "None", "dict of options": "{'tol': 1e-6}"}.items():
        c.add(f"solve options = {name}", f"x = {expr}", "ccik.solve(R4, T4, 'auto', x)",
              GOOD if name == "None" else BAD)
        c.add(f"Solver options = {name}", f"x = {expr}", "ccik.Solver(R4, 'auto', x)",
              GOOD if name == "None" else BAD)
    for name, expr in {"None": "None", "string": "'x'", "dict": "R4.to_dict()",
                       "5": "5"}.items():
        c.add(f"solve robot = {name}", f"x = {expr}", "ccik.solve(x, T4)", BAD)
        c.add(f"Solver robot = {name}", f"x = {expr}", "ccik.Solver(x)", BAD)
    for name, expr in s.items():
        c.add(f"solve history = {name}", f"x = {expr}", "ccik.solve(R4, T4, history=x)",
              GOOD if name in ("True", "np.bool_") else BAD)
        c.add(f"solve_batch threads = {name}", f"x = {expr}",
              "ccik.solve_batch(R4, np.stack([T4] * 3), threads=x)",
              GOOD if name in ("5", "np.int64(5)", "None") else (
                  ANY if name in ("10**30", "2**53") else BAD))
        c.add(f"solve_all seeds = {name}", f"x = {expr}", "ccik.solve_all(R4, T4, seeds=x)",
              GOOD if name in ("5", "np.int64(5)") else BAD)
        c.add(f"solve_all seed = {name}", f"x = {expr}",
              "ccik.solve_all(R4, T4, seeds=2, seed=x)",
              GOOD if name in ("0", "5", "np.int64(5)") else (
                  ANY if name in ("2**53", "10**30") else BAD))
        iterations = GOOD if name in ("5", "np.int64(5)") else (
            ANY if name in ("0", "2**53", "10**30") else BAD)
        c.add(f"NearestTo iterations = {name}", f"x = {expr}",
              "ccik.Solver(R4, secondary=ccik.NearestTo(K4, P4, iterations=x)).solve(T4)",
              iterations)
        c.add(f"LeastBending iterations = {name}", f"x = {expr}",
              "ccik.Solver(R4, secondary=ccik.LeastBending(iterations=x)).solve(T4)",
              iterations)
    for name, expr in {"string": "'least'", "5": "5", "the LeastBending class":
                       "ccik.LeastBending", "NearestTo of 1 segment":
                       "ccik.NearestTo([0.1], [0.1])", "None": "None"}.items():
        c.add(f"Solver secondary = {name}", f"x = {expr}",
              "ccik.Solver(R4, secondary=x).solve(T4)", GOOD if name == "None" else BAD)
    for name, expr in {"bogus": "'bogus'", "None": "None", "5": "5"}.items():
        c.add(f"Solver task = {name}", f"x = {expr}", "ccik.Solver(R4, task=x).solve(T4)",
              GOOD if name == "None" else BAD)
        c.add(f"solve task = {name}", f"x = {expr}", "ccik.solve(R4, T4, task=x)",
              GOOD if name == "None" else BAD)


def _targets(c: Cases) -> None:
    values = target_values()
    entries = {
        "solve": "ccik.solve(R4, x)",
        "solve vvl": "ccik.solve(R4, x, 'vvl')",
        "solve pointing": "ccik.solve(R4, x, task='pointing')",
        "solve position": "ccik.solve(R4, x, task='position')",
        "solve 2 segments": "ccik.solve(R2, x)",
        "Solver.step": "ccik.Solver(R4).step(x)",
        "Solver.solve": "ccik.Solver(R4).solve(x)",
        "pose_error target": "ccik.pose_error(x, T4)",
        "pose_error T": "ccik.pose_error(T4, x)",
    }
    for entry, call in entries.items():
        c.values(f"{entry} target", values, call)
    for name, (expr, expect) in values.items():
        if not expr.startswith(("T4", "np.")) or name in ("(1, 4, 4) for one target",
                                                           "matrix"):
            continue
        setup = f"x = {expr}\nx = np.stack([x] * 3)"
        c.add(f"solve_batch targets = {name}", setup, "ccik.solve_batch(R4, x)", expect)
        c.add(f"Solver.track targets = {name}", setup, "ccik.Solver(R4).track(x)", expect)
    for name, (expr, expect) in {"empty batch": ("np.zeros((0, 4, 4))", ANY),
                                 "one target (4, 4)": ("T4", ANY),
                                 "(2, 3, 4, 4)": ("np.broadcast_to(T4, (2, 3, 4, 4))", ANY),
                                 "list of arrays": ("[T4, T4]", GOOD),
                                 "points (N, 3)": ("np.zeros((3, 3))", BAD)}.items():
        c.add(f"solve_batch targets = {name}", f"x = {expr}", "ccik.solve_batch(R4, x)", expect)
        c.add(f"Solver.track targets = {name}", f"x = {expr}", "ccik.Solver(R4).track(x)",
              expect)
    points = {"valid": ("[0.5, 0.5, 3.0]", GOOD), "NaN": ("[np.nan, 0, 0]", BAD),
              "inf": ("[np.inf, 0, 0]", BAD), "(2,)": ("[0.5, 0.5]", BAD),
              "string": ("'abc'", BAD), "None": ("None", BAD), "(4,)": ("[0, 0, 1, 1]", BAD),
              "batch for one target": ("np.zeros((2, 3))", BAD),
              "float32": ("np.array([0.5, 0.5, 3.0], dtype=np.float32)", GOOD)}
    c.values("solve position point", points, "ccik.solve(R4, x, task='position')")
    c.values("Solver.step position point", points,
             "ccik.Solver(R4, task='position').step(x)")
    c.add("solve pose 3-vector (message names task='position')", "x = [0.5, 0.5, 3.0]",
          "ccik.solve(R4, x)", BAD)
    c.add("Solver.step pose 3-vector", "x = [0.5, 0.5, 3.0]", "ccik.Solver(R4).step(x)", BAD)


def _magnitudes(c: Cases) -> None:
    """Far targets, and robots of extreme units solving their own reachable targets."""
    setups = {"pose": "x = T4.copy(); x[:3, 3] = [{d}, 0.0, 0.0]",
              "position": "x = [{d}, 0.0, 0.0]",
              "pointing": "x = ccik.pointing_target([{d}, 0.0, 0.0], [0.0, 0.0, 1.0])"}
    for d in ("1e3", "1e10", "1e100", "1e155", "1e200", "1e300", "1.7e308"):
        for task, setup in setups.items():
            s = setup.format(d=d)

            def far(entry: str, method: str, setup: str, call: str, task: str = task,
                    d: str = d) -> None:
                c.add(f"far target {task} {method} {entry}", setup, call, FAR,
                      group=f"far target: {entry}", variant=f"{task}/{method}/{d}")

            for method in ("auto", "jacobian", "dls", "vvl"):
                far("solve", method, s, f"ccik.solve(R4, x, {method!r}, task={task!r})")
            stacked = s + "\nx = np.stack([np.asarray(x)] * 2)"
            far("solve_batch", "lm", stacked, f"ccik.solve_batch(R4, x, task={task!r})")
            far("solve_batch", "vvl", stacked, f"ccik.solve_batch(R4, x, 'vvl', task={task!r})")
            far("Solver.step", "lm", s, f"ccik.Solver(R4, task={task!r}).step(x)")
    for e in (-300, -250, -200, -150, -100, -50, 50, 100, 150, 200, 250, 300, 307):
        size = float(f"1e{e}")
        robot = f"R = ccik.Robot(np.full(4, 1e{e}))"
        target = f"{robot}\nx = R.fk(K4 / 1e{e}, P4)"

        def unit(entry: str, setup: str, call: str, expect: str = ANY, e: int = e,
                 size: float = size) -> None:
            c.add(f"robot of 1e{e} units: {entry}", setup, call, expect, size,
                  group=f"robot of extreme units: {entry}", variant=f"1e{e}")

        unit("fk", robot, f"R.fk(K4 / 1e{e}, P4)")
        for method in ("auto", "jacobian", "vvl"):
            unit(f"solve {method}", target, f"ccik.solve(R, x, {method!r})")
        unit("solve_batch", target + "\nx = np.stack([x] * 2)", "ccik.solve_batch(R, x)")
        unit("solve position", target, "ccik.solve(R, x[:3, 3], task='position')")
        unit("Solver.step", target, "ccik.Solver(R).step(x)")
        unit("pose_error", target,
             f"ccik.pose_error(x, R.fk(K4 / 1e{e} * 1.01, P4), length_unit=R.length_unit)")
        unit("a far target", target + "\nx[:3, 3] = x[:3, 3] / np.linalg.norm(x[:3, 3]) * 2 "
             "* R.total_length", "ccik.solve(R, x)", FAR)


def _helpers(c: Cases) -> None:
    positions = {"valid": ("[0.0, 0.0, 1.0]", GOOD), "NaN": ("[np.nan, 0, 1]", BAD),
                 "inf": ("[np.inf, 0, 1]", BAD), "string": ("'abc'", BAD),
                 "None": ("None", BAD), "(2,)": ("[0.0, 1.0]", BAD),
                 "1e308": ("[1e308] * 3", ANY), "batch": ("np.zeros((5, 3))", GOOD),
                 "datetime64": ("np.array(['2020-01-01'] * 3, dtype='datetime64[D]')", BAD)}
    c.values("pointing_target position", positions, "ccik.pointing_target(x, [0, 0, 1])")
    directions = {"valid": ("[0.0, 0.0, 1.0]", GOOD), "zero": ("[0.0, 0.0, 0.0]", BAD),
                  "NaN": ("[np.nan, 0, 1]", BAD), "inf": ("[np.inf, 0, 0]", BAD),
                  "string": ("'abc'", BAD), "None": ("None", BAD), "(2,)": ("[0.0, 1.0]", BAD),
                  "1e-200": ("[1e-200, 0.0, 1e-200]", GOOD),
                  "1e308 x 2": ("[1e308, 1e308, 0.0]", GOOD),
                  "denormal": ("[1e-320, 0.0, 0.0]", GOOD), "-0.0": ("[-0.0, 0.0, -1.0]", GOOD),
                  "1e-320 x 3": ("[1e-320, 1e-320, 1e-320]", GOOD),
                  "booleans": ("[True, False, True]", BAD)}
    c.values("pointing_target direction", directions, "ccik.pointing_target([0, 0, 1], x)")
    c.values("solve pointing direction", directions,
             "ccik.solve(R4, ccik.pointing_target([0.5, 0.5, 3.0], x), task='pointing')")
    for name, expr in scalar_values().items():
        expect = GOOD if name in ("0.5", "5", "np.int64(5)", "1.5", "1e-300", "1e300") else (
            ANY if name in ("10**30", "2**53") else BAD)
        c.add(f"pose_error length_unit = {name}", f"x = {expr}",
              "ccik.pose_error(T4, np.eye(4), length_unit=x)", expect)
    c.add("pose_error unbroadcastable", "x = np.stack([T4] * 3)",
          "ccik.pose_error(x, np.stack([T4] * 2))", BAD)


def _se3(c: Cases) -> None:
    for fn in ("hat", "exp", "ad", "left_jacobian"):
        c.values(f"se3.{fn}", twist_values(), f"ccik.se3.{fn}(x)",
                 scale=1.0 if fn != "exp" else 0.0)
    for fn in ("log", "inverse", "adjoint"):
        c.values(f"se3.{fn}", {k: v for k, v in target_values().items()}, f"ccik.se3.{fn}(x)")
    c.values("se3.vee", {"valid": ("ccik.se3.hat(np.ones(6))", GOOD),
                         "NaN": ("np.full((4, 4), np.nan)", BAD), "(3, 3)": ("np.eye(3)", BAD),
                         "string": ("'abc'", BAD), "None": ("None", BAD)},
             "ccik.se3.vee(x)")


# -- running and judging ---------------------------------------------------------------------


def _scan(value: Any, scale: float, found: list[str], path: str = "out", depth: int = 0
          ) -> None:
    """Collect garbage (see the module doc) in ``value``."""
    import numpy as np

    import ccik

    if depth > 4 or len(found) > 3:
        return
    tiny, huge = (1e-300 * min(1.0, scale, 1 / scale), 1e300 * max(1.0, scale, 1 / scale)) \
        if scale > 0 else (0.0, math.inf)

    def numbers(arr: Any, where: str) -> None:
        a = np.asarray(arr)
        if a.dtype.kind not in "fc" or a.size == 0:
            return
        a = np.abs(a.astype(np.complex128)).real if a.dtype.kind == "c" else a
        if np.isnan(a).any():
            found.append(f"{where} holds NaN")
            return
        fin = np.abs(a[np.isfinite(a)])
        if fin.size and fin.max() > huge:
            found.append(f"{where} holds {fin.max():.3g}")
        small = fin[(fin > 0) & (fin < tiny)]
        if small.size:
            found.append(f"{where} holds {small.min():.3g} (uninitialised?)")

    if isinstance(value, np.ndarray | float | np.floating):
        numbers(value, path)
    elif isinstance(value, ccik.Status):
        return
    elif isinstance(value, ccik.IKResult | ccik.BatchResult):
        for f in dataclasses.fields(value):
            if f.name == "history":
                continue
            v = getattr(value, f.name)
            if f.name == "status":
                statuses = {s.value for s in ccik.Status}
                codes = [int(v)] if isinstance(v, ccik.Status | int) else np.ravel(v).tolist()
                if not isinstance(v, np.ndarray) and not isinstance(v, ccik.Status):
                    found.append(f"{path}.status is {v!r}, not a ccik.Status")
                elif any(int(s) not in statuses for s in codes):
                    found.append(f"{path}.status holds {codes[:3]}, not Status codes")
                continue
            _scan(v, scale, found, f"{path}.{f.name}", depth + 1)
    elif isinstance(value, tuple | list):
        for i, v in enumerate(value[:50]):
            _scan(v, scale, found, f"{path}[{i}]", depth + 1)
    elif isinstance(value, ccik.Robot):
        numbers(value.lengths, f"{path}.lengths")
        numbers(np.array([value.total_length, value.length_unit]), f"{path}.total_length")
        if not (math.isfinite(value.total_length) and value.total_length > 0):
            found.append(f"{path}.total_length is {value.total_length}")
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            _scan(getattr(value, f.name), scale, found, f"{path}.{f.name}", depth + 1)


def judge(case: ApiCase, raised: BaseException | None, out: Any) -> tuple[str, str]:
    """The outcome of ``case``."""
    import numpy as np

    import ccik

    if raised is not None:
        text = f"{type(raised).__name__}: {str(raised).splitlines()[0] if str(raised) else ''}"
        if not isinstance(raised, ccik.CcikError):
            return TRACEBACK, text[:300]
        if case.expect == GOOD:
            return WRONG_REFUSAL, text[:300]
        return OK, ""
    found: list[str] = []
    _scan(out, case.scale, found)
    if found:
        status = getattr(out, "status", None)
        said = ""
        if isinstance(status, ccik.Status):
            said = f" (status {status.name})"
        elif status is not None:
            codes = sorted({int(v) for v in np.asarray(status).ravel()})
            said = f" (statuses {codes[:4]})"
        return GARBAGE, ("; ".join(found) + said)[:300]
    if case.expect == BAD:
        return SILENT, f"returned {_preview(out)}"
    if case.expect == NEAR:
        return NEAR_ROTATION, f"returned {_preview(out)}"
    if case.expect == FAR and _any_success(out):
        return WRONG_SUCCESS, f"success for an unreachable target: {_preview(out)}"
    return OK, ""


def _any_success(out: Any) -> bool:
    import numpy as np

    success = getattr(out, "success", None)
    if success is None:
        return False
    return bool(np.any(success))


def _preview(out: Any) -> str:
    text = " ".join(repr(out).split())
    return text[:160]


def run_case(case: ApiCase, examples: str, namespace: dict[str, Any]) -> dict[str, Any]:
    """Run one case in this process; its outcome as JSON."""
    ns = dict(namespace)
    started = time.monotonic()
    try:
        exec(case.setup, ns)
    except BaseException as exc:
        import ccik

        if isinstance(exc, ccik.CcikError):  # ccik refused the setup's input up front
            outcome, detail = judge(case, exc, None)
            return {"id": case.id, "outcome": outcome, "detail": f"(in the setup) {detail}",
                    "seconds": 0.0}
        return {"id": case.id, "outcome": CAMPAIGN_ERROR,
                "detail": f"setup raised {type(exc).__name__}: {exc}"[:300], "seconds": 0.0}
    raised: BaseException | None = None
    out: Any = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = eval(case.call, ns)
        except RecursionError as exc:
            raised = exc
        except BaseException as exc:
            raised = exc
    outcome, detail = judge(case, raised, out)
    if outcome == TRACEBACK and raised is not None:
        tb = traceback.extract_tb(raised.__traceback__)
        where = next((f"{Path(fr.filename).name}:{fr.lineno}" for fr in reversed(tb)
                      if "ccik" in fr.filename), "")
        detail = f"{detail} (at {where})" if where else detail
    if caught and outcome not in (OK,):
        detail += f" [warning: {str(caught[0].message)[:80]}]"
    return {"id": case.id, "outcome": outcome, "detail": detail,
            "seconds": round(time.monotonic() - started, 3)}


def prelude_namespace(examples: str) -> dict[str, Any]:
    ns: dict[str, Any] = {}
    exec(PRELUDE.format(examples=examples), ns)
    return ns


def batch_child(cases: list[ApiCase], examples: str) -> int:
    """In a forked child: run ``cases`` in order, one JSON line each."""
    ns = prelude_namespace(examples)
    for case in cases:
        print(PREFIX + json.dumps(run_case(case, examples, ns)), flush=True)
    return 0


BATCH = 40
"""Cases per child (a hang or a crash ends its child; the rest go to a new one)."""


def run(ctx: Any) -> list[Outcome]:
    cases = build(ctx.ws)
    cases = ctx.sample(cases, 0.1, lambda c: False)
    examples = str(ctx.ws.repo / "examples" / "robots")
    by_id = {c.id: c for c in cases}
    outcomes: list[Outcome] = []

    def job(chunk: list[ApiCase]) -> Job:
        return Job(chunk[0].id, lambda: batch_child(chunk, examples), timeout=ctx.timeout,
                   progress=True, cwd=ctx.ws.scratch)

    chunks = {cases[i].id: cases[i:i + BATCH] for i in range(0, len(cases), BATCH)}

    def done(j: Job, f: Finished) -> list[Job]:
        chunk = chunks.pop(j.key)
        seen = set()
        for line in f.stdout.splitlines():
            if line.startswith(PREFIX):
                r = json.loads(line[len(PREFIX):])
                seen.add(r["id"])
                outcomes.append(_outcome(by_id[r["id"]], r["outcome"], r["detail"],
                                         r["seconds"], ctx))
        rest = [c for c in chunk if c.id not in seen]
        if not rest:
            return []
        stuck = rest[0]
        if f.hung:
            outcomes.append(_outcome(stuck, HANG, f"no answer within {ctx.timeout:.0f} s",
                                     ctx.timeout, ctx))
        else:
            last = next((ln for ln in reversed(f.stderr.splitlines()) if ln.strip()), "")
            outcomes.append(_outcome(stuck, TRACEBACK, f"the process died (status "
                                     f"{f.status}): {last[:200]}", f.seconds, ctx))
        if len(rest) == 1:
            return []
        chunks[rest[1].id] = rest[1:]
        return [job(rest[1:])]

    run_jobs([job(ch) for ch in chunks.values()], ctx.parallel, done)
    return outcomes


def _outcome(case: ApiCase, outcome: str, detail: str, seconds: float, ctx: Any) -> Outcome:
    return Outcome(CATEGORY, case.id, case.family, outcome, detail,
                   f"{sys.executable} benchmarks/fault_campaign.py --replay {case.id} "
                   f"--out {ctx.ws.root}", seconds, case.group, case.variant)


def replay(case_id: str, ws: Workspace) -> int:
    """Run one case here: print its script, its outcome and any traceback."""
    cases = {c.id: c for c in build(ws)}
    if case_id not in cases:
        print(f"no API case {case_id!r} (there are api-0000 to api-{len(cases) - 1:04d})",
              file=sys.stderr)
        return 2
    case = cases[case_id]
    examples = str(ws.repo / "examples" / "robots")
    print(f"# {case.id}: {case.family} (expect {case.expect})\n{case.script(examples)}")
    ns = prelude_namespace(examples)
    exec(case.setup, ns)
    try:
        out = eval(case.call, ns)
    except BaseException as exc:
        traceback.print_exc()
        print(judge(case, exc, None))
        return 1
    print(f"returned {_preview(out)}")
    print(judge(case, None, out))
    return 0
