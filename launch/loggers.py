"""Loggers after Acme's: `write(row)` per stream, `close()`; CSV and TensorBoard behind one interface.

A run has two streams, `train` (a row per episode) and `eval` (a row per
evaluation). Columns are whatever the rows hold: a metric a learner adds appears
in the CSV (the header grows, rewritten atomically) and in TensorBoard with no list
to edit. `read_rows` is the one reader of these CSV files.
"""

from __future__ import annotations

import abc
import csv
import io
import os
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

# Counters, not measurements: in the CSV, never plotted as TensorBoard scalars.
INDEX_COLUMNS = ("step", "episode", "wall_time")


class Logger(abc.ABC):
    """One stream of rows."""

    @abc.abstractmethod
    def write(self, row: Mapping[str, Any]) -> None:
        """Records one row (keys are column names; `step` is always there)."""

    def close(self) -> None:  # noqa: B027 - optional, a no-op by default.
        """Flushes and releases what the logger holds."""


class Dispatcher(Logger):
    """Writes each row to every logger it holds."""

    def __init__(self, loggers: Sequence[Logger]):
        self._loggers = list(loggers)

    def write(self, row: Mapping[str, Any]) -> None:
        for logger in self._loggers:
            logger.write(row)

    def close(self) -> None:
        for logger in self._loggers:
            logger.close()


def plain(value: Any) -> Any:
    """A Python number from a tensor or numpy scalar; other values unchanged."""
    if hasattr(value, "item"):
        value = value.item()
    return value


# --- CSV ---------------------------------------------------------------------------------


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


class CSVLogger(Logger):
    """Appends rows to a CSV file, one `write` call per row.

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


# --- TensorBoard ---------------------------------------------------------------------------


class TensorBoardLogger(Logger):
    """Each numeric column as a scalar `<label>/<column>` (a `<label>_` prefix dropped) at `step`.

    A writer that fails (a full disk) is reported once and turned off; training goes on.
    """

    def __init__(self, writer: SharedSummaryWriter, label: str):
        self._writer = writer
        self._label = label

    def write(self, row: Mapping[str, Any]) -> None:
        if self._writer.failed:
            return
        for key, value in row.items():
            value = plain(value)
            if key in INDEX_COLUMNS or not isinstance(value, (int, float)) or isinstance(value, bool):
                continue
            tag = key[len(self._label) + 1 :] if key.startswith(self._label + "_") else key
            self._writer.add_scalar(f"{self._label}/{tag}", float(value), int(row["step"]))


def _quiet_writer_threads() -> None:
    """TensorBoard's writer thread dies on an OSError (a full disk, a deleted folder) with a traceback; the
    error is also raised at the next write, where `SharedSummaryWriter` reports it in one line. Only that
    thread's traceback is silenced; every other thread's still prints."""
    previous = threading.excepthook
    if getattr(previous, "_quiets_tensorboard", False):
        return

    def hook(args):
        if type(args.thread).__name__ == "_AsyncWriterThread" and isinstance(args.exc_value, OSError):
            return
        previous(args)

    hook._quiets_tensorboard = True
    threading.excepthook = hook


class SharedSummaryWriter:
    """One TensorBoard event file for a run's streams; the first failure is reported and ends it."""

    def __init__(self, logdir: str, resume_step: int | None, warn: Callable[[str], None] = print):
        from torch.utils.tensorboard import SummaryWriter

        _quiet_writer_threads()
        self.failed = False
        self._warn = warn
        self._logdir = logdir
        # purge_step drops events a killed run wrote after its checkpoint.
        purge = None if resume_step is None else resume_step + 1
        self._writer = self._guard(lambda: SummaryWriter(logdir, purge_step=purge))

    def _guard(self, fn):
        if self.failed:
            return None
        try:
            return fn()
        except (OSError, RuntimeError) as error:
            self.failed = True
            self._warn(f"warning: TensorBoard logging stopped ({error}); the CSV files go on.")
            return None

    def add_scalar(self, tag: str, value: float, step: int) -> None:
        # Each event reopens the file by name: were the folder deleted under the run, the writer's thread
        # would die with a traceback. Stop writing instead; the run itself reports the vanished workdir.
        if not self.failed and not os.path.isdir(self._logdir):
            self.failed = True
        self._guard(lambda: self._writer.add_scalar(tag, value, step))

    def close(self) -> None:
        if self._writer is not None and not self.failed and os.path.isdir(self._logdir):
            self._guard(self._writer.close)


class RunLoggers:
    """A run's `train` and `eval` streams: `metrics/<stream>.csv`, TensorBoard in `metrics/tensorboard/`, and extras.

    Args:
      workdir: the run's folder.
      resume_step: the checkpoint's step when resuming (rows after it are dropped).
      extra: more loggers per stream (e.g. the terminal display).
      warn: where warnings go.
    """

    STREAMS = ("train", "eval")

    def __init__(
        self,
        workdir: str,
        resume_step: int | None = None,
        extra: Mapping[str, Sequence[Logger]] | None = None,
        warn: Callable[[str], None] = print,
    ):
        metrics = os.path.join(workdir, "metrics")
        self._tb = SharedSummaryWriter(os.path.join(metrics, "tensorboard"), resume_step, warn)
        self.streams: dict[str, Logger] = {}
        for name in self.STREAMS:
            loggers: list[Logger] = [CSVLogger(os.path.join(metrics, f"{name}.csv"), resume_step, warn)]
            loggers.append(TensorBoardLogger(self._tb, name))
            loggers += list((extra or {}).get(name, ()))
            self.streams[name] = Dispatcher(loggers)

    def __getitem__(self, stream: str) -> Logger:
        return self.streams[stream]

    def close(self) -> None:
        for logger in self.streams.values():
            logger.close()
        self._tb.close()
