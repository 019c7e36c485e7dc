"""The terminal display of a run: a tqdm bar on a terminal, one plain line per evaluation otherwise."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

from launch.loggers.base import Logger


def significant(x: float) -> str:
    """A return as a person reads it: three significant figures (0.0211, 23.1, 823), whole numbers past 1000."""
    return f"{x:.0f}" if abs(x) >= 1000 else f"{x:.3g}"


class Progress:
    """The bar (when stderr is a terminal and `enabled`) and the lines printed beside it."""

    def __init__(self, total: int, initial: int, enabled: bool = True):
        self._bar = None
        self.postfix: dict[str, str] = {}
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True, smoothing=0.05)

    def step(self, step: int) -> None:
        if self._bar is not None and step % 100 == 0:
            self._bar.update(step - self._bar.n)

    def show(self, **values: str) -> None:
        self.postfix.update(values)
        if self._bar is not None:
            self._bar.set_postfix(self.postfix, refresh=False)

    def write(self, line: str) -> None:
        if self._bar is not None:
            self._bar.write(line)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class TerminalLogger(Logger):
    """The first seed's rows on the terminal: `eval` rows as a line each, `train` rows in the bar's postfix."""

    def __init__(self, progress: Progress):
        self._progress = progress

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        if stream == "eval":
            mean, std = float(row["eval_return_mean"]), float(row["eval_return_std"])
            self._progress.show(eval=significant(mean))
            self._progress.write(f"step {row['step']}: eval return {significant(mean)} ± {significant(std)}")
        else:
            ep, sps = float(row["episode_return"]), float(row["steps_per_second"])
            self._progress.show(ep=significant(ep), sps=f"{sps:.0f}")
