"""A learner's whole update (forwards, backwards, Adam, targets) as one compiled graph.

The update is the learner's own `update(batch)`, unchanged: `torch.compile` traces it
whole (`fullgraph`), backward passes included (dynamo's `trace_autograd_ops`), and
inductor fuses the elementwise work around the matmuls into a few kernels, which on a
CPU is most of what an update of these small networks costs beyond its matmuls
(`benchmarks/update_speed.py`, `:graph` against the eager update, gives the ratio).

What the graph cannot do is call a `torch.Generator`, so each update's noise is drawn
before it runs, from the same generators in the same order as the eager update draws it
(`agents.noise.SeedNoise`), and served to it inside. Which draws an update makes is read
once per process and per branch (`learner.noise_key()`: by default the learner's flags, the
bools `schedule()` sets, such as TD3's `actor_turn`) from one eager update on a snapshot of
the learner, then the snapshot is restored: the run's state is untouched, so a resumed run
computes what an uninterrupted one does. The tape checks itself: an update whose draws differ
from what its branch recorded (noise that varies in a way `noise_key()` does not say) gets its
missing draws from the generators, and from then on the update runs eagerly, drawing as an
eager run does, after one line saying why. The graph is specialised on the Python values the update reads:
an update that branches on its step count branches on a flag that `schedule()` sets
before it (TD3's `actor_turn`), which compiles one graph per branch; on the count itself
it would compile one per step until the compiler gave up (then it runs eagerly).

Where compiling fails (no C++ compiler, an update dynamo cannot trace), the update runs
eagerly with the noise already drawn, after one line saying why.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

import torch

if TYPE_CHECKING:
    from agents.learning import OffPolicyLearner
    from agents.replay import Batch


class CompiledUpdate:
    """`learner.update(batch)` through `torch.compile`, with the learner's noise fed in."""

    def __init__(self, learner: OffPolicyLearner):
        self.learner = learner
        self._draws: dict[Any, list[tuple[tuple[int, ...], torch.dtype]]] = {}  # Per branch (`noise_key()`).
        self.varies: str | None = None  # Why the draws cannot be taped, once seen: then the update runs eagerly.
        self.options: dict[str, Any] | None = None  # inductor's options, before the first call (a benchmark's lever).
        self._compiled = None
        self.failed: str | None = None  # Why compiling failed, once it has.

    def __call__(self, batch: Batch) -> dict[str, torch.Tensor]:
        learner = self.learner
        if self.varies is not None:
            return learner.update(batch)  # Eager, drawing from the generators as an eager run does.
        key = learner.noise_key()
        if key not in self._draws:
            self._draws[key] = self._read_draws(batch)
        tape = learner.noise.draw(self._draws[key], learner.device)
        learner.noise.mismatch = None
        if self._compiled is None:
            self._compiled = torch.compile(_own_code(self._replayed), fullgraph=True, options=self.options)
        try:
            if self.failed is not None:
                return self._replayed(batch, tape)
            with torch._dynamo.config.patch(trace_autograd_ops=True):
                return self._compiled(batch, tape)
        except Exception as error:  # noqa: BLE001 (any compiler failure: the eager update is the same math)
            if not _is_compile_failure(error):
                raise
            self.failed = f"{type(error).__name__}: {str(error).strip().splitlines()[0]}"
            print(
                f"warning: the compiled update failed ({self.failed}); training on with the eager update "
                "(--config.compile=False skips compiling).",
                file=sys.stderr,
                flush=True,
            )
            return self._replayed(batch, tape)
        finally:
            learner.noise.stop_replaying()
            if learner.noise.mismatch is not None and self.varies is None:
                self.varies = learner.noise.mismatch
                print(
                    f"warning: the update's random draws differ from update to update in a way its noise_key() does "
                    f"not say ({self.varies}); training on with the eager update (a branch the update takes should "
                    "be a flag schedule() sets: WORKSPACE.md, 'Adding an agent').",
                    file=sys.stderr,
                    flush=True,
                )

    def _replayed(self, batch: Batch, tape: list[torch.Tensor]) -> dict[str, torch.Tensor]:
        """What the graph is traced from (and the eager fallback): the update, its noise served from `tape`."""
        self.learner.noise.replaying(tape)
        return self.learner.update(batch)

    def _read_draws(self, batch: Batch) -> list[tuple[tuple[int, ...], torch.dtype]]:
        """The shapes of one update's draws, from an eager update whose effects are then undone."""
        learner = self.learner
        snapshot = clone_state(learner.state_dict())
        learner.noise.record()
        try:
            learner.update(batch)
        finally:
            draws = learner.noise.recorded()
            learner.load_state_dict(snapshot)
        return draws


def _own_code(method):
    """`method` with a code object of its own: the compiler keeps its graphs per code object and gives up
    after a few, so every learner in a process (a test suite, a benchmark's contenders) gets its own."""
    function = method.__func__
    code = function.__code__.replace(co_name=f"{function.__name__}_{id(method.__self__):x}")
    return types.MethodType(types.FunctionType(code, function.__globals__, code.co_name), method.__self__)


def clone_state(tree: Any) -> Any:
    """A copy of a state dict's tensors (a module's `state_dict` shares its parameters' storage)."""
    if isinstance(tree, torch.Tensor):
        return tree.detach().clone()
    if isinstance(tree, dict):
        return {key: clone_state(value) for key, value in tree.items()}
    if isinstance(tree, list | tuple):
        return type(tree)(clone_state(value) for value in tree)
    return tree


def _is_compile_failure(error: Exception) -> bool:
    """Whether `error` came from tracing or compiling (not from the update's own math)."""
    from torch._dynamo import exc

    return isinstance(error, exc.TorchDynamoException | exc.Unsupported) or type(error).__module__.startswith(
        ("torch._dynamo", "torch._inductor")
    )
