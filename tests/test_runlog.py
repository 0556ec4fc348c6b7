"""The log file format: cells to 6 significant digits, gzip members, streams cut off by a killed writer,
plain CSV of older runs, and the shipped logs."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import pytest

from sgnav.runlog import COLUMNS, LogWriter, find_log, format_cell, read_rows, read_text, write_log

ROOT = Path(__file__).resolve().parents[1]


def test_cells():
    assert format_cell(None) == "" and format_cell(math.nan) == ""
    assert format_cell(0.0001999952) == "0.000199995" and format_cell(1 / 3) == "0.333333"
    assert format_cell(4_800_000) == "4800000" and format_cell(0.997) == "0.997" and format_cell(60.0) == "60"


def test_a_stream_cut_anywhere_reads_as_its_whole_rows(tmp_path):
    path = tmp_path / "log.csv.gz"
    writer = LogWriter(path)
    for frames in range(128, 128 * 41, 128):
        writer.write({"frames": frames, "lr": frames / 7})
        writer.flush()
    whole = path.read_bytes()  # never closed: the writer was killed
    rows = [r["frames"] for r in read_rows(path)]
    assert rows == [str(f) for f in range(128, 128 * 41, 128)]
    for cut in range(10, len(whole), 7):
        path.write_bytes(whole[:cut])
        text = read_text(path)
        assert text == "" or text.endswith("\n")
        got = [r["frames"] for r in read_rows(path)]
        assert got == rows[: len(got)]  # a prefix of the rows, each one whole
    writer.close()


def test_appended_members_and_plain_csv(tmp_path):
    path = write_log(tmp_path / "log.csv.gz", [{"frames": 1}, {"frames": 2}])
    writer = LogWriter(path, append=True)
    writer.write({"frames": 3})
    writer.close()
    assert [r["frames"] for r in read_rows(path)] == ["1", "2", "3"]
    assert gzip.decompress(path.read_bytes()).decode().splitlines()[0] == ",".join(COLUMNS)
    plain = tmp_path / "old" / "log.csv"
    plain.parent.mkdir()
    plain.write_text("frames,lr\n5,0.1\n")
    assert find_log(plain.parent) == plain and read_rows(plain) == [{"frames": "5", "lr": "0.1"}]
    assert find_log(tmp_path) == path
    with pytest.raises(FileNotFoundError, match="no log.csv.gz or log.csv"):
        find_log(tmp_path / "old" / "nothing")
    (tmp_path / "bad.gz").write_bytes(b"\x1f\x8b" + b"\x00" * 20)
    with pytest.raises(ValueError, match="not a readable gzip log"):
        read_rows(tmp_path / "bad.gz")


def test_shipped_logs_are_compressed_and_small():
    logs = sorted((ROOT / "experiments").rglob("*log*.csv*"))
    assert logs and not [p for p in logs if p.suffix != ".gz"], "uncompressed training logs"
    for path in logs:
        rows = read_rows(path)
        assert rows and int(rows[-1]["frames"]) > int(rows[0]["frames"]), path
        assert path.stat().st_size < 2_000_000, path
