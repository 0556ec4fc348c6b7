"""The result tables that ``make faults`` collects from the bridge tests: a JSON line per row appended to
the file an environment variable names (nothing when it is unset, as in ``make test``)."""

from __future__ import annotations

import json
import os

FAULT_TABLE = "SGNAV_FAULT_TABLE"
MOCAP_TABLE = "SGNAV_MOCAP_TABLE"


def append_row(table: str, row: dict) -> None:
    """Append ``row`` to the file named by the environment variable ``table``, when it is set."""
    path = os.environ.get(table)
    if path:
        with open(path, "a") as f:
            f.write(json.dumps(row) + "\n")


def report_fault(fault: str, car: str, to_zero: float | None, counters: dict, bound: float | None = None) -> None:
    """A row of the fault table: the fault, the car, seconds to a zero command that stays zero, counters,
    and the bound (s) the test holds ``to_zero`` to."""
    row = {"fault": fault, "car": car, "time_to_zero_s": to_zero, "bound_s": bound, "counters": counters}
    append_row(FAULT_TABLE, row)
