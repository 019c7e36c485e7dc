"""Every agent's update and policy run on a device that is not the host's, without a GPU.

A learner on a GPU must create every tensor on its device: one made on the host (a
`torch.zeros(reward.shape)` in a critic target) is a crash on a GPU and invisible on a
CPU, where both are the same device. Here the learner's device is PyTorch's `meta`
device, which has a kernel for every op but no data: a tensor of the host meeting one of
the learner's is the same "not on the expected device" error a GPU gives, and the whole
step (sampling to the device, forward, backward, Adam's fused step, the Polyak update)
runs as it would there, on every agent and reading.

Why `meta` and not `FakeTensorMode` with `device="cuda"`: on this CPU build of torch,
fake CUDA tensors cannot be indexed or moved (`PyTorch is not linked with support for
cuda devices`), and a Python-registered accelerator cannot carry `Module.to` or
`deepcopy` of fake parameters. What `meta` cannot carry: a generator on the device (the
fake's noise generators stay on the host, where `meta` draws nothing), values (so no
`.item()` and no result is checked here), and the compiled update (inductor has no `meta`
backend; it traces the eager update's ops, which are checked here).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from agents import noise, registry
from agents.replay import ReplayBuffer
from agents.sac.learner import SACLearner
from configs.base import OFFICIAL, PAPER

DEVICE = torch.device("meta")
OBS, ACT, SEEDS = 5, 2, (0, 1)


def _agent(fields: dict) -> dict:
    return {"hidden": (16, 16), "batch_size": 8, **fields}


def _preset(preset: dict) -> dict:
    return {k.removeprefix("agent."): v for k, v in preset.items() if k.startswith("agent.")}


AGENTS = {
    "sspg": {"name": "sspg"},
    "sspg:official": _preset(OFFICIAL),
    "sspg:paper": _preset(PAPER),
    "sspg likelihood_ratio": {"name": "sspg", "actor_gradient": "likelihood_ratio", "num_action_samples": 4},
    "sspg gaussian, masked": {"name": "sspg", "entropy_estimator": "gaussian", "mask_entropy_at_termination": True},
    "sspg n_step=3": {"name": "sspg", "n_step": 3},
    "sac": {"name": "sac"},
    "sac fixed alpha": {"name": "sac", "tune_alpha": False, "alpha": 0.2},
    "td3": {"name": "td3"},
    "td3-fujimoto": {"name": "td3", "exploration_noise": 0.1},
}


@pytest.fixture(autouse=True)
def _host_generators(monkeypatch):
    """The one thing `meta` lacks: generators. The learner's stay on the host (their draws are never read)."""
    derive = noise.derive_generators
    monkeypatch.setattr(noise, "derive_generators", lambda generators, device: derive(generators, torch.device("cpu")))


def _replay() -> ReplayBuffer:
    """A group's replay on the device, each lane holding 20 transitions, the last one terminal."""
    replay = ReplayBuffer(64, OBS, ACT, seeds=SEEDS, device=DEVICE)
    rng = np.random.default_rng(0)
    for lane in range(len(SEEDS)):
        slot = replay.add_observation(rng.normal(size=OBS).astype(np.float32), lane)
        for t in range(20):
            nxt = replay.add_observation(rng.normal(size=OBS).astype(np.float32), lane)
            replay.add_transition(slot, rng.uniform(-1, 1, ACT), 1.0, 0.0 if t == 19 else 0.99, nxt, lane)
            slot = nxt
    return replay


def _learner(fields: dict, learner_class=None):
    config = registry.resolve(_agent(fields))
    learner_class = learner_class or registry.learner_class(config)
    return learner_class(OBS, ACT, _replay(), config, device=DEVICE, seeds=SEEDS)


def _devices(values) -> set[str]:
    return {str(v.device) for v in values if isinstance(v, torch.Tensor)}


@pytest.mark.parametrize("fields", AGENTS.values(), ids=AGENTS.keys())
def test_every_update_and_act_stay_on_the_learners_device(fields):
    learner = _learner(fields)
    for _ in range(3):  # TD3's delayed actor step runs on the second.
        metrics = learner.step()
    assert _devices(metrics.values()) == {"meta"}, metrics
    assert _devices(learner.tensors()) == {"meta"}
    optimizers = [v for k, v in learner._state.items() if k.endswith("optimizer")]
    assert _devices(s for opt in optimizers for state in opt.state.values() for s in state.values()) == {"meta"}
    for deterministic in (True, False):
        action = learner.policy.act(torch.zeros(len(SEEDS), OBS, device=DEVICE), deterministic)
        assert action.device == DEVICE and action.shape == (len(SEEDS), ACT)


class _HostTensorInTarget(SACLearner):
    """SAC with one planted mistake: a critic target built on the host."""

    def update(self, batch):
        batch = batch._replace(reward=batch.reward + torch.zeros(batch.reward.shape))
        return super().update(batch)


def test_a_tensor_made_on_the_host_inside_an_update_is_caught():
    learner = _learner({"name": "sac"}, _HostTensorInTarget)
    with pytest.raises(RuntimeError, match="device"):
        learner.step()
