"""What `launch/run.py --config=... --show` prints: every field of the run's resolved config, its value, and
where that value came from.

The origins, in the order they apply: `default` (`configs/base.py`, or the agent config class's
own default for an `agent.*` field left unset), `config file` (what the file's `get_config`
set beyond `configs/base.py`), `preset <name>` (a variant's fields), `flag` (`--config.<field>`).
"""

from __future__ import annotations

from typing import Any

from agents import registry
from configs import base
from launch.training.resolve import flatten, resolve_config


def describe(config, file_config, overrides: dict[str, Any]) -> str:
    """The table `--show` prints.

    Args:
      config: the run's config, flags applied.
      file_config: the same config file's `get_config(parameter)`, no flags applied.
      overrides: the `--config.<field>` flags given (dotted field to value).
    """
    resolved = flatten(resolve_config(config))
    given = flatten(file_config.to_dict())
    variant = file_config.variant or ""
    preset = base.presets().get(variant, {})
    plain = flatten(base.make("", "", variant or registry.DEFAULT).to_dict())  # No task, no name: the file's.
    agent_class = type(registry.resolve(dict(config.agent))).__name__
    derived = _derived(resolved)
    rows = []
    for key in sorted(resolved, key=lambda k: (k.startswith("agent."), k)):
        if key in overrides:
            origin = "flag"
        elif key in preset:
            origin = f"preset {variant}"
        elif key.startswith("agent.") and given.get(key) is None and key != "agent.name":
            origin = f"default ({agent_class})"
        elif key in given and key in plain and given[key] != plain[key]:
            origin = "config file"
        else:
            origin = "default"
        rows.append((key, _shown(resolved[key]) + derived.get(key, ""), origin))
    width = max(len(k) for k, _, _ in rows)
    values = max(len(v) for _, v, _ in rows)
    return "\n".join(f"{k:<{width}}  {v:<{values}}  {o}" for k, v, o in rows)


def _derived(resolved: dict[str, Any]) -> dict[str, str]:
    """What an unset field resolves to on this task, where that is not its own value: the target entropy a learned
    alpha is tuned toward (`-scale x |A|`), the episode length a `None` time limit leaves, the seeds a group trains."""
    out = {}
    try:
        import environments

        env = environments.make(resolved["env"], seed=0)
    except Exception:  # noqa: BLE001 - an unknown task is the run's own one-line error; here it only shows less.
        return out
    act = env.action_spec().shape[0]
    limit = env._own_limit() if hasattr(env, "_own_limit") else None
    env.close()
    if resolved.get("agent.target_entropy", 0) is None and "agent.target_entropy_scale" in resolved:
        scale = resolved["agent.target_entropy_scale"]
        out["agent.target_entropy"] = f" (resolves to {-scale * act:g}: -{scale:g} x |A| = {act} on {resolved['env']})"
    if resolved.get("time_limit", 0) is None and limit:
        out["time_limit"] = f" (the task's own: {limit} steps)"
    return out


def _shown(value: Any) -> str:
    return repr(tuple(value)) if isinstance(value, list) else repr(value)
