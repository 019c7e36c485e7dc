"""A sweep file expanded into cells, each checked before any runs; which cells are finished.

A sweep file is a Python file with `get_config()` returning a ConfigDict (as a config
file, so `--sweep.seeds=...` overrides a field):

    base       a config file, e.g. "configs/smoke.py" (relative to the project's root)
    envs       task names, e.g. ["dmc:walker-walk", "dmc:cheetah-run"]
    agents     the arms to run: names of `arms`, or config parameters (agents or presets,
               e.g. "sspg", "sac", "official"), each an arm of itself; default: every arm
    seeds      e.g. [0, 1, 2, 3, 4]
    overrides  config fields for every cell, nested as the config: {"num_steps": 100_000, "agent": {"actor_lr": 1e-3}}
    arms       (optional) named arms, each a config parameter and its own overrides, applied
               after the sweep's: {"sac-fixed": {"config": "sac", "overrides": {"agent": {"tune_alpha": False}}}}
    seeds_per_cell  (optional, default 1) seeds trained together as one group, one process
               (`num_seeds`, seeds as a batch axis): 5 makes seeds (0, ..., 4) one cell
    exclude    (optional) (env, arm) pairs the grid leaves out, for a study whose arms are not
               a full product: (("gym:Hopper-v4", "sac-half-entropy"),)

A cell is one (env, arm, seed group): a training run in `<dir>/<env>/<arm>/seed<k>/`
with the usual layout, or for a group of seeds `<dir>/<env>/<arm>/seeds<a>-<b>/`
holding `seed<k>/` per seed. A named arm's cells carry its name as their `variant`, the
label tables and plots give them. `<dir>/sweep.json` records the sweep's base, overrides
and seeds_per_cell; a `--dir` holding a sweep with others is refused, while a changed
grid (envs, arms, seeds) adds cells and leaves the finished ones alone. A cell folder
whose saved config is not its arm's (an arm redefined after it ran) is refused by
`check_existing`, so a table never shows a run under another arm's name.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.util
import json
import os
import tempfile
import time
from typing import Any

from agents import registry
from agents.config import AgentConfigError
from configs import base
from launch.training.resolve import CONFIG_JSON, SEED_DIR, ConfigError, first_difference, flatten, resolve_config

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # launch/sweeping/ -> the project.
FIELDS = ("base", "envs", "agents", "seeds", "overrides", "seeds_per_cell", "arms", "exclude")
REQUIRED = ("base", "envs", "seeds")
ARM_FIELDS = ("config", "overrides")
CELL_FILE = "cell.json"  # Written by a cell that ran to its num_steps.
SWEEP_FILE = "sweep.json"


class SweepError(ValueError):
    """A sweep that cannot run; the message names what to fix."""


@dataclasses.dataclass(frozen=True)
class Cell:
    """One training run of a sweep."""

    env: str
    agent: str  # The arm's name.
    seeds: tuple[int, ...]  # One, or a group trained together.
    workdir: str
    config: dict[str, Any]  # The cell's config, before resolution (what `launch.training.train.train` takes).

    @property
    def name(self) -> str:
        seeds = self.seeds
        return f"{self.env} {self.agent} " + (
            f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}"
        )

    @property
    def log(self) -> str:
        return os.path.join(self.workdir, "log.txt")


def load_python_file(path: str, what: str = "config file", example: str = "configs/walker.py"):
    """A config or sweep file (a path, or one relative to the project root) as a module.

    Raises:
      SweepError: naming the file as `what`, with `example`, when there is no such file.
    """
    name = path if os.path.isabs(path) else os.path.join(ROOT, path)
    if not os.path.isfile(name):
        raise SweepError(f"{path} is not a {what} (e.g. {example}).")
    refuse_duplicate_keys(name, what, shown=path)
    spec = importlib.util.spec_from_file_location(f"_loaded_{abs(hash(name))}", name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def refuse_duplicate_keys(name: str, what: str, shown: str | None = None) -> None:
    """A dict literal that names a key twice (two arms of one name) keeps the last silently: refused.

    Raises:
      SweepError: naming the file, the key and both lines.
    """
    import ast

    try:
        with open(name) as f:
            tree = ast.parse(f.read(), filename=name)
    except (OSError, SyntaxError, ValueError):
        return  # Importing it reports that, in its own words.
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            first: dict[object, int] = {}
            for key in node.keys:
                if isinstance(key, ast.Constant) and isinstance(key.value, str | int):
                    if key.value in first:
                        raise SweepError(
                            f"{what} {shown or name}: {key.value!r} is a key twice in one dict (lines "
                            f"{first[key.value]} and {key.lineno}); only the last would count: give each its own name."
                        )
                    first[key.value] = key.lineno


def expand(sweep, directory: str, check: bool = True) -> list[Cell]:
    """Every cell of `sweep` under `directory`, each config checked unless `check` is False (a reader
    of finished cells, which need not be runnable on this machine: bfloat16 where it has none).

    Raises:
      SweepError: a misspelt sweep field or override, an unknown env, agent or preset, a bad value.
    """
    values = sweep.to_dict() if hasattr(sweep, "to_dict") else dict(sweep)
    unknown = sorted(set(values) - set(FIELDS))
    missing = [f for f in REQUIRED if f not in values]
    if not unknown and not missing and "agents" not in values and not values.get("arms"):
        missing = ["agents"]
    if unknown or missing:
        what = f"unknown field '{unknown[0]}'" if unknown else f"no '{missing[0]}'"
        raise SweepError(f"the sweep file has {what}; its fields are {', '.join(FIELDS)}.")
    module = load_python_file(values["base"], "config file for the sweep's base", "base='configs/walker.py'")
    overrides = flatten(values.get("overrides") or {})
    for key in ("num_seeds", "seeds", "seed"):  # The sweep lays out its seeds: an override would count one twice.
        if key in overrides:
            raise SweepError(
                f"sweep override {key!r}: a sweep's seeds are its own (sweep.seeds, and sweep.seeds_per_cell to "
                "train several as one group); drop the override."
            )
    arms = _arms(values.get("arms"))
    if "agents" not in values:
        values["agents"] = list(arms)
    for key in ("envs", "agents", "seeds"):
        if not values[key] or not isinstance(values[key], (list, tuple)):
            raise SweepError(f"sweep.{key} must be a non-empty list, got {values[key]!r}.")
    if len(set(values["agents"])) != len(values["agents"]):
        raise SweepError(f"sweep.agents holds duplicates: {list(values['agents'])}.")
    bad = [s for s in values["seeds"] if not isinstance(s, int) or isinstance(s, bool) or s < 0]
    if bad:
        raise SweepError(f"sweep.seeds must be integers >= 0, got {bad[0]!r} in {list(values['seeds'])}.")
    if len(set(values["seeds"])) != len(values["seeds"]):
        raise SweepError(f"sweep.seeds holds duplicates: {list(values['seeds'])}.")
    per = values.get("seeds_per_cell", 1)
    if not isinstance(per, int) or isinstance(per, bool) or per < 1:
        raise SweepError(f"sweep.seeds_per_cell must be an integer >= 1, got {per!r}.")
    seeds = list(values["seeds"])
    groups = [tuple(seeds[i : i + per]) for i in range(0, len(seeds), per)]
    _check_envs(values["envs"])
    known = [*values["agents"], *arms, *registry.AGENTS, *base.presets()]
    excluded = _excluded(values.get("exclude"), values["envs"], known)
    cells = []
    with tempfile.TemporaryDirectory() as scratch:
        for env in values["envs"]:
            for agent in values["agents"]:
                if (env, agent) in excluded:
                    continue
                for group in groups:
                    which = f"seed{group[0]}" if len(group) == 1 else f"seeds{group[0]}-{group[-1]}"
                    workdir = os.path.join(directory, env.replace(":", "_"), str(agent), which)
                    config = _cell_config(module, str(agent), arms, overrides, env, group, workdir)
                    if check and group == groups[0]:  # Seeds change no field's validity: check one.
                        _check(config, os.path.join(scratch, "run"), f"{env} {agent}")
                    config["precision"] = saved_precision(workdir) or config["precision"]
                    cells.append(Cell(env, str(agent), group, workdir, config))
    return cells


def _excluded(raw, envs, agents) -> set[tuple[str, str]]:
    """The sweep's `exclude` as (env, arm) pairs, each naming a known task and a known arm (named, an agent or
    a preset), so that `--sweep.envs` and `--sweep.agents` can narrow a grid without editing its `exclude`,
    while a misspelt name in it is still refused."""
    pairs = set()
    for pair in raw or ():
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise SweepError(
                f"sweep.exclude holds {pair!r}: each entry is an (env, arm) pair, e.g. ('gym:Hopper-v4', 'sac')."
            )
        env, agent = pair
        what = None
        if env not in envs and not _known_task(env):
            what = f"{env!r} is no task (not in sweep.envs, and `make` does not know it)"
        elif agent not in agents:
            what = f"{agent!r} is no arm, agent or preset"
        if what:
            raise SweepError(f"sweep.exclude pair {tuple(pair)!r}: {what}; name a known task and arm.")
        pairs.add((env, agent))
    return pairs


def _known_task(name) -> bool:
    """Whether `environments.make` knows `name` (an import path counts: its module is the user's)."""
    from environments import registry as tasks

    try:
        family, _ = tasks.parse_name(name)
    except ValueError:
        return False
    return family == tasks.PATH or name in tasks.list_names()


@dataclasses.dataclass(frozen=True)
class Arm:
    """A named arm: a config parameter (an agent or a preset) and overrides applied after the sweep's."""

    config: str
    overrides: dict[str, Any]


def _arms(raw) -> dict[str, Arm]:
    """The sweep's named arms, each checked for its shape (its overrides are checked with the cells)."""
    if raw is None:
        return {}
    raw = raw.to_dict() if hasattr(raw, "to_dict") else raw
    if not isinstance(raw, dict):
        raise SweepError(f"sweep.arms must be a dict of name to {{'config': ..., 'overrides': ...}}, got {raw!r}.")
    arms = {}
    for name, arm in raw.items():
        if not isinstance(name, str) or not name or name != os.path.basename(name) or name.startswith("."):
            raise SweepError(f"sweep arm name {name!r} must be a plain folder name, e.g. 'sac-fixed'.")
        if name in base.presets() or name in registry.AGENTS:
            raise SweepError(f"sweep arm {name!r} has an agent's or preset's own name: call it e.g. '{name}-mine'.")
        if not isinstance(arm, dict) or "config" not in arm or set(arm) - set(ARM_FIELDS):
            wrong = sorted(set(arm) - set(ARM_FIELDS)) if isinstance(arm, dict) else []
            close = difflib.get_close_matches(wrong[0], ARM_FIELDS, n=1) if wrong else []
            hint = f" (did you mean {close[0]!r} for {wrong[0]!r}?)" if close else ""
            raise SweepError(
                f"sweep arm {name!r} must be {{'config': <agent or preset>, 'overrides': {{...}}}}, got {arm!r}{hint}."
            )
        overrides = arm.get("overrides") or {}
        if not isinstance(overrides, dict):
            raise SweepError(f"sweep arm {name!r}: overrides must be a dict of config fields, got {overrides!r}.")
        arms[name] = Arm(str(arm["config"]), flatten(overrides))
    return arms


def _cell_config(
    module, arm: str, arms: dict[str, Arm], overrides: dict, env: str, seeds: tuple, workdir: str
) -> dict[str, Any]:
    named = arms.get(arm)
    parameter = named.config if named else arm
    for name in (overrides.get("agent.name"), named and named.overrides.get("agent.name")):
        if registry.is_path(name):  # Before the base config is built: its fields become the config's.
            try:
                registry.config_class(name)
            except AgentConfigError as error:
                raise SweepError(f"sweep arm {arm!r}: {error}") from None
    try:
        config = module.get_config(parameter)
    except Exception as error:  # noqa: BLE001 - a base config's own code may raise anything: one line for all.
        where = f"sweep arm {arm!r} (config {parameter!r})" if named else f"sweep agent {arm!r}"
        reason = str(error) if isinstance(error, (AgentConfigError, ValueError)) else f"{type(error).__name__}: {error}"
        raise SweepError(f"{where}: {reason}") from None
    _apply(config, overrides, "sweep override")
    if named:
        _apply(config, named.overrides, f"sweep arm {arm!r}: override")
        config.variant = arm  # The arm's name is its label in tables and plots.
    config.env, config.seed, config.workdir, config.progress = env, seeds[0], workdir, False
    config.name = cell_name(env, arm)  # The base config's name names its own task, not the cell's.
    config.seeds = seeds if len(seeds) > 1 else None
    return config.to_dict()


def cell_name(env: str, arm: str) -> str:
    """A cell's `name`, its task and arm: `cheetah-run-sac-fixed` for `dmc:cheetah-run` and `sac-fixed`."""
    return f"{env.partition(':')[2] or env}-{arm}"


def _apply(config, overrides: dict[str, Any], what: str) -> None:
    for key, value in overrides.items():
        try:
            base.apply(config, {key: value})  # The config is locked: a field it lacks raises.
        except (KeyError, AttributeError):
            fields = flatten(config.to_dict())
            close = difflib.get_close_matches(key, list(fields), n=1)
            hint = f"did you mean {close[0]!r}?" if close else "see configs/base.py"
            raise SweepError(f"{what} {key!r} is not a config field ({hint}).") from None
        except (TypeError, ValueError) as error:
            raise SweepError(f"{what} {key}={value!r}: {error}") from None


def check_existing(cells: list[Cell]) -> None:
    """Refuses a cell folder that holds a run of another config than its cell's (an arm redefined since).

    Raises:
      SweepError: naming the cell, the first differing field and the fix.
    """
    for cell in cells:
        path = os.path.join(cell.workdir, CONFIG_JSON)
        try:
            with open(path) as f:
                saved = json.load(f)
        except (OSError, ValueError):
            continue  # No run yet, or one the run itself reports on.
        if not isinstance(saved, dict):
            continue
        try:
            difference = first_difference(saved, resolve_config(cell.config))
        except ConfigError:
            continue  # A config the cell's own run will refuse, in its log.
        if difference:
            raise SweepError(
                f"cell {cell.name}: {cell.workdir} holds a run of another config ({difference}); was the arm "
                "changed after it ran? Give the changed arm a new name, or delete that folder to rerun it."
            )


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


def _check(config: dict[str, Any], scratch_workdir: str, where: str) -> None:
    try:
        resolve_config({**config, "workdir": scratch_workdir})
    except ConfigError as error:
        raise SweepError(f"cell {where}: {error}") from None


def _check_envs(envs) -> None:
    import environments

    for env in envs:
        try:
            environments.make(env, seed=0).close()
        except ValueError as error:
            raise SweepError(f"sweep env {env!r}: {error}") from None


def saved_precision(workdir: str) -> str | None:
    """The precision of the run a cell's folder already holds (finished or not), or None.

    A cell keeps it whatever the sweep now asks: a rerun never mixes precisions inside a cell,
    and a finished cell is reused as it ran (tables say which precision each row ran in).
    """
    from agents.precision import PRECISIONS

    try:
        with open(os.path.join(workdir, CONFIG_JSON)) as f:
            saved = json.load(f).get("precision")
    except (OSError, ValueError, UnicodeDecodeError, AttributeError):
        return None
    return saved if saved in PRECISIONS else None


def precision_had_here(cell: Cell) -> bool:
    """Whether this machine has the cell's precision (bfloat16 needs bfloat16 matmuls)."""
    if cell.config.get("precision") != "bfloat16":
        return True
    import torch

    from agents import precision

    return precision.bfloat16_supported(torch.device(cell.config["device"]))


def identity(sweep) -> dict[str, Any]:
    """What makes a sweep the same sweep: its base, overrides but precision, and grouping (not its grid).

    Precision is each cell's own (`saved_precision`): a sweep may move its cells still to run
    to another precision and keep the finished ones.
    """
    values = sweep.to_dict() if hasattr(sweep, "to_dict") else dict(sweep)
    overrides = {k: v for k, v in (values.get("overrides") or {}).items() if k != "precision"}
    mine = {"base": values["base"], "overrides": overrides}
    if values.get("seeds_per_cell", 1) != 1:  # Another grouping lays its cells out elsewhere.
        mine["seeds_per_cell"] = values["seeds_per_cell"]
    return json.loads(json.dumps(mine))


def claim(directory: str, sweep) -> None:
    """Records the sweep in `directory`, or refuses a directory that holds another sweep's cells."""
    path = os.path.join(directory, SWEEP_FILE)
    mine = identity(sweep)
    if os.path.exists(path):
        try:
            with open(path) as f:
                theirs = json.load(f)
        except (OSError, ValueError, UnicodeDecodeError) as error:
            raise SweepError(
                f"{path} is unreadable ({type(error).__name__}); it records which sweep {directory} holds: "
                f"restore it, or rewrite it as {json.dumps(mine, sort_keys=True)} if the cells are this sweep's."
            ) from None
        if isinstance(theirs, dict) and isinstance(theirs.get("overrides"), dict):
            theirs = {**theirs, "overrides": {k: v for k, v in theirs["overrides"].items() if k != "precision"}}
        if theirs != mine:
            raise SweepError(
                f"{directory} holds another sweep's cells (its {SWEEP_FILE}: {theirs}); "
                "choose another --dir, or delete that one to start over."
            )
        return
    if os.path.isdir(directory) and os.listdir(directory):
        raise SweepError(f"{directory} is not empty and holds no {SWEEP_FILE}: choose another --dir.")
    os.makedirs(directory, exist_ok=True)
    with open(path + ".tmp", "w") as f:
        json.dump(mine, f, indent=2, sort_keys=True)
    os.replace(path + ".tmp", path)


def read_record(cell: Cell) -> dict[str, Any] | None:
    """The cell's `cell.json` if it is a record (a dict whose `steps` is an integer), else None."""
    try:
        with open(os.path.join(cell.workdir, CELL_FILE)) as f:
            record = json.load(f)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    steps = record.get("steps") if isinstance(record, dict) else None
    return record if isinstance(steps, int) and not isinstance(steps, bool) else None


def set_aside_bad_records(cells: list[Cell], warn) -> None:
    """Renames each `cell.json` that is not a record (cut, garbled, of another shape) aside, telling `warn`:
    the cell then reruns, resuming from its checkpoint, and writes its record anew."""
    for cell in cells:
        path = os.path.join(cell.workdir, CELL_FILE)
        if os.path.exists(path) and read_record(cell) is None:
            aside = f"{path}.unreadable-{int(time.time())}"
            os.replace(path, aside)
            warn(f"warning: {path} is not a cell record; moved to {aside}, and the cell resumes to rewrite it.")


def seed_workdirs(cell: Cell) -> list[str]:
    """Where each of the cell's seeds writes its metrics (the cell's workdir for one seed)."""
    if len(cell.seeds) == 1:
        return [cell.workdir]
    return [os.path.join(cell.workdir, SEED_DIR.format(s)) for s in cell.seeds]


def finished(cell: Cell) -> dict[str, Any] | None:
    """The cell's record if the cell ran to its `num_steps` and its files agree, else None.

    Agreeing: a record of at least `num_steps`, the cell's `config.json`, and each seed's
    `config.json` and `metrics/eval.csv` whose last row is at `num_steps` or later. A cell whose
    files were deleted or cut is not finished, so it reruns (from its checkpoint, if one is left).
    """
    from launch.loggers import read_rows

    record = read_record(cell)
    steps = cell.config["num_steps"]
    if record is None or record["steps"] < steps or not os.path.exists(os.path.join(cell.workdir, CONFIG_JSON)):
        return None
    for where in seed_workdirs(cell):
        eval_csv = os.path.join(where, "metrics", "eval.csv")
        if not os.path.exists(os.path.join(where, CONFIG_JSON)) or not os.path.exists(eval_csv):
            return None
        rows = read_rows(eval_csv)[1]
        if not rows or int(float(rows[-1]["step"])) < steps:
            return None
    return record
