"""A training config resolved and checked: every default filled in, every value in range.

`resolve_config` turns the ml_collections config into the plain dict a run saves as
`config.json`, before any environment or agent is built; the agent sub-config is the
agent's own business (`agents.registry.resolve`). Nothing here names an agent.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import re
from collections.abc import Callable
from typing import Any

from agents import precision, registry
from agents.config import AgentConfig, AgentConfigError

# Fields a rerun in the same workdir may change; any other difference is another run.
RESUMABLE_CHANGES = (
    "num_steps",
    "progress",
    "threads",
    "compile",
    "device",
    "keep_checkpoints",
    "video_every",
    "video_size",
    "loggers",
)
# The positive integers of a run, and the non-negative ones.
_POSITIVE = ("num_steps", "eval_every", "eval_episodes", "checkpoint_every", "keep_checkpoints", "action_repeat")
_NON_NEGATIVE = ("start_steps", "video_every", "threads")


class ConfigError(ValueError):
    """A config that cannot be trained; the message names the field and the fix."""


def resolve_config(config, saved: dict[str, Any] | None = None) -> dict[str, Any]:
    """The config as a plain dict with every default resolved and every value checked.

    Args:
      config: the run's config (ml_collections or a dict).
      saved: the resolved config of the run this one resumes, if any: an agent field or the
        precision left unset (None) then keeps the value that run started with, not today's
        default, so a changed default never strands a run (a field set explicitly still has to match).

    Raises:
      ConfigError: naming the field and the fix.
    """
    cfg = config.to_dict() if hasattr(config, "to_dict") else dict(config)
    cfg["agent"] = dict(cfg["agent"])
    if saved is not None and isinstance(saved.get("agent"), dict):
        if saved["agent"].get("name") == cfg["agent"].get("name"):
            for key, value in cfg["agent"].items():
                if value is None and saved["agent"].get(key) is not None:
                    cfg["agent"][key] = saved["agent"][key]
    try:
        cfg["agent"] = registry.to_dict(registry.resolve(cfg["agent"]))
    except AgentConfigError as error:
        raise ConfigError(str(error)) from None
    for key in _POSITIVE:
        _check(_is_int(cfg[key]) and cfg[key] > 0, key, "a positive integer", cfg[key])
    for key in _NON_NEGATIVE:
        _check(_is_int(cfg[key]) and cfg[key] >= 0, key, "an integer >= 0", cfg[key])
    _check(_is_int(cfg["seed"]) and cfg["seed"] >= 0, "seed", "an integer >= 0", cfg["seed"])
    if "min_replay" in cfg["agent"] and cfg["agent"]["min_replay"] is None:
        cfg["agent"]["min_replay"] = cfg["start_steps"]  # The default: no update before the random phase ends.
    cfg["seeds"] = _resolve_seeds(cfg)
    from launch.loggers.run_loggers import check_names  # No torch: the loggers import theirs when built.

    problem = check_names(cfg.setdefault("loggers", ("csv", "tensorboard")))
    if problem:
        raise ConfigError(f"{problem} (--config.loggers=...).")
    cfg["loggers"] = list(cfg["loggers"])
    cfg["num_seeds"] = len(cfg["seeds"])
    limit = cfg["time_limit"]
    _check(limit is None or (_is_int(limit) and limit > 0), "time_limit", "None or a positive integer", limit)
    size = cfg["video_size"]
    ok = isinstance(size, (list, tuple)) and len(size) == 2 and all(_is_int(s) and s > 0 and s % 2 == 0 for s in size)
    _check(ok, "video_size", "(height, width), even positive integers (H.264)", size)
    cfg["video_size"] = list(size)
    device = str(cfg["device"])
    _check(re.fullmatch(r"cpu|cuda(:\d+)?", device) is not None, "device", "'cpu', 'cuda' or 'cuda:N'", device)
    if device.startswith("cuda"):
        _check_cuda(device)
    cfg["precision"] = _resolve_precision(cfg.get("precision"), device, saved)
    _check(isinstance(cfg["compile"], bool), "compile", "True or False", cfg["compile"])
    if not cfg["workdir"]:
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        seeds = cfg["seeds"]
        which = f"seed{seeds[0]}" if len(seeds) == 1 else f"seeds{seeds[0]}-{seeds[-1]}"
        label, agent = cfg["name"], cfg["agent"]["name"]
        if agent != registry.DEFAULT and not cfg.get("variant") and not label.endswith(f"-{agent}"):
            label = f"{label}-{agent}"  # `--config.agent.name=sac` on a config of SSPG's: the folder says sac.
        cfg["workdir"] = os.path.join("runs", f"{label}-{cfg['env'].replace(':', '_')}-{which}-{stamp}")
    check_workdir(cfg["workdir"])
    return cfg


def _check_cuda(device: str) -> None:
    """Refuses a CUDA device this torch or this machine does not have, in one line naming the fix."""
    import torch

    if torch.version.cuda is None:
        raise ConfigError(
            f"device={device!r} but this torch ({torch.__version__}) is a CPU build: install a CUDA build of torch "
            "(see docs/usage.md, 'On a GPU'), or use --config.device=cpu."
        )
    if not torch.cuda.is_available():
        raise ConfigError(f"device={device!r} but torch sees no CUDA device here; use --config.device=cpu.")
    index = int(device.partition(":")[2] or 0)
    if index >= torch.cuda.device_count():
        raise ConfigError(
            f"device={device!r} but this machine has {torch.cuda.device_count()} CUDA device(s), cuda:0 to "
            f"cuda:{torch.cuda.device_count() - 1}; use one of those."
        )


def _resolve_precision(requested: str | None, device: str, saved: dict[str, Any] | None) -> str:
    """What the run trains in: unset is the resumed run's own, else `precision.DEFAULT`; "auto" is
    decided here, on this machine, and saved as what it decided."""
    kept = None
    if requested is None:
        kept = saved.get("precision") if saved is not None else None
        requested = kept if kept in precision.PRECISIONS else precision.DEFAULT
    _check(requested in precision.CHOICES, "precision", f"one of {precision.CHOICES}", requested)
    if requested == "float32":
        return requested  # Without importing torch.
    import torch

    try:
        return precision.resolve(requested, torch.device(device))
    except precision.PrecisionError as error:
        if kept:  # Asking for float32 would be another run: the way on is another machine or workdir.
            raise ConfigError(
                "this run trained in bfloat16 and this machine has no bfloat16 matmuls: resume it on one that "
                "has them, or train a new run in float32 (another --config.workdir)."
            ) from None
        raise ConfigError(str(error)) from None


def _resolve_seeds(cfg: dict[str, Any]) -> list[int]:
    """The group's seeds: the `seeds` tuple, or `num_seeds` of them from `seed` on."""
    k, seeds = cfg["num_seeds"], cfg["seeds"]
    _check(_is_int(k) and k >= 1, "num_seeds", "an integer >= 1", k)
    if seeds is None:
        return [cfg["seed"] + i for i in range(k)]
    seeds = list(seeds)
    ok = seeds and all(_is_int(s) and s >= 0 for s in seeds) and len(set(seeds)) == len(seeds)
    _check(bool(ok), "seeds", "distinct integers >= 0, e.g. (0, 1, 2)", tuple(seeds))
    if k not in (1, len(seeds)):
        raise ConfigError(
            f"num_seeds={k} but seeds holds {len(seeds)} ({tuple(seeds)}): give one of them (--config.seeds=... alone)."
        )
    if cfg["seed"] not in (0, seeds[0]):
        raise ConfigError(f"seed={cfg['seed']} and seeds={tuple(seeds)} disagree: give one of them.")
    cfg["seed"] = seeds[0]
    return seeds


