"""Re-record the golden solves of some methods after a deliberate change of their rounding.

    python tests/golden/rerecord.py REASON METHOD [METHOD ...]

Solves those methods' cases of ``golden.npz`` with the current code, prints how the
results differ from the recorded ones (status, iterations, largest change of the
answer among targets that converged both times), overwrites them and appends
``{"methods", "reason"}`` to the file's ``rerecorded`` log. Only for changes whose
effect was measured beyond this file (say so in REASON); the other methods stay as
recorded and must stay bitwise equal.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from tests.test_golden import CASES, FIELDS, GOLDEN, STORED, solve_case


def main(reason: str, methods: list[str]) -> None:
    arrays = dict(STORED)
    status_changes = iteration_changes = solves = 0
    largest = 0.0
    for case in CASES:
        if case["method"] not in methods:
            continue
        key = case["key"]
        batch = solve_case(case)
        old_status = STORED[f"{key}_status"]
        both = (old_status == 0) & (np.asarray(batch.status) == 0)
        for part in ("kappa", "phi"):
            change = np.abs(np.asarray(getattr(batch, part)) - STORED[f"{key}_{part}"])[both]
            largest = max(largest, float(change.max(initial=0.0)))
        status_changes += int((np.asarray(batch.status) != old_status).sum())
        iteration_changes += int((batch.iterations != STORED[f"{key}_iterations"]).sum())
        solves += len(old_status)
        for field in FIELDS:
            arrays[f"{key}_{field}"] = np.asarray(getattr(batch, field))
        if batch.history is not None:
            for part in ("kappa", "phi", "lengths", "error"):
                arrays[f"{key}_history_{part}"] = getattr(batch.history, part)
    print(f"{solves} solves of {', '.join(methods)}: status changed in {status_changes}, "
          f"iterations in {iteration_changes}; largest change of kappa or phi among those "
          f"converged both times {largest:.2e}")
    log = json.loads(str(STORED["rerecorded"])) if "rerecorded" in STORED else []
    log.append({"methods": methods, "reason": reason})
    arrays["rerecorded"] = np.array(json.dumps(log))
    np.savez_compressed(GOLDEN, **arrays)
    print(f"written to {GOLDEN}")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
