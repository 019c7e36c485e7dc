"""What every agent config is: a frozen dataclass that is the one home of its fields.

An agent's config class (e.g. `agents/sspg/config.py:SSPGConfig`) defines each field
once, with its default and a docstring line; `from_dict` builds it from the
`agent` sub-config and checks every value, so a bad one is refused with its
field's name before anything is built. This module imports no torch, so a config
file parses without it.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, ClassVar


class AgentConfigError(ValueError):
    """An agent config value that cannot be trained; the message names the field and the fix."""


@dataclasses.dataclass(frozen=True)
class AgentConfig:
    """The base of every agent config.

    Subclasses add fields (with defaults) and extend `validate`; `LEARNER` names the
    learner class as `module:Class`, imported only when an agent is built. `PRESETS`
    names settings of the agent's own fields (its authors' published ones, where the
    defaults depart from them): each is a config variant, `configs/walker.py:<name>`,
    whose name no other agent or preset has.
    """

    LEARNER: ClassVar[str] = ""
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {}

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = _coerce(field.name, getattr(self, field.name), _field_types(type(self))[field.name])
            object.__setattr__(self, field.name, value)
        self.validate()

    def validate(self) -> None:
        """Raises `AgentConfigError` for a value out of range; subclasses extend it."""

    @classmethod
    def field_types(cls) -> dict[str, type]:
        """Each field's plain type (`float | None` is `float`), for config files and flags."""
        return {name: _plain_type(hint) for name, hint in _field_types(cls).items()}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> AgentConfig:
        """The config from `values`; None takes the field's default, an unknown field is refused."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise AgentConfigError(
                f"agent.{unknown[0]} is not a field of this agent; its fields are {', '.join(sorted(known))}."
            )
        return cls(**{k: v for k, v in values.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        """Plain values (tuples as lists), as saved in `config.json`."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}


# --- Checks the configs share -----------------------------------------------------------


def check(condition: bool, field: str, requirement: str, value: Any) -> None:
    """Raises `AgentConfigError` naming `agent.<field>` when `condition` fails."""
    if not condition:
        raise AgentConfigError(f"agent.{field} must be {requirement}, got {value!r} (--config.agent.{field}=...).")


def finite(value: float) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


INITS = ("xavier", "torch")  # The networks' initialisations (OffPolicyConfig.init, networks.EnsembleMLP).


def check_choice(field: str, value: str, choices: tuple[str, ...]) -> None:
    check(value in choices, field, f"one of {', '.join(repr(c) for c in choices)}", value)


# --- Types -------------------------------------------------------------------------------


def _field_types(cls) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _plain_type(hint) -> type:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return _plain_type(next(a for a in typing.get_args(hint) if a is not type(None)))
    return origin or hint


def _coerce(name: str, value: Any, hint) -> Any:
    optional = type(None) in typing.get_args(hint)
    if value is None and optional:
        return None
    kind = _plain_type(hint)
    if kind is tuple:
        ok = isinstance(value, (list, tuple)) and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
        check(ok and len(value) > 0, name, "a non-empty tuple of integers, e.g. (256, 256)", value)
        return tuple(value)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is int and isinstance(value, float) and value.is_integer():
        return int(value)
    ok = isinstance(value, kind) and not (kind in (int, float) and isinstance(value, bool))
    check(ok, name, f"of type {kind.__name__}", value)
    return value


