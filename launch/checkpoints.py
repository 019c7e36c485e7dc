"""Atomic, safe-to-load checkpoints in `<workdir>/checkpoints/`.

Each checkpoint is `ckpt-<step>.pt`, written to a temporary file and renamed into
place, so a killed process never leaves a half-written file under a checkpoint
name; `latest` is a symlink swapped atomically to the newest complete one. Files
hold only tensors and plain values and load with `torch.load(weights_only=True)`:
nothing is unpickled.
"""

from __future__ import annotations

import json
import os
import re
from typing import Any

import torch

_NAME = re.compile(r"^ckpt-(\d+)\.pt$")
LATEST = "latest"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, corrupt, or from another run."""


def checkpoint_dir(workdir: str) -> str:
    return os.path.join(workdir, "checkpoints")


def list_checkpoints(directory: str) -> list[str]:
    """Complete checkpoint files in `directory`, oldest first."""
    if not os.path.isdir(directory):
        return []
    found = [(int(m.group(1)), n) for n in os.listdir(directory) if (m := _NAME.match(n))]
    return [os.path.join(directory, n) for _, n in sorted(found)]


def save(directory: str, step: int, state: dict[str, Any], keep: int = 2) -> str:
    """Writes `state` as `ckpt-<step>.pt`, points `latest` at it, keeps the newest `keep`."""
    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, f"ckpt-{step}.pt")
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    link_tmp = os.path.join(directory, f".{LATEST}.tmp")
    if os.path.lexists(link_tmp):
        os.remove(link_tmp)
    os.symlink(os.path.basename(path), link_tmp)
    os.replace(link_tmp, os.path.join(directory, LATEST))
    for old in list_checkpoints(directory)[:-keep] if keep > 0 else []:
        os.remove(old)
    return path


def resolve(path: str) -> str:
    """A checkpoint file from a file, a `checkpoints/` folder or a run's workdir.

    Raises:
      CheckpointError: nothing there is a checkpoint.
    """
    if os.path.isdir(path):
        directory = path if os.path.basename(os.path.normpath(path)) == "checkpoints" else checkpoint_dir(path)
        if not os.path.isdir(directory):
            raise CheckpointError(
                f"{path} holds no run: expected a checkpoint file, a checkpoints/ folder or a workdir."
            )
        latest = os.path.join(directory, LATEST)
        if os.path.exists(latest):
            return os.path.realpath(latest)
        found = list_checkpoints(directory)
        if not found:
            raise CheckpointError(f"{directory} holds no checkpoint (ckpt-<step>.pt).")
        return found[-1]
    if not os.path.exists(path):
        raise CheckpointError(f"Checkpoint {path} does not exist.")
    return os.path.realpath(path)


def load(path: str, map_location="cpu") -> dict[str, Any]:
    """Loads a checkpoint without unpickling; a corrupt one names itself and the one before it.

    Raises:
      CheckpointError: the file is missing, truncated or not a checkpoint.
    """
    path = resolve(path)
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
        if not isinstance(state, dict) or "config" not in state or "agent" not in state:
            raise ValueError("it lacks the 'config' and 'agent' entries of a checkpoint")
    except Exception as error:  # noqa: BLE001 - every failure here means one thing: unusable file.
        earlier = [p for p in list_checkpoints(os.path.dirname(path)) if p != path and _step(p) < _step(path)]
        offer = (
            f" The previous complete checkpoint is {earlier[-1]}: delete {path} to resume from it."
            if earlier
            else " There is no earlier checkpoint in that folder."
        )
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise CheckpointError(f"Checkpoint {path} is corrupt or truncated ({reason}).{offer}") from None
    state["path"] = path
    return state


def _step(path: str) -> int:
    m = _NAME.match(os.path.basename(path))
    return int(m.group(1)) if m else -1


def saved_config(state: dict[str, Any]) -> dict[str, Any]:
    """The resolved config a checkpoint was written with, as a dict."""
    return json.loads(state["config"])
