"""The checks a sweep makes before any cell runs: cell folders that hold another config's run, devices against the
GPUs cells ask Ray for, precisions this machine has, and time limits that cut a task's episodes short."""

from __future__ import annotations

import json
import os

from launch.sweeping.grid import Cell
from launch.sweeping.sweep_file import SweepError
from launch.training.resolve import CONFIG_JSON, ConfigError, first_difference, resolve_config


def check_existing(cells: list[Cell]) -> None:
    """Refuses a cell folder that holds a run of another config than its cell's (an arm redefined since).

    Raises:
      SweepError: naming the cell, the first differing field and the fix.
    """
    for cell in cells:
        if difference := config_difference(cell):
            raise SweepError(
                f"cell {cell.name}: {cell.workdir} holds a run of another config ({difference}); was the arm "
                "changed after it ran? Give the changed arm a new name, or delete that folder to rerun it."
            )


def config_difference(cell: Cell) -> str | None:
    """The first field where the run in a cell's folder differs from the cell's config, or None (no run yet, or
    a config the cell's own run will refuse, in its log)."""
    try:
        with open(os.path.join(cell.workdir, CONFIG_JSON)) as f:
            saved = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(saved, dict):
        return None
    try:
        return first_difference(saved, resolve_config(cell.config)) or None
    except ConfigError:
        return None


def check_devices(cells: list[Cell], gpus_per_cell: float) -> None:
    """Refuses cells whose device does not match the GPUs they ask Ray for, naming the fix.

    Ray hides a GPU only from a task that asks for one: cells on `cuda` asking for none all
    start on GPU 0 at once, and a cell that asks for one sees its GPU as `cuda:0`.
    """
    for cell in cells:
        device = str(cell.config.get("device") or "cpu")
        if device.startswith("cuda") and gpus_per_cell == 0:
            raise SweepError(
                f"cell {cell.name} trains on device={device!r} but --gpus_per_cell is 0, so Ray would start "
                "every cell on GPU 0 at once: pass --gpus_per_cell=1 (a GPU a cell) or 0.5 (two cells a GPU)."
            )
        if device.startswith("cuda:") and device != "cuda:0":
            raise SweepError(
                f"cell {cell.name} trains on device={device!r}, but Ray gives each cell its GPU as cuda:0: "
                "set device='cuda' and let --gpus_per_cell place the cells."
            )
        if device == "cpu" and gpus_per_cell > 0:
            raise SweepError(
                f"cell {cell.name} trains on the CPU but --gpus_per_cell={gpus_per_cell:g} would hold a GPU idle: "
                "add device='cuda' to the sweep's overrides, or drop --gpus_per_cell."
            )


def precision_had_here(cell: Cell) -> bool:
    """Whether this machine has the cell's precision (bfloat16 needs bfloat16 matmuls)."""
    if cell.config.get("precision") != "bfloat16":
        return True
    import torch

    from agents import precision

    return precision.bfloat16_supported(torch.device(cell.config["device"]))


def time_limit_notes(cells: list[Cell]) -> list[str]:
    """A line per task whose episodes the sweep's `time_limit` cuts short of the task's own.

    A base config's `time_limit` applies to every task of the sweep (`configs/smoke.py`'s 50
    steps would score cartpole-swingup near 0), so the sweep says so before it runs.
    """
    import environments

    notes: dict[str, str] = {}
    for cell in cells:
        limit = cell.config.get("time_limit")
        if limit is None or cell.env in notes:
            continue
        env = environments.make(cell.env, seed=0, action_repeat=int(cell.config.get("action_repeat") or 1))
        own = env.episode_limit
        env.close()
        if own is None or limit < own:
            notes[cell.env] = (
                f"note: {cell.env}: episodes end at {limit} steps (time_limit, from the sweep's base config or "
                f"overrides), the task's own at {own if own is not None else 'none'}; overrides "
                "{'time_limit': None} keep each task's own."
            )
    return list(notes.values())