@dataclasses.dataclass(frozen=True)
class OffPolicyConfig(AgentConfig):
    """The fields every off-policy actor-critic has (SSPG, SAC, TD3); defaults follow the authors' code.

    Attributes:
      hidden: hidden layer sizes of the policy and of each critic.
      actor_lr, critic_lr: Adam learning rates of the policy and the critics.
      batch_size: transitions per update.
      gamma: the discount factor.
      tau: Polyak rate of the targets, `target <- tau * online + (1 - tau) * target`.
      n_step: transitions span this many steps (the adder's n-step return).
      num_critics: J, the Q-functions of the critic ensemble (`make_critic`); 2, the twin critics
        of TD3, SAC and SSPG, whose targets and actors take their minimum.
      replay_size: replay capacity in observation slots.
      min_replay: learning starts once replay holds max(batch_size, min_replay) transitions. None (the
        default): the run's `start_steps`, so no update comes before the uniform-random phase ends, as in
        SB3 (`learning_starts`), CleanRL, jaxrl and pytorch_sac. The paper's Algorithm 1 updates from the
        first batch on (257, the `:paper` and `:official` presets); with it our SAC's 100k means were about
        half the no-warm-up arm's (Hopper-v5 556 against 1202, Walker2d-v5 357 against 627, 5 seeds each;
        `docs/results/sac_parity.md`, `sac-no-warmup-updates`). The field's-protocol study re-ran `sac` with
        this default on seeds 5-9 (`docs/results/gym100k_field.md`): 801 and 427, +245 [-68, +558] and
        +70 [-62, +202] over the old protocol's means (95% Welch; two studies described, not a verdict).
      updates_per_step: learner steps per environment step (fractions accumulate).
      init: the networks' initialisation: "xavier" (Xavier-uniform weights and zero biases, the
        authors' code) or "torch" (`nn.Linear`'s default, U(+-1/sqrt(fan_in)) weights and biases,
        as SB3 and CleanRL).
    """

    hidden: tuple[int, ...] = (256, 256)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    batch_size: int = 256
    gamma: float = 0.99
    tau: float = 0.005
    n_step: int = 1
    num_critics: int = 2
    replay_size: int = 1_000_000
    min_replay: int | None = None
    updates_per_step: float = 1.0
    init: str = "xavier"

    INITS: ClassVar[tuple[str, ...]] = INITS

    def validate(self) -> None:
        super().validate()
        check(all(h > 0 for h in self.hidden), "hidden", "positive layer sizes, e.g. (256, 256)", self.hidden)
        for name in ("actor_lr", "critic_lr"):
            value = getattr(self, name)
            check(finite(value) and value > 0, name, "a finite number > 0", value)
        check(finite(self.gamma) and 0 <= self.gamma <= 1, "gamma", "in [0, 1]", self.gamma)
        check(finite(self.tau) and 0 < self.tau <= 1, "tau", "in (0, 1]", self.tau)
        check(self.batch_size >= 1, "batch_size", ">= 1", self.batch_size)
        check(self.replay_size >= 2, "replay_size", ">= 2", self.replay_size)
        if self.batch_size > self.replay_size:
            raise AgentConfigError(
                f"agent.batch_size ({self.batch_size}) is larger than the replay capacity agent.replay_size "
                f"({self.replay_size}): lower the first or raise the second."
            )
        check(self.n_step >= 1, "n_step", ">= 1", self.n_step)
        check(self.num_critics >= 1, "num_critics", ">= 1", self.num_critics)
        check(self.min_replay is None or self.min_replay >= 0, "min_replay", "None or >= 0", self.min_replay)
        ups = self.updates_per_step
        check(
            finite(ups) and ups > 0,
            "updates_per_step",
            "a finite number > 0 (e.g. 1, or 0.5 for every other step)",
            ups,
        )
        check_choice("init", self.init, self.INITS)


@dataclasses.dataclass(frozen=True)
class MaxEntropyConfig(OffPolicyConfig):
    """What a maximum-entropy agent adds (SSPG, SAC): a tanh-Gaussian policy and a temperature.

    Attributes:
      alpha: the temperature (the initial one when tuned).
      alpha_lr: Adam learning rate of log alpha.
      tune_alpha: learn alpha toward `target_entropy`.
      target_entropy: the entropy alpha is tuned toward; None: `-target_entropy_scale * |A|`.
      target_entropy_scale: the target relative to the action size when `target_entropy` is None:
        1 gives -|A| (Haarnoja et al.), 0.5 gives -|A|/2 (jaxrl); one sweep arm across tasks of any |A|.
      log_std_bound: "clamp", log-std cut to [-20, 2] (the authors' code; its gradient is zero
        outside), or "tanh", squashed smoothly into [-5, 2] (pytorch_sac's bounds; SpinningUp's form).
    """

    alpha: float = 0.2
    alpha_lr: float = 3e-4
    tune_alpha: bool = False
    target_entropy: float | None = None
    target_entropy_scale: float = 1.0
    log_std_bound: str = "clamp"

    LOG_STD_BOUNDS: ClassVar[tuple[str, ...]] = ("clamp", "tanh")

    def validate(self) -> None:
        super().validate()
        check(finite(self.alpha_lr) and self.alpha_lr > 0, "alpha_lr", "a finite number > 0", self.alpha_lr)
        check(finite(self.alpha) and self.alpha >= 0, "alpha", "a finite number >= 0", self.alpha)
        check(self.alpha > 0 or not self.tune_alpha, "alpha", "> 0 when tune_alpha (it is learned in log space)", 0)
        te = self.target_entropy
        check(te is None or finite(te), "target_entropy", "a finite number or None (-|A|)", te)
        scale = self.target_entropy_scale
        check(finite(scale), "target_entropy_scale", "a finite number (0.5 for -|A|/2)", scale)
        if te is not None and scale != 1.0:
            raise AgentConfigError(
                f"agent.target_entropy ({te}) and agent.target_entropy_scale ({scale}) both set the target: "
                "keep one (target_entropy_scale sets it relative to |A|)."
            )
        check_choice("log_std_bound", self.log_std_bound, self.LOG_STD_BOUNDS)


ActorCriticConfig = MaxEntropyConfig  # Its name before TD3: what SSPG and SAC share.
