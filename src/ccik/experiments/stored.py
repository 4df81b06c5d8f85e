"""The report's experiments stored beside a study's chunks: one JSON file per experiment.

Layout (in the results directory of :mod:`ccik.study.storage`)::

    DIR/experiments/<name>.json    {"experiment", "format", "protocol", "ccik_version",
                                    "outputs"} of one experiment (report_runs.EXPERIMENTS)
    DIR/experiments/<name>.sha256  the SHA-256 of that file, written after it

``ccik study`` (and ``ccik sweep``, for its points) computes the experiments once every
chunk is stored (:func:`store_experiments`, under the directory's lock), because some of
them solve the study's stored targets; then they depend only on the protocol, so they
stay valid if a chunk is later lost. Writes are atomic; a file counts only if its SHA-256
matches its ``.sha256`` and it names its experiment, this format and the directory's
protocol. Anything else (a missing, truncated, corrupted or foreign file, or one without
its checksum, as a run killed between the two leaves) is recomputed by the next
``ccik study``, like a chunk; a report (:func:`load_runs`) leaves its sections out and
says why, and never solves.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ccik.experiments.report_runs import Experiment, ReportRuns, assemble, planned
from ccik.study.data import StudyData
from ccik.study.storage import (
    EXPERIMENT_DIR,
    ResultsStore,
    prepare_directory,
    protocol_tag,
    read_checksummed,
    write_checksummed,
)

FORMAT_VERSION = 1
"""Version of the experiments' JSON layout (a file of another is recomputed)."""


def experiment_path(root: Path, name: str) -> Path:
    """Where the outputs of experiment ``name`` of the results directory ``root`` live."""
    return Path(root) / EXPERIMENT_DIR / f"{name}.json"


@dataclass(frozen=True)
class Loaded:
    """One experiment's stored outputs, or why they cannot be used."""

    outputs: Any
    """The decoded outputs (None when :attr:`problem` is set)."""
    problem: str
    """Empty when the file is valid, else a short reason ("no file", "failed its
    checksum", ...)."""


def load_experiment(store: ResultsStore, experiment: Experiment) -> Loaded:
    """Read and check one experiment's file: checksum, name, format, protocol, contents."""
    data, problem = read_checksummed(experiment_path(store.root, experiment.name))
    if data is None:
        return Loaded(None, problem)
    try:
        record = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:  # or an int > 4300 digits
        return Loaded(None, f"is not JSON ({exc})")
    if not isinstance(record, dict) or set(record) != {
            "experiment", "format", "protocol", "ccik_version", "outputs"}:
        return Loaded(None, "is not a ccik experiments record")
    if record["experiment"] != experiment.name:
        return Loaded(None, f"holds the experiment {record['experiment']!r}")
    if record["format"] != FORMAT_VERSION:
        return Loaded(None, f"is in format {record['format']!r}; this ccik reads format "
                            f"{FORMAT_VERSION}")
    if json.dumps(record["protocol"], sort_keys=True).encode() != protocol_tag(store.protocol):
        return Loaded(None, "was computed for another protocol")
    try:
        return Loaded(experiment.decode(record["outputs"]), "")
    except (ValueError, TypeError, KeyError) as exc:
        return Loaded(None, f"does not decode ({exc})")


def write_experiment(store: ResultsStore, experiment: Experiment, outputs: Any) -> Path:
    """Store one experiment's outputs atomically with their checksum; returns the path."""
    from ccik import __version__

    record = {"experiment": experiment.name, "format": FORMAT_VERSION,
              "protocol": store.protocol.to_json(), "ccik_version": __version__,
              "outputs": experiment.encode(outputs)}
    path = experiment_path(store.root, experiment.name)
    prepare_directory(path.parent)
    write_checksummed(path, json.dumps(record, separators=(",", ":")).encode())
    return path


def store_experiments(data: StudyData,
                      computing: Callable[[Experiment], None] | None = None) -> list[str]:
    """Compute and store every planned experiment of ``data`` whose file is not valid
    (``computing`` is called before each); returns their names. Refused (a
    :class:`ccik.StudyError`) while chunks are missing: some experiments solve the
    study's stored targets."""
    from ccik.errors import StudyError

    if data.missing:
        raise StudyError(f"{data.root} lacks {len(data.missing)} chunk(s); the experiments "
                         f"are computed once every chunk is stored")
    done = []
    for experiment in planned(data.protocol):
        if not load_experiment(data.store, experiment).problem:
            continue
        if computing is not None:
            computing(experiment)
        write_experiment(data.store, experiment, experiment.run(data))
        done.append(experiment.name)
    return done


def load_runs(data: StudyData) -> ReportRuns:
    """The report's runs from the stored experiments (never solving): the missing or
    invalid ones are None in the result and named, with why, in ``absent``."""
    outputs, absent = {}, {}
    for experiment in planned(data.protocol):
        loaded = load_experiment(data.store, experiment)
        if loaded.problem:
            absent[experiment.name] = loaded.problem
        else:
            outputs[experiment.name] = loaded.outputs
    return assemble(data.protocol, outputs, absent)
