"""The compiled update (`agents/compiled.py`) is the eager update: same noise, same math, same resumes."""

from __future__ import annotations

import pytest
import torch

from agents.compiled import clone_state
from agents.replay import Batch, ReplayBuffer
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner
from agents.sspg.config import SSPGConfig
from agents.sspg.learner import SSPGLearner
from agents.td3.config import TD3Config
from agents.td3.learner import TD3Learner

OBS, ACT, B, K = 5, 2, 64, 2
LEARNERS = {
    "sspg": (SSPGLearner, SSPGConfig, {}),
    "sspg-n3-masked": (SSPGLearner, SSPGConfig, {"num_action_samples": 3, "mask_entropy_at_termination": True}),
    "sspg-authors": (SSPGLearner, SSPGConfig, {"actor_gradient": "authors_code", "entropy_estimator": "gaussian"}),
    "sspg-likelihood-ratio": (SSPGLearner, SSPGConfig, {"actor_gradient": "likelihood_ratio", "num_action_samples": 2}),
    "sac": (SACLearner, SACConfig, {}),
    "td3": (TD3Learner, TD3Config, {}),
}


def _learner(name: str, compile: bool, seeds=(0, 1)):
    cls, config_cls, kwargs = LEARNERS[name]
    config = config_cls(hidden=(64, 64), batch_size=B, **kwargs)
    replay = ReplayBuffer(B, OBS, ACT, seeds=seeds)
    return cls(OBS, ACT, replay, config, seeds=tuple(seeds), compile=compile)


def _batch(step: int) -> Batch:
    g = torch.Generator().manual_seed(step)
    discount = (torch.rand(K, B, generator=g) > 0.1).float()  # Some terminal transitions.
    return Batch(
        torch.randn(K, B, OBS, generator=g),
        torch.rand(K, B, ACT, generator=g) * 2 - 1,
        torch.randn(K, B, generator=g),
        discount,
        torch.randn(K, B, OBS, generator=g),
    )


def _update(learner, batch: Batch) -> dict[str, torch.Tensor]:
    """One `step` on a given batch (what `step` does after sampling the replay)."""
    learner.schedule()
    metrics = learner.update(batch) if learner.compiled is None else learner.compiled(batch)
    learner.num_updates += 1
    return metrics


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("name", list(LEARNERS))
def test_the_compiled_update_tracks_the_eager_one_over_300_updates(name):
    """Same batches, same noise: the compiled update learns what the eager one learns.

    Stated tolerances: the first update agrees to float32 rounding (1e-5 relative: the
    snapshot the noise was read on was restored, else it would be two updates); the
    generators' states agree exactly after every update (the same draws, in the same
    order); over 300 updates each loss's trajectory stays within 1% of the eager one's
    (relative L2) and each weight matrix within 5% of its movement. Fused kernels round
    differently, and that grows with training (measured: at most 0.3% and 2% here); a
    wrong draw, a stale weight or a lost gradient moves them by all of it.
    """
    eager, compiled = _learner(name, False), _learner(name, True)
    start = [t.detach().clone() for t in eager.tensors()]
    trace = {"eager": [], "compiled": []}
    for step in range(300):
        batch = _batch(step)
        for learner, key in ((eager, "eager"), (compiled, "compiled")):
            metrics = _update(learner, batch)
            trace[key].append(torch.stack([metrics[k] for k in ("critic_loss", "actor_loss")]))
        if step == 0:
            torch.testing.assert_close(trace["compiled"][0], trace["eager"][0], rtol=1e-5, atol=1e-6)
            for a, b in zip(eager.tensors(), compiled.tensors()):
                torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-6)
        for g_eager, g_compiled in zip(eager.noise, compiled.noise):
            assert torch.equal(g_eager.get_state(), g_compiled.get_state()), step
    assert compiled.compiled.failed is None
    ref, fast = torch.stack(trace["eager"]), torch.stack(trace["compiled"])  # [steps, losses, K]
    drift = (fast - ref).norm(dim=0) / ref.norm(dim=0)
    assert drift.max() < 0.01, drift
    for w0, w_eager, w_compiled in zip(start, eager.tensors(), compiled.tensors()):
        if w0.dim() == 3 and w0.shape[1] > 1:  # Weight matrices.
            moved = (w_eager - w0).norm()
            assert (w_compiled - w_eager).norm() < 0.05 * moved, ((w_compiled - w_eager).norm() / moved).item()


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("name", ["sspg", "td3"])
def test_a_compiled_learner_resumed_from_its_state_continues_exactly(name):
    """A learner restored from another's `state_dict` mid-training takes the same updates, bit for bit.

    The restored one reads its noise on a snapshot at its first update, as a resumed run
    does; TD3's delayed actor update follows `num_updates` across the resume.
    """
    first = _learner(name, True)
    for step in range(5):
        _update(first, _batch(step))
    resumed = _learner(name, True)
    resumed.load_state_dict(clone_state(first.state_dict()))  # As from a checkpoint: nothing shared.
    for step in range(5, 10):
        a, b = _update(first, _batch(step)), _update(resumed, _batch(step))
        for key in a:
            assert torch.equal(a[key], b[key]), (step, key)
    for x, y in zip(first.tensors(), resumed.tensors()):
        assert torch.equal(x, y)