SEED_DIR = "seed{}"  # A group's seed s writes its metrics and config to <workdir>/seed<s>/.


def seed_workdirs(cfg: dict[str, Any]) -> list[str]:
    """Where each seed of a resolved config writes what a single run writes: the workdir itself for one seed."""
    if len(cfg["seeds"]) == 1:
        return [cfg["workdir"]]
    return [os.path.join(cfg["workdir"], SEED_DIR.format(s)) for s in cfg["seeds"]]


def seed_config(cfg: dict[str, Any], index: int) -> dict[str, Any]:
    """The config of seed `index` of a group as a single run of it reads (its own seed and workdir)."""
    if len(cfg["seeds"]) == 1:
        return cfg
    seed = cfg["seeds"][index]
    return {**cfg, "seed": seed, "seeds": [seed], "num_seeds": 1, "workdir": seed_workdirs(cfg)[index]}


def agent_config(cfg: dict[str, Any]) -> AgentConfig:
    """The typed agent config of a resolved config."""
    return registry.resolve(cfg["agent"])


def check_workdir(workdir: str) -> None:
    """Refuses a workdir that is a file or cannot be written, before anything is built."""
    if os.path.exists(workdir) and not os.path.isdir(workdir):
        raise ConfigError(f"workdir {workdir} is a file, not a folder: choose another --config.workdir.")
    parent = workdir
    while not os.path.exists(parent):
        parent = os.path.dirname(os.path.abspath(parent))
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(
            f"workdir {workdir} cannot be written ({parent} is read-only): choose another --config.workdir."
        )


CONFIG_JSON = "config.json"  # A run's resolved config, beside its metrics.


def read_config_json(workdir: str, warn: Callable[[str], None] | None = None) -> dict[str, Any] | None:
    """A run's saved config; None when there is none, or (with `warn` told) when it is unreadable."""
    path = os.path.join(workdir, CONFIG_JSON)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            saved = json.load(f)
        if isinstance(saved, dict):
            return saved
    except (OSError, ValueError, UnicodeDecodeError):
        pass
    if warn is not None:
        warn(f"warning: {path} is unreadable; it is rewritten (a checkpoint, if any, is still checked).")
    return None


