"""``pytest -m realtime`` several times in a row while other processes keep cores busy (``make realtime-soak``).

Each run appends one JSON line to ``--out`` as soon as it ends (a soak cut short keeps the runs it
finished): its exit code, the tests passed, failed and skipped with every failure's first message line,
its wall time, the 1-minute load before and after, the commit, and the fault table's rows of that run
(``tests/bridge/tables.py``: time to zero and the bound), so the slack under each bound is known for
every run under load. Exits 1 if any run failed.
"""

from __future__ import annotations

import argparse
import json
import logging
import multiprocessing
import os
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
log = logging.getLogger("realtime_soak")


def _spin() -> None:
    """Keep one core busy until killed."""
    while True:
        pass


def _junit(path: Path) -> dict:
    """Outcome counts and the failures of a pytest JUnit XML report."""
    passed, skipped, failures = 0, 0, []
    for case in ET.parse(path).getroot().iter("testcase"):
        bad = case.find("failure") if case.find("failure") is not None else case.find("error")
        if bad is not None:
            message = (bad.get("message") or "").strip().splitlines()
            test = f"{case.get('classname')}::{case.get('name')}"
            failures.append({"test": test, "message": message[0] if message else ""})
        elif case.find("skipped") is not None:
            skipped += 1
        else:
            passed += 1
    return {"passed": passed, "skipped": skipped, "failed": len(failures), "failures": failures}


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def soak_run(index: int, pytest_args: list[str], busy: int) -> dict:
    """One ``pytest -m realtime`` run in a fresh temporary folder for its reports; its JSON line."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {
            **os.environ,
            "WANDB_MODE": "disabled",
            "SGNAV_FAULT_TABLE": str(tmp / "faults.jsonl"),
            "SGNAV_MOCAP_TABLE": str(tmp / "mocap.jsonl"),
        }
        command = [sys.executable, "-m", "pytest", "-q", "-m", "realtime", "-p", "no:cacheprovider"]
        command += [f"--junitxml={tmp / 'junit.xml'}", *pytest_args]
        started = datetime.now(timezone.utc).isoformat(timespec="seconds")
        load_before, t0 = os.getloadavg()[0], time.monotonic()
        code = subprocess.run(command, cwd=ROOT, env=env).returncode
        row = {"run": index, "started": started, "wall_s": round(time.monotonic() - t0, 1), "exit_code": code}
        row |= {"load_1min_before": round(load_before, 2), "load_1min_after": round(os.getloadavg()[0], 2)}
        row |= {"busy_processes": busy, "cpus": os.cpu_count()}
        junit = tmp / "junit.xml"
        row |= _junit(junit) if junit.exists() else {"passed": 0, "skipped": 0, "failed": 0, "failures": []}
        row["faults"] = _rows(tmp / "faults.jsonl")
        return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="runs in a row (default 10)")
    parser.add_argument("--busy", type=int, default=1, help="processes spinning beside the tests (default 1)")
    parser.add_argument("--out", type=Path, default=ROOT / "experiments/results/bridge/realtime_soak.jsonl")
    parser.add_argument("pytest_args", nargs="*", help="passed on to pytest (after --)")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.busy < 0:
        parser.error("--runs must be >= 1 and --busy >= 0")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    # Killed, the soak still stops its spinners and its pytest run (subprocess.run kills it on the way out).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("")
    spinners = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for spinner in spinners:
        spinner.start()
    failed = 0
    try:
        for index in range(1, args.runs + 1):
            row = {"commit": commit} | soak_run(index, args.pytest_args, args.busy)
            with args.out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            failed += row["exit_code"] != 0
            log.info(
                "run %d/%d: exit %d, %d passed, %d failed, %.0f s",
                index,
                args.runs,
                row["exit_code"],
                row["passed"],
                row["failed"],
                row["wall_s"],
            )
    finally:
        for spinner in spinners:
            spinner.kill()
    log.info("%d of %d runs failed; %s", failed, args.runs, args.out)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
