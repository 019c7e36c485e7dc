"""Atomic, safe-to-load checkpoints in `<workdir>/checkpoints/`.

Each checkpoint is `ckpt-<step>.pt`, written to a temporary file and renamed into
place, so a killed process never leaves a half-written file under a checkpoint
name; `latest` is a symlink swapped atomically to the newest complete one. Files
hold only tensors and plain values and load with `torch.load(weights_only=True)`:
nothing is unpickled.

A group of K seeds writes one checkpoint for all of them in the group's workdir; a
seed's own workdir (`<workdir>/seed<s>/`) resolves to it, with the seed's index
(`load(...)["seed_index"]`).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import pickle
import re
import stat
import zlib
from typing import Any

import torch

from launch.training.checkpoint_files import LATEST, NAME, checkpoint_dir, list_checkpoints, step_of

# The layout of what a checkpoint holds. 2: networks with a leading seed axis, and the loop's and
# evaluation environments' states one per seed (the seed-axis change); 1: everything before it.
FORMAT = 2
CHECKSUMS = "checksums"  # Per-entry CRC-32s, written with the state and required and checked on every load.


class CheckpointError(ValueError):
    """A checkpoint that cannot be used or written: missing, corrupt, unsafe, from another run, a full disk."""


def outside_workdir(workdir: str) -> str | None:
    """The first of `workdir`'s `checkpoints/` folder and its `ckpt-<step>.pt` files that is a link resolving
    outside `workdir` (another workdir's folder, a file elsewhere), or None: a run owns what it writes and prunes."""
    home = os.path.realpath(workdir)
    directory = checkpoint_dir(workdir)
    for path in [directory, *list_checkpoints(directory)]:
        if os.path.islink(path):
            real = os.path.realpath(path)
            if real != home and not real.startswith(home + os.sep):
                return path
    return None


def save(directory: str, step: int, state: dict[str, Any], keep: int = 2) -> str:
    """Writes `state` as `ckpt-<step>.pt`, points `latest` at it, keeps the newest `keep`.

    Raises:
      CheckpointError: the file could not be written (a full disk, say); the previous
        checkpoints and `latest` are untouched and no temporary file is left.
    """
    path = os.path.join(directory, f"ckpt-{step}.pt")
    tmp = path + ".tmp"
    try:
        os.makedirs(directory, exist_ok=True)
        state = {**state, "format": FORMAT}
        state[CHECKSUMS] = checksums(state)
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
    except (OSError, RuntimeError) as error:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        before = [p for p in list_checkpoints(directory) if p != path]
        kept = f"{before[-1]} is untouched" if before else "no earlier checkpoint exists"
        raise CheckpointError(
            f"Could not write checkpoint {path}: {_reason(error)}; {kept}. Free space and rerun to resume."
        ) from None
    for old in list_checkpoints(directory)[:-keep] if keep > 0 else []:
        os.remove(old)
    return path


def remove_stale(directory: str) -> list[str]:
    """Removes temporary files a killed writer left in `directory`; returns their paths."""
    if not os.path.isdir(directory):
        return []
    stale = [os.path.join(directory, n) for n in os.listdir(directory) if n.endswith(".tmp")]
    for path in stale:
        os.remove(path)
    return stale


def _reason(error: BaseException) -> str:
    """`no space left on device` for ENOSPC however torch wraps it, else the first line of the error."""
    chain = error
    while chain is not None:
        if isinstance(chain, OSError) and chain.errno == errno.ENOSPC:
            return "no space left on device"
        chain = chain.__cause__ or chain.__context__
    text = str(error)
    if "unexpected pos" in text or "No space left" in text:
        return "no space left on device"
    return text.splitlines()[0] if text else type(error).__name__


def _group_seed(path: str) -> tuple[str, int] | None:
    """For a seed's workdir inside a group's: the group's workdir and the seed's index in it."""
    from launch.training.resolve import read_config_json

    own = read_config_json(path)
    group_dir = os.path.dirname(os.path.abspath(path))
    group = read_config_json(group_dir)
    if own is None or group is None or len(group.get("seeds") or ()) < 2 or own.get("seed") not in group["seeds"]:
        return None
    return group_dir, group["seeds"].index(own["seed"])


def group_of_seed_folder(path: str) -> str | None:
    """The group's workdir when `path` is one of its seeds' folders (`<group>/seed<s>/`), else None."""
    found = _group_seed(path) if os.path.isdir(path) else None
    return None if found is None else found[0]


def locate(path: str) -> tuple[str, int | None]:
    """A checkpoint file from a file, a `checkpoints/` folder, a run's workdir or a group's seed workdir.

    Returns:
      The file, and the seed's index in its group when `path` named one seed of a group.

    Raises:
      CheckpointError: nothing there is a checkpoint.
    """
    if os.path.isdir(path) and not os.path.isdir(checkpoint_dir(path)):
        group = _group_seed(path)
        if group is not None:
            return resolve(group[0]), group[1]
    return resolve(path), None


def resolve(path: str) -> str:
    """A checkpoint file from a file, a `checkpoints/` folder or a run's workdir.

    Raises:
      CheckpointError: nothing there is a checkpoint.
    """
    if os.path.isdir(path):
        directory = path if os.path.basename(os.path.normpath(path)) == "checkpoints" else checkpoint_dir(path)
        if not os.path.isdir(directory) and os.path.exists(os.path.join(path, "config.json")):
            raise CheckpointError(
                f"{path} is a run with no checkpoint yet (the first is written at its checkpoint_every step, or when "
                "it is stopped): wait for it, or stop it with Ctrl-C, which writes one."
            )
        if not os.path.isdir(directory):
            runs = sorted(n for n in os.listdir(path) if os.path.isdir(checkpoint_dir(os.path.join(path, n))))
            seeds = sorted(n for n in os.listdir(path) if re.match(r"^seeds?\d", n))
            inside = runs or seeds
            hint = (
                f": it holds {', '.join(inside[:6])}{', ...' if len(inside) > 6 else ''}, give one of them"
                if inside
                else ""
            )
            raise CheckpointError(
                f"{path} holds no run{hint} (expected a checkpoint file, a checkpoints/ folder or a workdir)."
            )
        latest = os.path.join(directory, LATEST)
        if os.path.lexists(latest):
            return _own_latest(directory, latest)
        found = list_checkpoints(directory)
        if not found:
            raise CheckpointError(f"{directory} holds no checkpoint (ckpt-<step>.pt).")
        return found[-1]
    if not os.path.exists(path):
        there = [os.path.basename(p) for p in list_checkpoints(os.path.dirname(path) or ".")]
        listed = f"; {os.path.dirname(path) or '.'} holds {', '.join(there)}" if there else ""
        raise CheckpointError(f"Checkpoint {path} does not exist{listed}.")
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise CheckpointError(f"Checkpoint {path} is not a regular file: give a checkpoint file or a run's workdir.")
    with open(path, "rb") as f:
        if f.read(4) != b"PK\x03\x04":  # torch.save writes a zip archive; a CSV or a config is not one.
            raise CheckpointError(
                f"{path} is not a checkpoint (a ckpt-<step>.pt file torch wrote): give a checkpoint file or a run's "
                "workdir."
            )
    return _followed(path)


def _own_latest(directory: str, latest: str) -> str:
    """The checkpoint `latest` names, which must be a link to a `ckpt-<step>.pt` file of `directory` itself: a run
    resumes from its own checkpoints only (one of another workdir's would leave a silent gap in its logs)."""
    newest = list_checkpoints(directory)
    fix = f"remove {latest} to resume from the newest, {newest[-1]}" if newest else f"remove {latest}"
    if not os.path.islink(latest):
        kind = "a folder" if os.path.isdir(latest) else "a plain file"
        raise CheckpointError(f"{latest} is {kind}, not a link to a checkpoint: {fix}.")
    target = os.readlink(latest)
    if os.path.basename(target) != target or not NAME.match(target):
        raise CheckpointError(
            f"{latest} points at {target}, which is not a checkpoint of {directory} itself (ckpt-<step>.pt beside "
            f"it); a run resumes only from its own checkpoints: {fix}."
        )
    if not os.path.isfile(os.path.join(directory, target)):  # Deleted (as a corrupt one's message says): the newest.
        if not newest:
            raise CheckpointError(f"{directory} holds no checkpoint (ckpt-<step>.pt); {latest} points at {target}.")
        return newest[-1]
    return os.path.join(directory, target)


def _followed(path: str) -> str:
    """The file `path` names once its links are followed, as relative as `path` was given.

    Unlike `os.path.realpath`, a relative workdir's checkpoint stays relative, so the
    logs a run writes (and commits) name it the same way `save` does.
    """
    for _ in range(40):  # The kernel's own limit on a chain of links.
        if not os.path.islink(path):
            return path
        path = os.path.join(os.path.dirname(path), os.readlink(path))
    return os.path.realpath(path)


def load(path: str, map_location="cpu", mmap: bool = False) -> dict[str, Any]:
    """Loads a checkpoint without unpickling; a corrupt one names itself and the one before it.

    Args:
      path: a checkpoint file, a `checkpoints/` folder, a run's workdir, or a seed's workdir
        in a group's (`state["seed_index"]` is then that seed's index; 0 for a single run;
        None for a group's checkpoint named directly).
      map_location: where tensors go.
      mmap: map the file instead of reading it into memory (no copy of the replay is made;
        its bytes are still read once, by the checksum check).

    Raises:
      CheckpointError: the file is missing, truncated, holds objects other than tensors
        and plain values, or is not a checkpoint.
    """
    path, seed_index = locate(path)
    try:
        state = torch.load(path, map_location=map_location, weights_only=True, mmap=mmap)
        if not isinstance(state, dict) or "config" not in state or "agent" not in state:
            raise ValueError("it lacks the 'config' and 'agent' entries of a checkpoint")
        saved_config(state)
    except pickle.UnpicklingError as error:
        if "weights_only" not in str(error).lower() and "weights only" not in str(error).lower():
            raise CheckpointError(
                f"Checkpoint {path} is corrupt or truncated ({_reason(error)}).{_offer(path)}"
            ) from None
        raise CheckpointError(
            f"Checkpoint {path} holds objects other than tensors and plain values, so it will not be loaded "
            f"(loading it could run code).{_offer(path)}"
        ) from None
    except Exception as error:  # noqa: BLE001 - every other failure here means one thing: unusable file.
        raise CheckpointError(f"Checkpoint {path} is corrupt or truncated ({_reason(error)}).{_offer(path)}") from None
    damaged = _first_damaged(state)
    if damaged is not None:
        raise CheckpointError(
            f"Checkpoint {path} is damaged: {damaged}"
            + ("" if "missing" in damaged else " does not match the checksum written with it")
            + f" (a flipped bit on disk or in a copy).{_offer(path)}"
        )
    # Format 2 written before the field existed is told apart by its evaluation environments' states, one per seed.
    version = state.get("format", 2 if isinstance(state.get("eval_env_rng"), list) else 1)
    if version != FORMAT:
        raise CheckpointError(
            f"Checkpoint {path} has format {version} and this code reads format {FORMAT} (networks with a seed "
            "axis), so it can neither resume nor render: retrain, or check out the commit that wrote it."
        )
    state["path"] = path
    if seed_index is None and len(saved_config(state).get("seeds") or [0]) == 1:
        seed_index = 0
    state["seed_index"] = seed_index
    return state


def _leaves(tree: Any, prefix: str = ""):
    """`(dotted path, leaf)` of every tensor and plain value in a checkpoint's state, in a fixed order."""
    if isinstance(tree, dict):
        for key in sorted(tree, key=str):
            if not (prefix == "" and key in (CHECKSUMS, "path", "seed_index")):  # Not part of what was written.
                yield from _leaves(tree[key], f"{prefix}{key}.")
    elif isinstance(tree, list | tuple):
        for i, value in enumerate(tree):
            yield from _leaves(value, f"{prefix}{i}.")
    else:
        yield prefix[:-1], tree


def _crc(value: Any) -> int:
    if isinstance(value, torch.Tensor):
        data = value.detach().cpu().contiguous().reshape(-1).view(torch.uint8).numpy()
        return zlib.crc32(data, zlib.crc32(f"{value.dtype}{tuple(value.shape)}".encode()))
    return zlib.crc32(repr(value).encode())


def checksums(state: dict[str, Any]) -> dict[str, int]:
    """A CRC-32 of every tensor's bytes (and of every plain value) of `state`, by dotted path.

    torch does not check the CRCs of its own zip entries, and a flipped bit in a weight is
    usually still a finite number that no guard would notice: `load` checks these instead.
    """
    return {where: _crc(value) for where, value in _leaves(state)}


def _first_damaged(state: dict[str, Any]) -> str | None:
    """The first entry of a loaded `state` whose checksum differs, or that the checksums are missing or unreadable
    (None: all match). A checkpoint of this format is always written with them, so none is never taken for fine:
    no single damaged field can switch the check off."""
    written = state.get(CHECKSUMS)
    if not isinstance(written, dict) or not all(isinstance(v, int) for v in written.values()):
        return f"its {CHECKSUMS!r} entry, which is missing or unreadable"
    found = checksums(state)
    for where in sorted(set(written) | set(found)):
        if written.get(where) != found.get(where):
            return where if where in found else f"{where} (missing)"
    return None


def _offer(path: str) -> str:
    step = step_of(path)
    earlier = [p for p in list_checkpoints(os.path.dirname(path)) if p != path and (step < 0 or step_of(p) < step)]
    if earlier:
        return f" The previous complete checkpoint is {earlier[-1]}: delete {path} to resume from it."
    return " There is no earlier checkpoint in that folder."


def saved_agent(state: dict[str, Any]) -> dict[str, Any]:
    """The agent's own saved state (what `Agent.state_dict` returned); what is inside is the agent's business."""
    return state["agent"]


def saved_config(state: dict[str, Any]) -> dict[str, Any]:
    """The resolved config a checkpoint was written with, as a dict."""
    config = json.loads(state["config"])
    if not isinstance(config, dict) or "agent" not in config or "env" not in config:
        raise ValueError("its saved config lacks 'env' and 'agent'")
    return config
