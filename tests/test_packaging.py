"""A non-editable wheel carries the Hydra configs, so the CLIs run from an installed package."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_contains_the_configs(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "--no-deps",
        "--no-build-isolation",
        "-q",
        "-w",
        str(tmp_path),
        str(ROOT),
    ]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    (wheel,) = tmp_path.glob("sgnav-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for conf in ("eval.yaml", "bench.yaml", "env/circle_crossing.yaml", "env/square_crossing.yaml", "policy/orca.yaml"):
        assert f"sgnav/conf/{conf}" in names
    assert "sgnav/eval/__main__.py" in names
