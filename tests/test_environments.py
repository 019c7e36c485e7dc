"""The dm_env contract of both adapter families and of the project's own task."""

import dm_env
import numpy as np
import pytest

import environments

# One of each family, and the custom task; short time limits keep whole episodes cheap.
CONTRACT_CASES = [
    ("dmc:walker-walk", 30),
    ("dmc:cheetah-run_backward", 30),
    ("dmc:point_reach-easy", 30),
    ("gym:Walker2d-v5", 30),
    ("gym:InvertedPendulum-v5", 30),
]


def _validate(env, ts):
    env.observation_spec().validate(ts.observation)
    if not ts.first():
        env.reward_spec().validate(ts.reward)
        env.discount_spec().validate(ts.discount)


def _random_action(env, rng):
    return rng.uniform(-1, 1, env.action_spec().shape).astype(np.float32)


@pytest.mark.parametrize("name,limit", CONTRACT_CASES)
def test_whole_episodes_keep_the_dm_env_contract(name, limit):
    env = environments.make(name, seed=0, time_limit=limit)
    rng = np.random.default_rng(0)
    ts = env.step(_random_action(env, rng))  # step() on a fresh env starts an episode.
    assert ts.first() and ts.reward is None and ts.discount is None
    _validate(env, ts)
    for _episode in range(2):
        steps = 0
        while True:
            ts = env.step(_random_action(env, rng))
            _validate(env, ts)
            steps += 1
            if ts.last():
                break
            assert ts.mid()
        assert steps <= limit
        ts = env.step(_random_action(env, rng))  # step() after LAST restarts.
        assert ts.first() and ts.reward is None
    env.close()


@pytest.mark.parametrize("name", ["dmc:walker-walk", "gym:Walker2d-v5"])
def test_observation_is_flat_float32_and_actions_unit_bounded(name):
    env = environments.make(name, seed=0)
    spec = env.observation_spec()
    assert spec.dtype == np.float32 and len(spec.shape) == 1
    assert env.action_spec().dtype == np.float32
    np.testing.assert_array_equal(env.action_spec().minimum, -1.0)
    np.testing.assert_array_equal(env.action_spec().maximum, 1.0)
    env.close()


def test_dmc_observation_concatenates_the_spec_keys_in_order():
    env = environments.make("dmc:walker-walk", seed=0)
    ts = env.reset()
    raw = env.dm_control_env.task.get_observation(env.physics)
    assert env.observation_keys == ("orientations", "height", "velocity")
    expected = np.concatenate([np.ravel(raw[k]) for k in env.observation_keys]).astype(np.float32)
    np.testing.assert_array_equal(ts.observation, expected)
    assert ts.observation.shape == (14 + 1 + 9,)  # `height` is a scalar: length 1.


@pytest.mark.parametrize("name", ["dmc:walker-walk", "gym:Hopper-v5"])
def test_time_limit_end_bootstraps_with_discount_one(name):
    env = environments.make(name, seed=0, time_limit=3)
    env.reset()
    zero = np.zeros(env.action_spec().shape, np.float32)
    steps = [env.step(zero) for _ in range(3)]
    assert [s.step_type for s in steps] == [dm_env.StepType.MID] * 2 + [dm_env.StepType.LAST]
    assert steps[-1].discount == 1.0


def test_dmc_own_time_limit_is_last_with_discount_one():
    env = environments.make("dmc:cartpole-balance", seed=0)  # 1000 steps, no terminations.
    env.reset()
    zero = np.zeros(env.action_spec().shape, np.float32)
    n, ts = 0, None
    while ts is None or not ts.last():
        ts = env.step(zero)
        n += 1
    assert n == 1000 and ts.discount == 1.0


def _make_unhealthy_hopper(time_limit=None):
    env = environments.make("gym:Hopper-v5", seed=0, time_limit=time_limit)
    env.reset()
    base = env.gym_env.unwrapped
    qpos = base.data.qpos.copy()
    qpos[1] = 0.3  # Torso below Hopper's healthy_z_range (0.7, inf): the next step terminates.
    base.set_state(qpos, base.data.qvel.copy())
    return env


