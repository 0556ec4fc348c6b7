"""Training logs on disk: one CSV row per collector batch, gzip-compressed, floats to 6 significant digits.

    python -m sgnav.runlog RUN/log.csv [...]    # compress older runs' plain logs in place (log.csv.gz)

A run writes ``log.csv.gz``; a run killed mid-write leaves a gzip stream without its end, which
:func:`read_rows` reads up to the last whole row. Plain ``log.csv`` files (older runs) read the same way.
Six significant digits keep every curve and validation figure the report draws (validation success is
k / episodes, exact) and make a 4.8M-frame run's log about 1 MB instead of 5-6.6 MB.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
import sys
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

COLUMNS = (
    "frames",
    "wall_min",
    "episodes",
    "train_success",
    "train_collision",
    "train_return",
    "epsilon",
    "lr",
    "loss_low",
    "loss_high",
    "frames_per_s",
    "val_success",
    "val_time_to_goal",
    "load_1min",
    "imitation_epoch",
    "loss_imitation",
)
LOG_NAME = "log.csv.gz"
SIGNIFICANT_DIGITS = 6
_GZIP_MAGIC = b"\x1f\x8b"


def format_cell(value: object) -> str:
    """A log cell: empty for None and NaN, floats to SIGNIFICANT_DIGITS, anything else as ``str``."""
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if value != value else format(value, f".{SIGNIFICANT_DIGITS}g")
    return str(value)


def read_text(path: str | Path) -> str:
    """The CSV text of a log: plain, gzip (several members allowed), or a gzip stream cut off by a killed
    writer, of which only the whole lines are kept."""
    data = Path(path).read_bytes()
    if not data.startswith(_GZIP_MAGIC):
        return data.decode()
    out, complete = bytearray(), True
    while data:
        member = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
        try:
            out += member.decompress(data)
        except zlib.error as err:
            raise ValueError(f"{path}: not a readable gzip log ({err})") from err
        complete, data = member.eof, member.unused_data
        if not complete:
            break
    text = out.decode()
    if not complete and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # the row being written when the writer died
    return text


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a training log (``log.csv.gz`` or ``log.csv``) as dicts of strings."""
    return list(csv.DictReader(io.StringIO(read_text(path))))


def find_log(run_or_file: str | Path) -> Path:
    """A run folder's log (``log.csv.gz``, else an older ``log.csv``), or ``run_or_file`` itself if a file."""
    path = Path(run_or_file)
    if path.is_file():
        return path
    for name in (LOG_NAME, "log.csv"):
        if (path / name).is_file():
            return path / name
    raise FileNotFoundError(f"{path}: no {LOG_NAME} or log.csv")


def _csv_bytes(rows: Iterable[Mapping[str, object]], header: bool, columns: Sequence[str] = COLUMNS) -> bytes:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    if header:
        writer.writeheader()
    writer.writerows({k: format_cell(row.get(k)) for k in columns} for row in rows)
    return buf.getvalue().encode()


def _gzip(raw: io.BufferedWriter) -> gzip.GzipFile:
    # No file name or time in the header: the same rows give the same bytes.
    return gzip.GzipFile(filename="", fileobj=raw, mode="wb", compresslevel=9, mtime=0)


def write_log(path: str | Path, rows: Iterable[Mapping[str, object]], columns: Sequence[str] = COLUMNS) -> Path:
    """Write ``rows`` as a complete compressed log at ``path``, atomically (a temporary file, then a rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as raw, _gzip(raw) as f:
        f.write(_csv_bytes(rows, header=True, columns=columns))
    os.replace(tmp, path)
    return path


class LogWriter:
    """Append rows to a compressed log; rows reach the disk at :meth:`flush` (a gzip sync point) and
    :meth:`close`. Appending to an existing log adds a gzip member, which every gzip reader concatenates."""

    def __init__(self, path: str | Path, *, append: bool = False) -> None:
        self.path = Path(path)
        self._raw = self.path.open("ab" if append else "wb")
        self._gz = _gzip(self._raw)
        if not append:
            self._gz.write(_csv_bytes((), header=True))

    def write(self, row: Mapping[str, object]) -> None:
        self._gz.write(_csv_bytes((row,), header=False))

    def flush(self) -> None:
        self._gz.flush()  # zlib.Z_SYNC_FLUSH: every byte so far is decodable from the file
        self._raw.flush()

    def close(self) -> None:
        self._gz.close()
        self._raw.close()


def keep_until(path: str | Path, frames: int) -> None:
    """Keep the rows of the log at ``path`` logged at or before ``frames`` (rewritten atomically, compressed)."""
    rows = [r for r in read_rows(path) if r.get("frames", "").isdigit() and int(r["frames"]) <= frames]
    write_log(path, rows)


def _resolution(cell: str) -> object:
    """A plain log's cell at the compressed log's resolution: decimals and exponents become floats."""
    if any(c in cell for c in ".eE") and cell.lower() not in ("nan", "inf", "-inf"):
        return float(cell)
    return cell


def compress(src: str | Path) -> Path:
    """Rewrite a plain CSV log as ``<src>.gz`` with its own columns at the compressed resolution; removes ``src``."""
    src = Path(src)
    with src.open(newline="") as f:
        reader = csv.DictReader(f)
        rows = [{k: _resolution(v) for k, v in row.items()} for row in reader]
        columns = reader.fieldnames or ()
    if not columns:
        raise ValueError(f"{src}: not a CSV log (no header)")
    dst = write_log(src.with_name(src.name + ".gz"), rows, columns)
    src.unlink()
    return dst


def main(argv: Sequence[str] | None = None) -> int:
    paths = sys.argv[1:] if argv is None else argv
    if not paths or any(p.startswith("-") for p in paths):
        sys.stderr.write("usage: python -m sgnav.runlog LOG.csv [LOG.csv ...]  (each becomes LOG.csv.gz)\n")
        return 2
    for path in paths:
        before = Path(path).stat().st_size
        dst = compress(path)
        sys.stdout.write(f"{dst}: {before / 1e6:.2f} MB -> {dst.stat().st_size / 1e6:.2f} MB\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
