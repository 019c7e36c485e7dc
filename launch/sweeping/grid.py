"""A sweep file expanded into cells, each cell's config checked: the grid, its arms and its excludes.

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
label tables and plots give them. A sweep folder's records are `records.py`'s; the checks
made before any cell runs, `checks.py`'s.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import tempfile
from typing import Any

from agents import registry
from agents.config import AgentConfigError
from configs import base
from launch.sweeping.records import saved_precision
from launch.sweeping.sweep_file import SweepError, load_python_file
from launch.training.resolve import ConfigError, flatten, resolve_config

FIELDS = ("base", "envs", "agents", "seeds", "overrides", "seeds_per_cell", "arms", "exclude")

REQUIRED = ("base", "envs", "seeds")

ARM_FIELDS = ("config", "overrides")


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
