"""TensorBoard events in `<workdir>/metrics/tensorboard/`: each measurement as `<stream>/<column>` at `step`."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Mapping
from typing import Any

from launch.loggers.base import LogContext, Logger, scalars


class TensorBoardLogger:
    """One stream's measurements as scalars `<label>/<column>` (a `<label>_` prefix dropped) at `step`.

    A writer that fails (a full disk) is reported once and turned off; training goes on.
    """

    def __init__(self, writer: SharedSummaryWriter, label: str):
        self._writer = writer
        self._label = label

    def write(self, row: Mapping[str, Any]) -> None:
        if self._writer.failed:
            return
        for key, value in scalars(row).items():
            tag = key[len(self._label) + 1 :] if key.startswith(self._label + "_") else key
            self._writer.add_scalar(f"{self._label}/{tag}", value, int(row["step"]))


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


class TensorBoard(Logger):
    """A seed's one event file for both streams; resume purges the events past the checkpoint (`HANDLES_RESUME`)."""

    HANDLES_RESUME = True

    def __init__(self, context: LogContext):
        self._writer = SharedSummaryWriter(
            os.path.join(context.workdir, "metrics", "tensorboard"), context.resume_step, context.warn
        )
        self._streams: dict[str, TensorBoardLogger] = {}

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        if stream not in self._streams:
            self._streams[stream] = TensorBoardLogger(self._writer, stream)
        self._streams[stream].write(row)

    def close(self) -> None:
        self._writer.close()
