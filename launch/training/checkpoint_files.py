"""The names of a run's checkpoint files, `<workdir>/checkpoints/ckpt-<step>.pt` and its `latest` link.

Apart from `checkpoints.py`, which writes and reads them, so that what only lists them (a sweep's `--status`)
never imports torch.
"""

from __future__ import annotations

import os
import re

NAME = re.compile(r"^ckpt-(\d+)\.pt$")
LATEST = "latest"


def checkpoint_dir(workdir: str) -> str:
    return os.path.join(workdir, "checkpoints")


def list_checkpoints(directory: str) -> list[str]:
    """Complete checkpoint files in `directory`, oldest first."""
    if not os.path.isdir(directory):
        return []
    found = [(int(m.group(1)), n) for n in os.listdir(directory) if (m := NAME.match(n))]
    return [os.path.join(directory, n) for _, n in sorted(found)]


def step_of(path: str) -> int:
    """The step a checkpoint file's name says (`ckpt-<step>.pt`), or -1 for another name."""
    m = NAME.match(os.path.basename(path))
    return int(m.group(1)) if m else -1
