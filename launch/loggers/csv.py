"""`metrics/<stream>.csv`: the files tables, plots, sweeps and resume read; `read_rows` is their one reader.

A row with new keys rewrites the file once, atomically, with the wider header. On resume,
rows past the checkpoint's step are dropped (a killed run wrote them after its last
checkpoint; the resumed run writes them again), as are cut or unreadable rows, with a
warning: the CSV files always match the checkpoint.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from launch.loggers.base import STREAMS, LogContext, Logger, plain


class ForeignMetricsFile(ValueError):
    """A metrics file whose header is not one this logger wrote: appending would merge garbage into the history."""


_COLUMN = re.compile(r"^[A-Za-z_][A-Za-z0-9_./-]*$")  # What a column this project writes is named like.


def _format(value: Any) -> str:
    value = plain(value)
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _line(values: Sequence[str]) -> str:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(values)
    return out.getvalue()


def read_rows(path: str, warn: Callable[[str], None] | None = None) -> tuple[list[str], list[dict[str, str]]]:
    """`(columns, rows)` of a metrics CSV; rows that are cut, garbled or not numeric are dropped.

    Args:
      path: the CSV file.
      warn: told, once per file, how many rows were dropped and why.
    """
    with open(path, "rb") as f:
        text = f.read().decode("utf-8", errors="replace")
    lines = text.split("\n")
    cut = lines.pop() if lines else ""  # The text after the last newline: a row cut mid-write.
    if not lines:
        return [], []
    columns = next(csv.reader([lines[0]]), [])
    rows, bad = [], 0
    for line in lines[1:]:
        fields = next(csv.reader([line]), None) if "\0" not in line else None
        if fields is None or len(fields) != len(columns) or not _numeric(fields):
            bad += line != ""
            continue
        rows.append(dict(zip(columns, fields)))
    bad += cut != ""
    if bad and warn is not None:
        warn(f"warning: dropped {bad} cut or unreadable row(s) of {path}; the other {len(rows)} are kept.")
    return columns, rows


def _numeric(fields: Sequence[str]) -> bool:
    try:
        for f in fields:
            if f != "":
                float(f)
    except ValueError:
        return False
    return True


class CSVLogger:
    """Appends rows to one CSV file, one `write` call per row.

    On resume, rows past `resume_step` are dropped (a killed run wrote them after its
    last checkpoint; the resumed run writes them again), as are cut or unreadable
    rows, with a warning. A row with new keys rewrites the file once, atomically,
    with the wider header.
    """

    def __init__(self, path: str, resume_step: int | None = None, warn: Callable[[str], None] = print):
        self.path = path
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self._columns: list[str] = []
        rows: list[dict[str, str]] = []
        if resume_step is not None and os.path.exists(path):
            self._columns, rows = read_rows(path, warn)
            if self._columns and (self._columns[0] != "step" or not all(_COLUMN.match(c) for c in self._columns)):
                raise ForeignMetricsFile(
                    f"{path} does not begin with a metrics header (step, ...) but {','.join(self._columns)[:80]!r}: "
                    "it is not this run's file, so nothing is appended to it; move it aside and rerun to resume."
                )
            rows = [r for r in rows if int(float(r["step"])) <= resume_step]
        self._rewrite(rows)

    def _rewrite(self, rows: list[Mapping[str, str]]) -> None:
        tmp = self.path + ".tmp"
        with open(tmp, "w", newline="") as f:
            if self._columns:
                f.write(_line(self._columns))
                for row in rows:
                    f.write(_line([row.get(c, "") for c in self._columns]))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        self._file = open(self.path, "a", newline="")

    def write(self, row: Mapping[str, Any]) -> None:
        new = [k for k in row if k not in self._columns]
        if new:
            self._file.close()
            _, rows = read_rows(self.path) if self._columns else ([], [])
            self._columns += new
            self._rewrite(rows)
        self._file.write(_line([_format(row.get(c)) for c in self._columns]))
        self._file.flush()

    def close(self) -> None:
        self._file.close()


class CSVFiles(Logger):
    """One CSV file per stream in `<workdir>/metrics/`; it handles resume itself (`HANDLES_RESUME`)."""

    HANDLES_RESUME = True

    def __init__(self, context: LogContext):
        metrics = os.path.join(context.workdir, "metrics")
        self._files = {
            s: CSVLogger(os.path.join(metrics, f"{s}.csv"), context.resume_step, context.warn) for s in STREAMS
        }

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        self._files[stream].write(row)

    def close(self) -> None:
        for f in self._files.values():
            f.close()
