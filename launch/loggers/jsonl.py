"""JSON lines, the smallest logger (WORKSPACE.md walks through it): `<workdir>/metrics/<stream>.jsonl`."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

from launch.loggers.base import STREAMS, LogContext, Logger, plain


class JSONLines(Logger):
    """One JSON object per row and stream. It appends: rows a resumed run writes again never reach it."""

    def __init__(self, context: LogContext):
        folder = os.path.join(context.workdir, "metrics")
        os.makedirs(folder, exist_ok=True)
        self._files = {s: open(os.path.join(folder, f"{s}.jsonl"), "a") for s in STREAMS}

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        self._files[stream].write(json.dumps({k: plain(v) for k, v in row.items()}) + "\n")
        self._files[stream].flush()

    def close(self) -> None:
        for f in self._files.values():
            f.close()