def test_termination_gives_discount_zero():
    env = _make_unhealthy_hopper()
    ts = env.step(np.zeros(3, np.float32))
    assert ts.last() and ts.discount == 0.0


def test_termination_and_truncation_together_give_discount_zero():
    env = _make_unhealthy_hopper(time_limit=1)
    ts = env.step(np.zeros(3, np.float32))
    assert ts.last() and ts.discount == 0.0


def _rollout(name, seed, steps=40):
    env = environments.make(name, seed=seed)
    rng = np.random.default_rng(123)  # Same actions whatever the env seed.
    obs, rewards = [env.reset().observation], []
    for _ in range(steps):
        ts = env.step(_random_action(env, rng))
        obs.append(ts.observation)
        rewards.append(ts.reward)
        if ts.last():
            obs.append(env.reset().observation)
    return np.stack(obs), np.array(rewards)


@pytest.mark.parametrize("name", ["dmc:walker-walk", "gym:Hopper-v5", "dmc:cheetah-run_backward"])
def test_same_seed_same_episode_different_seed_differs(name):
    obs_a, rew_a = _rollout(name, seed=1)
    obs_b, rew_b = _rollout(name, seed=1)
    obs_c, _ = _rollout(name, seed=2)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    assert not np.array_equal(obs_a, obs_c)


def test_gym_later_resets_continue_the_seeded_generator():
    env = environments.make("gym:Hopper-v5", seed=5)
    first, second = env.reset().observation, env.reset().observation
    assert not np.array_equal(first, second)


@pytest.mark.parametrize("name,low,high", [("gym:Humanoid-v5", -0.4, 0.4), ("dmc:walker-walk", -1.0, 1.0)])
def test_action_rescaling_reaches_the_task_bounds(name, low, high):
    env = environments.make(name, seed=0)
    env.reset()
    data = env.gym_env.unwrapped.data if name.startswith("gym:") else env.physics.data
    for unit, expected in [(1.0, high), (-1.0, low), (0.0, (low + high) / 2)]:
        env.step(np.full(env.action_spec().shape, unit, np.float32))
        np.testing.assert_allclose(data.ctrl, expected, rtol=1e-6)


def test_action_repeat_sums_rewards_and_shortens_episodes():
    single = environments.make("dmc:cartpole-balance", seed=0)
    double = environments.make("dmc:cartpole-balance", seed=0, action_repeat=2)
    single.reset(), double.reset()
    action = np.zeros(1, np.float32)
    expected = float(single.step(action).reward) + float(single.step(action).reward)
    assert float(double.step(action).reward) == pytest.approx(expected, rel=1e-6)
    assert double.frame_rate == pytest.approx(single.frame_rate / 2)


@pytest.mark.parametrize("name", ["dmc:cheetah-run_backward", "dmc:point_reach-easy"])
def test_custom_tasks_are_listed_step_and_render(name):
    assert name in environments.list_names()
    env = environments.make(name, seed=0)
    env.reset()
    ts = env.step(np.zeros(env.action_spec().shape, np.float32))
    assert 0.0 <= ts.reward <= 1.0
    assert env.render(height=48, width=64).std() > 0


def test_cheetah_backward_rewards_running_backwards():
    env = environments.make("dmc:cheetah-run_backward", seed=0)
    env.reset()
    with env.physics.reset_context():
        env.physics.named.data.qvel["rootx"] = -10.0  # Moving backwards at the target speed.
    assert env.dm_control_env.task.get_reward(env.physics) > 0.9
    with env.physics.reset_context():
        env.physics.named.data.qvel["rootx"] = 10.0
    assert env.dm_control_env.task.get_reward(env.physics) < 0.1


def test_point_reach_rewards_being_at_the_target():
    env = environments.make("dmc:point_reach-easy", seed=0)
    env.reset()
    physics, task = env.physics, env.dm_control_env.task
    with physics.reset_context():
        physics.named.data.qpos[["x", "y"]] = physics.named.model.geom_pos["target", :2]
    assert task.get_reward(physics) == 1.0


