"""Replay stores each observation once; the adder writes exactly the right transitions."""

import dm_env
import numpy as np
import pytest

from agents.adders import NStepTransitionAdder
from agents.replay import ReplayBuffer

G = 0.9


def _first(o):
    return dm_env.restart(np.array([o], np.float32))


def _mid(o, r):
    return dm_env.transition(np.float32(r), np.array([o], np.float32), np.float32(1.0))


def _last(o, r, d):
    return dm_env.TimeStep(dm_env.StepType.LAST, np.float32(r), np.float32(d), np.array([o], np.float32))


def _episode(rewards, final_discount, start_obs=0.0):
    """A FIRST timestep at obs `start_obs` and one step per reward; obs count up by 1."""
    steps = [_first(start_obs)]
    for i, r in enumerate(rewards):
        o = start_obs + i + 1
        steps.append(_last(o, r, final_discount) if i == len(rewards) - 1 else _mid(o, r))
    return steps


def _feed(adder, episodes):
    for steps in episodes:
        adder.add_first(steps[0])
        for i, ts in enumerate(steps[1:]):
            adder.add(np.array([float(steps[i].observation[0])], np.float32), ts)


def _transitions(replay, lane=0):
    """Every valid transition of `lane` as `(obs, action, reward, discount, next_obs)`, sorted by obs."""
    out = []
    for slot in np.flatnonzero(replay.valid[lane]):
        nxt = replay.next_slot[lane, slot]
        out.append(
            (
                float(replay.obs[lane, slot, 0]),
                float(replay.action[lane, slot, 0]),
                float(replay.reward[lane, slot]),
                float(replay.discount[lane, slot]),
                float(replay.obs[lane, nxt, 0]),
            )
        )
    return sorted(out)


# (description, n_step, episodes, expected (obs, action, reward, discount, next_obs)).
ADDER_CASES = [
    ("one-step, terminal end", 1, [_episode([1, 2, 3], 0.0)], [(0, 0, 1, 1, 1), (1, 1, 2, 1, 2), (2, 2, 3, 0, 3)]),
    ("one-step, time-limit end", 1, [_episode([1, 2], 1.0)], [(0, 0, 1, 1, 1), (1, 1, 2, 1, 2)]),
    ("one-step, one-step episode", 1, [_episode([5], 0.0)], [(0, 0, 5, 0, 1)]),
    (
        "two-step, terminal end",
        2,
        [_episode([1, 2, 3], 0.0)],
        [(0, 0, 1 + G * 2, G, 2), (1, 1, 2 + G * 3, 0, 3), (2, 2, 3, 0, 3)],
    ),
    (
        "two-step, time-limit end",
        2,
        [_episode([1, 2, 3], 1.0)],
        [(0, 0, 1 + G * 2, G, 2), (1, 1, 2 + G * 3, G, 3), (2, 2, 3, 1, 3)],
    ),
    (
        "three-step, episode shorter than n",
        3,
        [_episode([1, 2], 1.0)],
        [(0, 0, 1 + G * 2, G, 2), (1, 1, 2, 1, 2)],
    ),
    (
        "three-step, termination inside the window",
        3,
        [_episode([1, 2], 0.0)],
        [(0, 0, 1 + G * 2, 0, 2), (1, 1, 2, 0, 2)],
    ),
    (
        "two episodes never share a transition",
        1,
        [_episode([1, 2], 0.0), _episode([3], 1.0, start_obs=10)],
        [(0, 0, 1, 1, 1), (1, 1, 2, 0, 2), (10, 10, 3, 1, 11)],
    ),
]


@pytest.mark.parametrize("description,n_step,episodes,expected", ADDER_CASES, ids=[c[0] for c in ADDER_CASES])
def test_adder_writes_the_expected_transitions(description, n_step, episodes, expected):
    replay = ReplayBuffer(100, obs_dim=1, action_dim=1)
    _feed(NStepTransitionAdder(replay, n_step=n_step, gamma=G), episodes)
    got = _transitions(replay)
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        np.testing.assert_allclose(g, e, rtol=1e-6, atol=1e-6)


def test_each_observation_is_stored_once():
    replay = ReplayBuffer(100, obs_dim=1, action_dim=1)
    _feed(NStepTransitionAdder(replay), [_episode([1, 2, 3], 0.0)])
    assert replay._filled == [4]  # 3 transitions, 4 observations: T + 1 slots, not 2T.
    assert len(replay) == 3
    assert not hasattr(replay, "next_obs")


def test_memory_of_a_humanoid_sized_buffer_stays_under_budget():
    # A 1M-transition buffer for Humanoid-v5 (348-dim observations, 17-dim actions).
    replay = ReplayBuffer(1_000_000, obs_dim=348, action_dim=17)
    assert replay.nbytes < 1.6 * 2**30


