"""The experiments' outputs as plain JSON values and back, exactly.

Floats are written by Python's ``repr`` (the shortest string that reads back to the same
double), non-finite ones as JSON's common extension ``NaN`` / ``Infinity``; arrays keep
their dtype and shape, so a decoded :class:`ccik.IKResult` equals the solved one bit for
bit and a report drawn from it is the same. Any value that does not have the expected
shape is a :class:`ValueError` (the store reports it as a file that does not decode).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, TypeVar

import numpy as np

import ccik
from ccik.experiments.outcome import Outcome
from ccik.experiments.validation_case import CaseRun, ValidationCase
from ccik.solvers.result import IKHistory, frozen
from ccik.solvers.status import Status

K = TypeVar("K")

_DTYPES = ("float64", "int64", "bool")


def encode_array(arr: np.ndarray) -> dict[str, Any]:
    """``{"dtype", "shape", "values"}`` of a float64, int64 or bool array."""
    if arr.dtype.name not in _DTYPES:
        raise ValueError(f"cannot store an array of dtype {arr.dtype}; expected one of "
                         f"{', '.join(_DTYPES)}")
    return {"dtype": arr.dtype.name, "shape": list(arr.shape), "values": arr.ravel().tolist()}


def decode_array(value: Any) -> np.ndarray:
    """The read-only array of :func:`encode_array`'s value."""
    if not isinstance(value, dict) or set(value) != {"dtype", "shape", "values"} \
            or value["dtype"] not in _DTYPES:
        raise ValueError(f"expected an array record (dtype in {', '.join(_DTYPES)}, shape, "
                         f"values); got {_brief(value)}")
    arr = np.asarray(value["values"], dtype=value["dtype"]).reshape(value["shape"])
    return frozen(arr)


def _encode_hits(hits: Mapping[float, int | None]) -> list[list[Any]]:
    return [[tol, hit] for tol, hit in hits.items()]


def _decode_hits(value: Any) -> Mapping[float, int | None]:
    return MappingProxyType({float(tol): None if hit is None else int(hit)
                             for tol, hit in value})


def encode_result(result: ccik.IKResult) -> dict[str, Any]:
    """Every field of ``result`` (history and actuators included) as JSON values."""
    out: dict[str, Any] = {}
    for field in dataclasses.fields(result):
        value = getattr(result, field.name)
        if isinstance(value, np.ndarray):
            value = encode_array(value)
        elif isinstance(value, Status):
            value = value.name
        elif isinstance(value, IKHistory):
            value = {f.name: encode_array(getattr(value, f.name))
                     for f in dataclasses.fields(value)}
        elif isinstance(value, Mapping):
            value = _encode_hits(value)
        elif not (value is None or isinstance(value, bool | int | float | str)):
            raise ValueError(f"cannot store IKResult.{field.name} of type "
                             f"{type(value).__name__}")
        out[field.name] = value
    return out


_ARRAYS = {"kappa", "phi", "lengths"}


def decode_result(value: Any) -> ccik.IKResult:
    """The :class:`ccik.IKResult` of :func:`encode_result`'s value."""
    names = {f.name for f in dataclasses.fields(ccik.IKResult)}
    if not isinstance(value, dict) or set(value) != names:
        raise ValueError(f"expected an IKResult record with the fields {sorted(names)}; got "
                         f"{_brief(value)}")
    fields = dict(value)
    for name in _ARRAYS:
        fields[name] = decode_array(fields[name])
    if fields["actuators"] is not None:
        fields["actuators"] = decode_array(fields["actuators"])
    if fields["history"] is not None:
        fields["history"] = IKHistory(**{k: decode_array(v)
                                         for k, v in fields["history"].items()})
    fields["status"] = Status[fields["status"]]
    fields["first_hit"] = _decode_hits(fields["first_hit"])
    fields["pose_first_hit"] = _decode_hits(fields["pose_first_hit"])
    return ccik.IKResult(**fields)


def encode_case(case: ValidationCase) -> dict[str, Any]:
    """The validation case's runs as JSON values."""
    return {
        "beta": case.beta,
        "mechanism": [{"label": r.label, "method": r.method, "result": encode_result(r.result),
                       "around": [encode_result(x) for x in r.around]}
                      for r in case.mechanism],
        "sweep": [{"method": m, "beta": b, "result": encode_result(r)}
                  for (m, b), r in case.sweep.items()],
        "perturbed": [{"method": m, "results": [encode_result(r) for r in runs]}
                      for m, runs in case.perturbed.items()],
    }


def decode_case(value: Any) -> ValidationCase:
    """The :class:`ValidationCase` of :func:`encode_case`'s value."""
    try:
        if any("around" not in r for r in value["mechanism"]):
            raise ValueError("written by an older ccik, without the runs from perturbed "
                             "starts that the claims are judged on")
        return ValidationCase(
            float(value["beta"]),
            tuple(CaseRun(r["label"], r["method"], decode_result(r["result"]),
                          tuple(decode_result(x) for x in r["around"]))
                  for r in value["mechanism"]),
            {(r["method"], float(r["beta"])): decode_result(r["result"])
             for r in value["sweep"]},
            {r["method"]: tuple(decode_result(x) for x in r["results"])
             for r in value["perturbed"]})
    except (KeyError, TypeError) as exc:
        raise ValueError(f"not a validation-case record ({type(exc).__name__}: {exc})") from exc


def encode_outcomes(table: Mapping[tuple[K, int], Outcome]) -> list[dict[str, Any]]:
    """``(key, n) -> Outcome`` as a list of ``{"key", "n", fields of Outcome}``, in order."""
    return [{"key": key, "n": n, **dataclasses.asdict(o)} for (key, n), o in table.items()]


def decode_outcomes(value: Any, key: Callable[[Any], K]) -> dict[tuple[K, int], Outcome]:
    """The table of :func:`encode_outcomes`' value; ``key`` checks and converts each key."""
    names = [f.name for f in dataclasses.fields(Outcome)]
    try:
        return {(key(row["key"]), int(row["n"])): Outcome(*(float(row[f]) for f in names))
                for row in value}
    except (KeyError, TypeError) as exc:
        raise ValueError(f"not a table of outcomes ({type(exc).__name__}: {exc})") from exc


def _brief(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
