"""Reference sets: published or measured figures that results are held against, and the scores tables normalise by.

A reference file is JSON:

    {
      "normalise": {"gym:Hopper-v5": 1103.0, ...},
      "published": [
        {"agent": "sac", "source": "SimbaV2 (Lee et al. 2025), Table 11, SAC on Gym v4",
         "step": 100000, "scores": {"gym:Hopper-v5": [1103.0, 120.0]}, "spread": "std",
         "kind": "published", "seeds": 10}
      ],
      "published_training": [ ...the same, for returns of the last training episode; step may be null... ]
    }

- `normalise`: per task, the score the aggregate divides returns by (positive).
- `published`: evaluation-return figure sets, held against `metrics/eval.csv`; `step` is the exact step
  the figures are read at (required), `scores[env]` a mean or `[mean, spread]`, `spread` what the +- is
  (default "std"), `kind` "published" (a paper's or repository's numbers, the default) or "measured" (a
  run someone made on this protocol), `seeds` the runs each figure is the mean of (1: a single run,
  placed among our seeds rather than held against our mean).
- `published_training`: the same for the last training episode's return (train.csv), as some papers report.
- `about` (optional): where the numbers come from and the step each set is read at, for a reader; not read.

Every key is optional; a bad file is one line naming it (`load_reference`).
"""

from __future__ import annotations

import dataclasses
import json
import math

from eval.plot import RunError

KINDS = ("published", "measured")  # What a reference figure set is; its rows and marks say which.


@dataclasses.dataclass(frozen=True)
class Published:
    """A published figure set: `scores[env] = (mean, spread or None)` at `step`, from `source`."""

    agent: str
    source: str
    step: int | None  # None: the source does not state it (only training returns may lack it).
    scores: dict[str, tuple[float, float | None]]
    spread: str = "std"  # What the ± is, as the source reports it.
    kind: str = "published"  # Or "measured": a run someone made with this protocol, not a paper's or repository's.
    seeds: int | None = None  # The runs each figure is the mean of, where the source says; 1 is a run, not a mean.


@dataclasses.dataclass(frozen=True)
class Reference:
    """What results are held against: per-task scores to normalise by, and published figures."""

    normalise: dict[str, float]
    published: tuple[Published, ...]  # Evaluation returns, held against eval.csv.
    training: tuple[Published, ...] = ()  # Returns of the last training episode (train.csv), as some papers report.


def load_reference(path: str) -> Reference:
    """Reads a reference file: `{"normalise": {env: score}, "published": [{agent, source, step, scores}],
    "published_training": [...]}`, the last key's figures being returns of the last training episode
    (their `step` may be null where the source does not state it). A set may say `kind` (`KINDS`) and
    `seeds`, the runs each of its figures is the mean of (1: a single run, held against our seeds, not our mean).

    Each score is a mean or `[mean, spread]`; every key is optional. Raises RunError, in one line.
    """

    def number(value, where: str) -> float:
        # json reads NaN and Infinity as floats, and float() would take "700": a figure must be a finite number.
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise RunError(f"--reference {path}: {where} is {value!r}, not a finite number.")
        return float(value)

    def seeds(p) -> int | None:
        value = p.get("seeds")
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise RunError(f"--reference {path}: {p['agent']!r} has seeds {value!r}; it must be a whole number >= 1.")
        return value

    def kind(p) -> str:
        value = p.get("kind", "published")
        if value not in KINDS:
            raise RunError(f"--reference {path}: {p['agent']!r} has kind {value!r}; it must be one of {KINDS}.")
        return value

    try:
        with open(path) as f:
            raw = json.load(f)
        if not isinstance(raw, dict) or not {"normalise", "published", "published_training"} & set(raw):
            raise KeyError("none of normalise, published, published_training")

        def figures(p, step_optional: bool = False) -> Published:
            step = p.get("step") if step_optional else p["step"]
            return Published(
                agent=str(p["agent"]),
                source=str(p["source"]),
                step=None if step is None else int(number(step, f"the step of {p['agent']!r}")),
                scores={
                    env: (number(v[0], f"{p['agent']!r} on {env}"), number(v[1], f"{p['agent']!r}'s spread on {env}"))
                    if isinstance(v, list)
                    else (number(v, f"{p['agent']!r} on {env}"), None)
                    for env, v in p["scores"].items()
                },
                spread=str(p.get("spread", "std")),
                kind=kind(p),
                seeds=seeds(p),
            )

        published = tuple(figures(p) for p in raw.get("published", []))
        training = tuple(figures(p, step_optional=True) for p in raw.get("published_training", []))
        normalise = {env: number(v, f"the normalising score of {env}") for env, v in raw.get("normalise", {}).items()}
    except OSError as error:
        raise RunError(f"--reference {path}: {error.strerror}.") from None
    except RunError:
        raise
    except (ValueError, KeyError, TypeError, AttributeError, IndexError) as error:
        raise RunError(
            f"--reference {path} is not a reference file ({type(error).__name__}: {error}); expected "
            '{"normalise": {env: score}, "published": [{"agent", "source", "step", "scores": {env: mean}}]}.'
        ) from None
    if any(v <= 0 for v in normalise.values()):
        raise RunError(f"--reference {path}: every normalising score must be positive.")
    return Reference(normalise, published, training)
