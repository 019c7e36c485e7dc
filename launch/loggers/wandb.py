"""Weights & Biases: one W&B run per seed, grouped by the run (or sweep cell), the resolved config as its config.

Each row is logged at its `step` as `<stream>/<column>` (the CSV's columns); evaluation videos
go as `eval/video` when `video_every` is set. W&B is configured as its users expect, from the
environment: `WANDB_MODE` (`offline` to write only locally, `disabled`), `WANDB_PROJECT`
(default "sspg"), `WANDB_ENTITY`, `WANDB_DIR` (default: the seed's workdir). A seed's run id
is kept in `<workdir>/metrics/wandb_run_id`, so a resumed run continues the same W&B run.
"""

from __future__ import annotations

import importlib.util
import os
import uuid
from collections.abc import Mapping
from typing import Any

from launch.loggers.base import LogContext, Logger, scalars

RUN_ID_FILE = "wandb_run_id"
DEFAULT_PROJECT = "sspg"
GROUP_LENGTH = 128  # W&B's limit on a group's name.


class WandB(Logger):
    """A seed's W&B run."""

    @classmethod
    def requirement(cls) -> str | None:
        return None if importlib.util.find_spec("wandb") else "pip install wandb"

    def __init__(self, context: LogContext):
        import wandb

        metrics = os.path.join(context.workdir, "metrics")
        os.makedirs(metrics, exist_ok=True)
        id_path = os.path.join(metrics, RUN_ID_FILE)
        if os.path.exists(id_path):
            with open(id_path) as f:
                run_id = f.read().strip()
        else:
            run_id = uuid.uuid4().hex[:16]
            with open(id_path, "w") as f:
                f.write(run_id + "\n")
        group = os.path.normpath(context.group)[-GROUP_LENGTH:]
        self._wandb = wandb
        self._run = wandb.init(
            project=os.environ.get("WANDB_PROJECT", DEFAULT_PROJECT),
            dir=os.environ.get("WANDB_DIR") or context.workdir,
            id=run_id,
            resume="allow",
            group=group,
            name=f"{group}/seed{context.config['seed']}",
            config=dict(context.config),
            reinit="create_new",
        )

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        values = {f"{stream}/{k}": v for k, v in scalars(row).items()}
        self._run.log(values, step=int(row["step"]))

    def write_video(self, path: str, step: int) -> None:
        self._run.log({"eval/video": self._wandb.Video(path, format="mp4")}, step=step)

    def close(self) -> None:
        self._run.finish()