def test_list_names_covers_both_families():
    names = environments.list_names()
    for expected in [
        "dmc:walker-walk",
        "dmc:humanoid-run",
        "dmc:quadruped-run",
        "dmc:ball_in_cup-catch",
        *[f"gym:{e}-v5" for e in ("Hopper", "Walker2d", "HalfCheetah", "Ant", "Humanoid", "Swimmer", "Reacher")],
        "gym:InvertedPendulum-v5",
        "gym:Pendulum-v1",  # Classic control's continuous tasks, drawn by pygame.
        "gym:MountainCarContinuous-v0",
    ]:
        assert expected in names
    assert not {"gym:CartPole-v1", "gym:Hopper-v4", "gym:Hopper-v3"} & set(names)  # Discrete, older, retired.


@pytest.mark.parametrize("name", ["dmc:walker-walk", "gym:Hopper-v5", "gym:Pendulum-v1"])
def test_render_returns_rgb_frames_of_the_asked_size(name):
    env = environments.make(name, seed=0)
    env.reset()
    frame = env.render(height=48, width=64)
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


BAD_NAMES = [
    ("walker-walk", ["no family prefix", "dmc:walker-walk", "--list"]),
    ("dmc:walker", ["dmc:<domain>-<task>"]),
    ("dmc:walker-wlak", ["Unknown task", "dmc:walker-walk", "--list"]),
    ("gym:Hoper-v5", ["Unknown task", "gym:Hopper-v5"]),
    ("gym:NoSuchThing-v0", ["Unknown task"]),
    ("gym:CartPole-v1", ["Discrete", "continuous"]),
    ("atari:Pong", ["unknown family"]),
]


@pytest.mark.parametrize("name,fragments", BAD_NAMES)
def test_bad_names_raise_clear_errors(name, fragments):
    with pytest.raises(ValueError) as info:
        environments.make(name)
    for fragment in fragments:
        assert fragment in str(info.value)


@pytest.mark.parametrize(
    "action,fragment",
    [(np.zeros(5, np.float32), "shape"), (np.array([0, 0, np.nan, 0, 0, 0], np.float32), "NaN")],
)
def test_bad_actions_are_refused_before_the_physics(action, fragment):
    env = environments.make("dmc:walker-walk", seed=0)
    env.reset()
    before = env.physics.data.time
    with pytest.raises(ValueError, match=fragment):
        env.step(action)
    assert env.physics.data.time == before


@pytest.mark.parametrize("option", [{"action_repeat": 0}, {"time_limit": 0}, {"time_limit": 2.5}])
def test_bad_options_raise(option):
    with pytest.raises(ValueError):
        environments.make("dmc:walker-walk", **option)


def test_command_line_lists_names(capsys):
    from environments.__main__ import main

    assert main(["--list", "--family", "gym"]) == 0
    out = capsys.readouterr().out.split()
    assert "gym:Hopper-v5" in out and not any(n.startswith("dmc:") for n in out)


def test_a_task_whose_observations_are_not_arrays_is_one_clear_error(monkeypatch):
    """A user's task returning lists from get_observation: one line naming the task and the fix."""
    import collections

    from dm_control import mujoco
    from dm_control.rl import control
    from dm_control.suite import base

    from environments import dmc

    class ListTask(base.Task):
        def get_observation(self, physics):
            return collections.OrderedDict(position=[0.0])  # A list: dm_control needs arrays.

        def get_reward(self, physics):
            return 0.0

    xml = '<mujoco><worldbody><body><joint type="slide"/><geom size="0.1"/></body></worldbody></mujoco>'

    def factory(random=None, environment_kwargs=None, **kwargs):
        physics = mujoco.Physics.from_xml_string(xml)
        return control.Environment(physics, ListTask(random=random), **(environment_kwargs or {}))

    monkeypatch.setattr(dmc, "all_tasks", lambda: {("lists", "bad"): factory})
    with pytest.raises(ValueError, match=r"dmc:lists-bad: its task's get_observation must return numpy arrays"):
        dmc.DMCEnvironment("lists", "bad", seed=0)


def test_a_task_that_draws_itself_has_no_cameras_to_choose():
    env = environments.make("gym:Pendulum-v1", seed=0)
    env.reset()
    with pytest.raises(ValueError, match="draws itself and has no cameras to choose: leave --camera out"):
        env.check_render(48, 64, "1")
    assert env.check_render(48, 64, None) is None
    env.close()
