"""`docs/learner.md`: its worked example is the shipped SAC update, step for step, so the page cannot drift."""

import os
import re

import torch

from agents.replay import Batch, ReplayBuffer
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner

PAGE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "learner.md")
K, B, OBS, ACT = 2, 32, 5, 3


def _example_class():
    with open(PAGE) as f:
        text = f.read()
    (code,) = re.findall(r"<!-- worked example[^>]*-->\n```python\n(.*?)```", text, re.S)
    namespace: dict = {}
    exec(compile(code, PAGE, "exec"), namespace)  # The project's own page: trusted code.
    return namespace["AnnotatedSAC"]


def _batch(step: int) -> Batch:
    g = torch.Generator().manual_seed(step)
    return Batch(
        torch.randn(K, B, OBS, generator=g),
        torch.rand(K, B, ACT, generator=g) * 2 - 1,
        torch.randn(K, B, generator=g),
        (torch.rand(K, B, generator=g) > 0.1).float(),  # Some terminal transitions.
        torch.randn(K, B, OBS, generator=g),
    )


def _learner(cls):
    config = SACConfig(hidden=(32, 32), batch_size=B)
    return cls(OBS, ACT, ReplayBuffer(B, OBS, ACT, seeds=(0, 1)), config, seeds=(0, 1))


def test_the_pages_worked_example_is_the_shipped_sac_update_bit_for_bit():
    real, example = _learner(SACLearner), _learner(_example_class())
    for step in range(5):  # Several updates: alpha, targets and Adam's moments all move.
        batch = _batch(step)
        want, got = real.update(batch), example.update(batch)
        assert want.keys() == got.keys()
        for name in want:
            assert torch.equal(want[name], got[name]), (step, name)
    state_real, state_example = real.state_dict(), example.state_dict()
    for net in ("policy", "critic", "target_critic"):
        for key, value in state_real[net].items():
            assert torch.equal(value, state_example[net][key]), (net, key)
    assert torch.equal(real.log_alpha, example.log_alpha)


def test_the_page_states_the_shapes_the_update_sees():
    """The shapes the page gives are the ones the networks produce."""
    learner = _learner(SACLearner)
    batch = _batch(0)
    pi = learner.policy(torch.cat([batch.obs, batch.next_obs], 1))
    assert pi.action.shape == (K, 1, 2 * B, ACT) and pi.log_prob.shape == (K, 1, 2 * B)
    assert pi.mean.shape == pi.log_std.shape == (K, 2 * B, ACT)
    here, there = pi.split(B)
    assert learner.target_critic(batch.next_obs.unsqueeze(1), there.action).shape == (K, 2, 1, B)
    assert learner.critic(batch.obs, batch.action).shape == (K, 2, B)
    assert learner.frozen_critic_q(batch.obs.unsqueeze(1), here.action).shape == (K, 1, B)
