"""Training and evaluation metrics as CSV files and TensorBoard scalars."""

from __future__ import annotations

import csv
import os
from typing import Any

TRAIN_COLUMNS = (
    "step",
    "episode",
    "episode_return",
    "episode_length",
    "critic_loss",
    "actor_loss",
    "entropy",
    "alpha",
    "q",
    "steps_per_second",
    "wall_time",
)
EVAL_COLUMNS = ("step", "eval_return_mean", "eval_return_std", "eval_episodes", "wall_time")


class CSVLog:
    """Appends rows to a CSV file; on resume, drops rows past the checkpoint's step.

    Rows written by a killed run after its last checkpoint would otherwise appear
    twice once the resumed run writes them again.
    """

    def __init__(self, path: str, columns: tuple[str, ...], resume_step: int | None = None):
        self.path = path
        self.columns = columns
        os.makedirs(os.path.dirname(path), exist_ok=True)
        kept: list[dict] = []
        if resume_step is not None and os.path.exists(path):
            with open(path, newline="") as f:
                kept = [row for row in csv.DictReader(f) if int(float(row["step"])) <= resume_step]
        self._file = open(path, "w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=columns, extrasaction="ignore")
        self._writer.writeheader()
        self._writer.writerows(kept)
        self._file.flush()

    def write(self, row: dict[str, Any]) -> None:
        self._writer.writerow({k: _plain(row.get(k, "")) for k in self.columns})
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _plain(value):
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


class Logger:
    """`metrics/train.csv`, `metrics/eval.csv` and TensorBoard events under `metrics/tensorboard/`."""

    def __init__(self, workdir: str, resume_step: int | None = None):
        metrics = os.path.join(workdir, "metrics")
        self.train = CSVLog(os.path.join(metrics, "train.csv"), TRAIN_COLUMNS, resume_step)
        self.eval = CSVLog(os.path.join(metrics, "eval.csv"), EVAL_COLUMNS, resume_step)
        from torch.utils.tensorboard import SummaryWriter

        # purge_step drops events a killed run wrote after its checkpoint.
        purge = None if resume_step is None else resume_step + 1
        self._tb = SummaryWriter(os.path.join(metrics, "tensorboard"), purge_step=purge)

    def write_train(self, row: dict[str, Any]) -> None:
        self.train.write(row)
        for key in TRAIN_COLUMNS[2:-1]:
            if row.get(key) not in (None, ""):
                self._tb.add_scalar(f"train/{key}", float(_plain(row[key])), row["step"])

    def write_eval(self, row: dict[str, Any]) -> None:
        self.eval.write(row)
        self._tb.add_scalar("eval/return_mean", row["eval_return_mean"], row["step"])
        self._tb.add_scalar("eval/return_std", row["eval_return_std"], row["step"])

    def close(self) -> None:
        self.train.close()
        self.eval.close()
        self._tb.close()