def test_wraparound_never_yields_a_transition_into_overwritten_slots():
    replay = ReplayBuffer(7, obs_dim=1, action_dim=1)
    adder = NStepTransitionAdder(replay, n_step=2, gamma=G)
    for e in range(6):
        _feed(adder, [_episode([1, 2, 3], 0.0, start_obs=100 * e)])
        for obs, action, _, _, next_obs in _transitions(replay):
            assert obs == action  # The action written with this observation.
            assert next_obs - obs in (1, 2) and next_obs // 100 == obs // 100  # Same episode, n ahead.
    assert 0 < len(replay) < 7


def test_sampling_returns_only_valid_transitions_on_the_device():
    replay = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(3,))
    _feed(NStepTransitionAdder(replay), [_episode([1, 2, 3], 0.0, start_obs=10 * e) for e in range(5)])
    batch = replay.sample(200)
    assert batch.obs.shape == (1, 200, 1) and batch.reward.shape == (1, 200)
    np.testing.assert_array_equal((batch.next_obs - batch.obs).numpy(), 1.0)
    assert set(np.unique(batch.obs.numpy() % 10)) <= {0.0, 1.0, 2.0}  # Never a LAST observation.


def test_replay_state_round_trips_with_its_sampling_stream():
    replay = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(3,))
    _feed(NStepTransitionAdder(replay), [_episode([1, 2, 3], 0.0, start_obs=10 * e) for e in range(3)])
    copy = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(99,))
    copy.load_state_dict(replay.state_dict())
    assert len(copy) == len(replay)
    a, b = replay.sample(16), copy.sample(16)
    np.testing.assert_array_equal(a.obs.numpy(), b.obs.numpy())


def test_add_before_add_first_is_an_error():
    adder = NStepTransitionAdder(ReplayBuffer(10, 1, 1))
    with pytest.raises(RuntimeError, match="add_first"):
        adder.add(np.zeros(1), _mid(1, 1))


def test_lanes_of_a_group_hold_and_sample_their_own_seed_only():
    replay = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(3, 4))
    adders = [NStepTransitionAdder(replay, lane=k) for k in range(2)]
    _feed(adders[0], [_episode([1, 2, 3], 0.0, start_obs=0)])
    assert len(replay) == 0  # Lane 1 holds nothing yet: the group cannot sample.
    _feed(adders[1], [_episode([1, 2], 0.0, start_obs=100), _episode([5], 1.0, start_obs=200)])
    assert _transitions(replay, 0) == [(0, 0, 1, 1, 1), (1, 1, 2, 1, 2), (2, 2, 3, 0, 3)]
    assert [t[0] for t in _transitions(replay, 1)] == [100, 101, 200]
    batch = replay.sample(64)
    assert batch.obs.shape == (2, 64, 1)
    assert (batch.obs[0] < 100).all() and (batch.obs[1] >= 100).all()
    # Lane 0 draws as a buffer of seed 3 alone would: its stream is its own.
    alone = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(3,))
    _feed(NStepTransitionAdder(alone), [_episode([1, 2, 3], 0.0, start_obs=0)])
    np.testing.assert_array_equal(batch.obs[0].numpy(), alone.sample(64).obs[0].numpy())
    copy = ReplayBuffer(50, obs_dim=1, action_dim=1, seeds=(0, 0))
    copy.load_state_dict(replay.state_dict())
    np.testing.assert_array_equal(copy.sample(64).obs.numpy(), replay.sample(64).obs.numpy())


def test_adder_state_round_trips_mid_episode():
    episode = _episode([1, 2, 3, 4], 0.0)
    whole = ReplayBuffer(20, 1, 1)
    _feed(NStepTransitionAdder(whole, n_step=3, gamma=G), [episode])
    replay = ReplayBuffer(20, 1, 1)
    adder = NStepTransitionAdder(replay, n_step=3, gamma=G)
    adder.add_first(episode[0])
    for i, ts in enumerate(episode[1:3]):
        adder.add(np.array([float(episode[i].observation[0])], np.float32), ts)
    resumed = NStepTransitionAdder(replay, n_step=3, gamma=G)
    resumed.load_state_dict(adder.state_dict())  # Two steps pending, none written yet.
    for i, ts in enumerate(episode[3:], start=2):
        resumed.add(np.array([float(episode[i].observation[0])], np.float32), ts)
    assert _transitions(replay) == _transitions(whole)


def test_replay_arrays_start_as_zeros():
    from agents.replay import ReplayBuffer

    replay = ReplayBuffer(64, 3, 2, seeds=(0, 1))
    for name in ("obs", "action", "reward", "discount"):
        assert not np.any(getattr(replay, name)), name
