"""The terminal display of a run: a tqdm bar on a terminal; otherwise (a log file, a scheduler's output) one
plain line per evaluation and a progress line every `EVERY` seconds (steps, rate, time left), not silence
until the first evaluation."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import Any

from launch.loggers.base import Logger


def significant(x: float) -> str:
    """A return as a person reads it: three significant figures (0.0211, 23.1, 823), whole numbers past 1000."""
    return f"{x:.0f}" if abs(x) >= 1000 else f"{x:.3g}"


EVERY = 60.0  # Seconds between progress lines where there is no bar.


def _duration(seconds: float) -> str:
    seconds = int(seconds)
    return f"{seconds} s" if seconds < 120 else f"{seconds // 60} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


class Progress:
    """The bar (when stderr is a terminal and `enabled`), or a line every `every` seconds (when `enabled` and
    there is no terminal), and the lines printed beside either."""

    def __init__(self, total: int, initial: int, enabled: bool = True, every: float = EVERY, clock=time.monotonic):
        self._bar = None
        self.postfix: dict[str, str] = {}
        self._total, self._lines = total, enabled and not sys.stderr.isatty()
        self._every, self._clock = every, clock
        self._since = (clock(), initial)  # Where the rate is read from.
        self._next = clock() + every
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True, smoothing=0.05)

    def step(self, step: int) -> None:
        if self._bar is not None and step % 100 == 0:
            self._bar.update(step - self._bar.n)
        elif self._lines and step % 10 == 0 and (now := self._clock()) >= self._next:
            self._next = now + self._every
            start, first = self._since
            rate = (step - first) / max(now - start, 1e-9)
            left = f", about {_duration((self._total - step) / rate)} left" if rate > 0 else ""
            print(f"step {step} of {self._total}: {rate:.1f} steps/s{left}", flush=True)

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
