"""Fans one seed's rows out to every logger it holds."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from launch.loggers.base import Logger, LoggerFailed


class Dispatcher(Logger):
    """Writes each row (and video) to every logger it holds, in order."""

    def __init__(self, loggers: Sequence[Logger]):
        self._loggers = list(loggers)

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        self._each(lambda logger: logger.write(stream, row))

    def write_video(self, path: str, step: int) -> None:
        self._each(lambda logger: logger.write_video(path, step))

    def _each(self, call) -> None:
        """`call` on every logger; a user logger's failure (`LoggerFailed`) is raised once the others have written,
        so the CSVs a resume reads never miss a row for it."""
        failed = None
        for logger in self._loggers:
            try:
                call(logger)
            except LoggerFailed as error:
                failed = failed or error
        if failed is not None:
            raise failed

    def close(self) -> None:
        for logger in self._loggers:
            logger.close()