def write_config_json(workdir: str, cfg: dict[str, Any]) -> None:
    """Writes a run's resolved config atomically."""
    path = os.path.join(workdir, CONFIG_JSON)
    with open(path + ".tmp", "w") as f:
        json.dump(cfg, f, indent=2, sort_keys=True)
        f.flush()
        os.fsync(f.fileno())
    os.replace(path + ".tmp", path)


def kept_from_saved(config, cfg: dict[str, Any]) -> list[str]:
    """The agent fields and precision where `cfg` (resolved with a saved run) keeps other than today's default."""
    values = config.to_dict() if hasattr(config, "to_dict") else dict(config)
    fresh = resolve_config({**values, "workdir": cfg["workdir"]})
    kept = [f"agent.{k}={v!r}" for k, v in sorted(cfg["agent"].items()) if fresh["agent"].get(k) != v]
    return kept + ([f"precision={cfg['precision']!r}"] if fresh["precision"] != cfg["precision"] else [])


# Resumable changes that change the floating-point rounding of the update (not its math).
INEXACT_CHANGES = ("threads", "compile", "device")


_BEFORE_RECORDED = {"compile": False}  # What a run saved before the field existed ran with.


def inexact_changes(saved: dict[str, Any], cfg: dict[str, Any]) -> list[str]:
    """`field=now (was then)` for each change of `INEXACT_CHANGES` from the saved run to `cfg`."""
    changes = []
    for key in INEXACT_CHANGES:
        was = saved.get(key, _BEFORE_RECORDED.get(key))
        if was is not None and was != cfg.get(key):
            changes.append(f"{key}={cfg.get(key)!r} (was {was!r})")
    return changes


def first_difference(saved: dict[str, Any], cfg: dict[str, Any]) -> str | None:
    """The first field (dotted) where two resolved configs differ beyond `RESUMABLE_CHANGES`, as
    `key: <saved> there, <cfg> now`; None when they are the same run."""
    saved, cfg = flatten(with_later_agent_fields(saved)), flatten(cfg)
    # What tells two runs apart most plainly first: another task or agent is named as such.
    first = ("env", "agent.name", "variant")
    for key in [*first, *sorted((set(saved) | set(cfg)) - set(first))]:
        if key in RESUMABLE_CHANGES or key == "workdir":
            continue
        if saved.get(key) != cfg.get(key):
            return f"{key}: {saved.get(key)!r} there, {cfg.get(key)!r} now"
    return None


def with_later_agent_fields(saved: dict[str, Any]) -> dict[str, Any]:
    """`saved` with the agent fields its agent gained after it was written, at their defaults.

    A saved agent config is complete when written, so a field it lacks was added since (e.g.
    `num_critics`), and the run trained with what that field's default does.
    """
    agent = saved.get("agent")
    if not isinstance(agent, dict):
        return saved
    try:
        defaults = registry.to_dict(registry.config_class(agent.get("name")).from_dict({}))
    except (AgentConfigError, TypeError, ValueError):
        return saved  # An agent this checkout does not know: compared as written.
    return {**saved, "agent": {**defaults, **agent}}


def check_same_run(saved: dict[str, Any], cfg: dict[str, Any], where: str) -> None:
    """Refuses to continue `saved`'s run with `cfg` if they differ beyond `RESUMABLE_CHANGES`."""
    difference = first_difference(saved, cfg)
    if difference:
        raise ConfigError(
            f"{where} holds another run's config ({difference}); "
            "choose another --config.workdir, or delete that one to start over."
        )


def flatten(cfg: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts as one dict of dotted keys: `{"agent": {"tau": 1}}` -> `{"agent.tau": 1}`."""
    out = {}
    for key, value in cfg.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check(condition: bool, field: str, requirement: str, value) -> None:
    if not condition:
        shown = value if not isinstance(value, float) or math.isfinite(value) else str(value)
        raise ConfigError(f"{field} must be {requirement}, got {shown!r} (--config.{field}=...).")


def warnings(cfg: dict[str, Any], fresh: bool) -> list[str]:
    """What a run should hear before it trains: all-random actions (a fresh run only), more threads than cores."""
    said = []
    if fresh and cfg["start_steps"] >= cfg["num_steps"]:
        said.append(
            f"warning: start_steps ({cfg['start_steps']}) >= num_steps ({cfg['num_steps']}): every action of "
            "this run is random and its policy never acts in training; for a short trial lower "
            "--config.start_steps, and --config.eval_episodes (README: a first run of a few minutes)."
        )
    cores = os.cpu_count() or 1
    if cfg["threads"] > cores:
        said.append(
            f"warning: threads={cfg['threads']} is more than this machine's {cores} CPU cores: the threads share "
            f"them and the run is many times slower; use --config.threads={cores} or fewer (0: one for each free core)."
        )
    return said
