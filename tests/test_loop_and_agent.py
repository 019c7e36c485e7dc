"""The loop's counting, the agent's warm-up and learning schedule, and a real smoke run."""

import numpy as np
import pytest
import torch

import agents
import environments
from agents.actors import FeedForwardActor
from agents.adders import NStepTransitionAdder
from agents.agent import ACTION_STREAM, Agent
from agents.loop import EnvironmentLoop
from agents.networks import TanhGaussianPolicy
from agents.replay import ReplayBuffer
from tests.fakes import CountingLearner, FakeEnvironment


def _agent(start_steps=0, min_replay=10, batch_size=4, updates_per_step=1.0):
    replay = ReplayBuffer(1000, 3, 2)
    adders = [NStepTransitionAdder(replay)]
    actor = FeedForwardActor(TanhGaussianPolicy(3, 2, (8,)), adders)
    learner = CountingLearner()
    agent = Agent(
        actor,
        learner,
        replay,
        adders,
        action_shape=(2,),
        start_steps=start_steps,
        min_replay=min_replay,
        batch_size=batch_size,
        updates_per_step=updates_per_step,
    )
    return agent, learner


def test_loop_counts_episodes_and_steps():
    agent, _ = _agent()
    loop = EnvironmentLoop(FakeEnvironment(episode_length=5), agent)
    results = loop.run(num_episodes=3)
    assert [r["episode_length"] for r in results] == [5, 5, 5]
    assert [r["episode_return"] for r in results] == [15.0] * 3  # Rewards 1 + 2 + ... + 5.
    assert loop.total_steps == 15 and loop.total_episodes == [3] and agent.num_steps == 15
    assert all(r["steps_per_second"] > 0 for r in results)


def test_loop_stops_at_exactly_num_steps():
    agent, _ = _agent()
    loop = EnvironmentLoop(FakeEnvironment(episode_length=5), agent)
    results = loop.run(num_steps=12)
    assert [r["episode_length"] for r in results] == [5, 5]  # The third is in progress, 2 steps in.
    assert loop.total_steps == 12
    results = loop.run(num_steps=3)  # ... and the next run continues it.
    assert [(r["episode_length"], r["episode_return"]) for r in results] == [(5, 15.0)]
    assert loop.total_steps == 15 and loop.total_episodes == [3]


@pytest.mark.parametrize(
    "updates_per_step,min_replay,batch_size,expected",
    [
        (1.0, 10, 4, 20 - 10 + 1),  # Replay holds 10 transitions after step 10: steps 10..20 learn.
        (0.5, 10, 4, 5),  # 11 learning steps at half a update each: 5 whole updates.
        (2.0, 10, 4, 22),
        (1.0, 4, 16, 20 - 16 + 1),  # max(batch_size, min_replay) decides.
    ],
)
def test_learning_starts_when_replay_holds_enough(updates_per_step, min_replay, batch_size, expected):
    agent, learner = _agent(min_replay=min_replay, batch_size=batch_size, updates_per_step=updates_per_step)
    # Episodes of 100 steps: 20 steps give 20 transitions.
    EnvironmentLoop(FakeEnvironment(episode_length=100), agent).run(num_steps=20)
    assert learner.steps == expected


def test_random_actions_during_start_steps_then_the_policy():
    agent, _ = _agent(start_steps=6)
    env = FakeEnvironment(episode_length=100)
    torch.manual_seed(0)
    EnvironmentLoop(env, agent, should_update=False).run(num_steps=10)
    rng = np.random.default_rng([0, ACTION_STREAM])
    expected_random = [rng.uniform(-1, 1, 2).astype(np.float32) for _ in range(6)]
    for got, want in zip(env.actions[:6], expected_random):
        np.testing.assert_array_equal(got, want)
    # After the warm-up the policy acts: its actions are not the generator's next draws.
    assert not np.array_equal(env.actions[6], rng.uniform(-1, 1, 2).astype(np.float32))
    assert all(np.all(np.abs(a) <= 1) for a in env.actions)


def test_deterministic_actor_uses_the_mean_action():
    policy = TanhGaussianPolicy(3, 2, (8,))
    actor, evaluator = FeedForwardActor(policy), FeedForwardActor(policy, deterministic=True)
    obs = np.ones((1, 3), np.float32)  # One seed's observation: [K, D].
    a, b = evaluator.select_action(obs), evaluator.select_action(obs)
    mu, _ = policy.distribution(torch.from_numpy(obs)[:, None])
    assert a.shape == (1, 2)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a, torch.tanh(mu[:, 0]).detach().numpy(), rtol=1e-6)
    assert not np.array_equal(actor.select_action(obs), actor.select_action(obs))


def test_agent_state_round_trips():
    agent, _ = _agent(start_steps=3)
    EnvironmentLoop(FakeEnvironment(episode_length=4), agent).run(num_steps=8)
    copy, _ = _agent(start_steps=3)
    copy.load_state_dict(agent.state_dict())
    assert copy.num_steps == 8 and len(copy.replay) == len(agent.replay)


@pytest.mark.parametrize("name", ["sspg", "sac"])
def test_smoke_run_on_a_real_task_has_finite_losses(name):
    torch.manual_seed(0)
    env = environments.make("dmc:cartpole-swingup", seed=0, time_limit=100)
    config = {"name": name, "batch_size": 32, "min_replay": 32, "hidden": (32, 32), "replay_size": 1000}
    agent = agents.make_agent(config, env, seeds=(0,), start_steps=50)
    agents.EnvironmentLoop(env, agent).run(num_steps=200)
    assert agent.learner.num_updates == 200 - 32 + 1
    assert agent.metrics and all(np.isfinite(float(v)) for v in agent.metrics.values())
    returns = agents.evaluate([env], agent.evaluation_actor(), 1)
    assert returns.shape == (1, 1) and np.isfinite(returns).all()


@pytest.mark.parametrize(
    "config,fragment",
    [
        ({"name": "ppo"}, "Unknown agent"),
        ({"name": "sspg", "alhpa": 0.1}, "alhpa"),
        ({"name": "sspg", "batch_size": 512, "replay_size": 100}, "batch_size"),
    ],
)
def test_bad_agent_configs_are_refused(config, fragment):
    env = FakeEnvironment()
    with pytest.raises(ValueError, match=fragment):
        agents.make_agent(config, env)


def test_loop_calls_the_step_hook_and_stops_when_asked():
    agent, _ = _agent()
    seen = []
    episodes = []
    loop = EnvironmentLoop(FakeEnvironment(episode_length=5), agent)
    results = loop.run(
        num_episodes=10, on_step=seen.append, on_episode=episodes.append, should_stop=lambda: len(seen) >= 7
    )
    assert episodes == results
    assert seen == list(range(1, 8))
    assert [r["episode_length"] for r in results] == [5]  # Stopped 2 steps into the second.