class _Untraceable(SACLearner):
    """A learner whose update the compiler refuses (it calls a generator itself)."""

    def update(self, batch):
        torch.randn(1, generator=torch.Generator().manual_seed(0))
        return super().update(batch)


def test_an_update_that_cannot_be_compiled_trains_on_eagerly_with_one_warning(capsys):
    config = SACConfig(hidden=(16, 16), batch_size=B)
    eager, fallback = (
        _Untraceable(OBS, ACT, ReplayBuffer(B, OBS, ACT, seeds=(0, 1)), config, seeds=(0, 1), compile=c)
        for c in (False, True)
    )
    for step in range(3):
        a, b = _update(eager, _batch(step)), _update(fallback, _batch(step))
        for key in a:
            assert torch.equal(a[key], b[key]), (step, key)
    err = capsys.readouterr().err
    assert err.count("warning: the compiled update failed") == 1, err
    assert "--config.compile=False" in err and "Traceback" not in err


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_every_learner_of_a_process_gets_its_own_compiled_graph():
    """More learners than the compiler keeps graphs for one function (8): none falls back to eager."""
    learners = [_learner("sac", True, seeds=(s, s + 1)) for s in range(9)]
    for learner in learners:
        _update(learner, _batch(0))
    assert [learner.compiled.failed for learner in learners] == [None] * 9


def test_a_tape_never_pops_past_its_end_and_says_how_the_draws_differed():
    """An update that draws more (or other shapes, or fewer) than its tape holds gets the rest from the generators
    and the mismatch is noted, which turns its compiled update eager with one line (`agents/compiled.py`)."""
    from agents.noise import SeedNoise

    like = torch.zeros(2)
    noise = SeedNoise([torch.Generator().manual_seed(s) for s in (0, 1)])
    tape = noise.draw([((2, 3), torch.float32)], torch.device("cpu"))
    noise.replaying(tape)
    assert torch.equal(noise.normal((2, 3), like), tape[0])
    extra = noise.normal((2, 3), like)  # Past the tape's end: drawn, not popped from an empty list.
    assert extra.shape == (2, 3) and noise.mismatch == "a draw of shape (2, 3) where the tape had none left"
    noise.stop_replaying()
    noise.mismatch = None
    noise.replaying(noise.draw([((2, 3), torch.float32), ((2, 1), torch.float32)], torch.device("cpu")))
    noise.normal((2, 3), like)
    noise.stop_replaying()
    assert noise.mismatch == "1 draw(s) of the tape left unused"
