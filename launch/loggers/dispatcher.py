"""Fans one seed's rows out to every logger it holds."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from launch.loggers.base import Logger


class Dispatcher(Logger):
    """Writes each row (and video) to every logger it holds, in order."""

    def __init__(self, loggers: Sequence[Logger]):
        self._loggers = list(loggers)

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        for logger in self._loggers:
            logger.write(stream, row)

    def write_video(self, path: str, step: int) -> None:
        for logger in self._loggers:
            logger.write_video(path, step)

    def close(self) -> None:
        for logger in self._loggers:
            logger.close()
