"""Seeds as a batch axis: K seeds in one process are K independent runs.

Each seed of a group has its own weights, Adam state, alpha, replay lane, environments
and noise, all from its own seed; a group is checked here against single-seed runs
of the same seeds, bit for bit where the arithmetic allows it.
"""

import json
import os
import subprocess
import sys

import pytest
import torch

from agents import precision
from agents.replay import Batch, ReplayBuffer
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner
from agents.sspg.config import SSPGConfig
from agents.sspg.learner import SSPGLearner
from agents.td3.config import TD3Config
from agents.td3.learner import TD3Learner
from launch.loggers import read_rows
from launch.training import checkpoints
from launch.training.train import ConfigError, train
from tests.fakes import kill_at_checkpoint, smoke_config

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OBS, ACT, B = 4, 2, 16
LEARNERS = {
    "sspg": (SSPGLearner, SSPGConfig, {"num_action_samples": 3, "tune_alpha": True}),
    "sspg-authors": (SSPGLearner, SSPGConfig, {"actor_gradient": "authors_code", "entropy_estimator": "gaussian"}),
    "sac": (SACLearner, SACConfig, {}),
    "td3": (TD3Learner, TD3Config, {"policy_delay": 2}),
}


def _learner(name, seeds, precision="float32"):
    cls, config_cls, kwargs = LEARNERS[name]
    config = config_cls(hidden=(16, 16), batch_size=B, **kwargs)
    replay = ReplayBuffer(64, OBS, ACT, seeds=seeds)
    return cls(OBS, ACT, replay, config, seeds=tuple(seeds), precision=precision)


def _batch(k, seed=1):
    g = torch.Generator().manual_seed(seed)
    return Batch(
        torch.randn(k, B, OBS, generator=g),
        torch.rand(k, B, ACT, generator=g) * 2 - 1,
        torch.randn(k, B, generator=g),
        (torch.rand(k, B, generator=g) > 0.2).float(),  # Some terminal transitions.
        torch.randn(k, B, OBS, generator=g),
    )


def _seed_part(learner, k):
    """Seed k's learned tensors: policy members [K, ...], critic members [K * 2, ...], alpha [K]."""
    out = [p[k] for p in learner.policy.parameters()]
    out += [p[2 * k : 2 * k + 2] for net in (learner.critic, learner.target_critic) for p in net.parameters()]
    if hasattr(learner, "target_policy"):
        out += [p[k] for p in learner.target_policy.parameters()]
    if hasattr(learner, "log_alpha"):
        out += [learner.log_alpha[k]]
    for opt in (learner.actor_optimizer, learner.critic_optimizer):
        for p in opt.param_groups[0]["params"]:
            state = opt.state[p]
            per = p.shape[0] // learner.num_seeds
            out += [state[m][k * per : (k + 1) * per] for m in ("exp_avg", "exp_avg_sq")]
    return out


@pytest.mark.parametrize("name", list(LEARNERS))
def test_perturbing_one_seeds_batch_leaves_the_others_bitwise_unchanged(name):
    a, b = _learner(name, (0, 1, 2)), _learner(name, (0, 1, 2))
    batch = _batch(3)
    other = batch._replace(obs=batch.obs.clone(), reward=batch.reward.clone())
    other.obs[1] += 1.0
    other.reward[1] *= -3.0
    for _ in range(3):
        a.update(batch)
        b.update(other)
    for k in (0, 2):
        for x, y in zip(_seed_part(a, k), _seed_part(b, k)):
            assert torch.equal(x, y)
    assert not all(torch.equal(x, y) for x, y in zip(_seed_part(a, 1), _seed_part(b, 1)))


@pytest.mark.parametrize("name", list(LEARNERS))
def test_a_group_update_equals_single_seed_updates(name):
    # Adam is elementwise: one fused step over stacked parameters is K independent Adams,
    # and each seed's loss is its own term of the summed loss.
    seeds = (3, 5, 7)
    group = _learner(name, seeds)
    singles = [_learner(name, (s,)) for s in seeds]
    for step in range(3):
        batch = _batch(3, seed=step)
        metrics = group.update(batch)
        for k, single in enumerate(singles):
            one = single.update(Batch(*(t[k : k + 1] for t in batch)))
            for key in one:
                torch.testing.assert_close(metrics[key][k : k + 1], one[key], rtol=1e-5, atol=1e-6)
    for k, single in enumerate(singles):
        for x, y in zip(_seed_part(group, k), _seed_part(single, 0)):
            torch.testing.assert_close(x, y.reshape(x.shape), rtol=1e-5, atol=1e-6)


def test_bfloat16_runs_the_matmuls_in_bfloat16_and_keeps_everything_else_float32():
    if not precision.bfloat16_supported(torch.device("cpu")):
        pytest.skip("this CPU has no fast bfloat16")
    fp32, bf16 = _learner("sspg", (0, 1)), _learner("sspg", (0, 1), precision="bfloat16")
    with bf16.autocast():
        assert torch.mm(torch.ones(2, 2), torch.ones(2, 2)).dtype == torch.bfloat16
        # The network's matmuls ran in bfloat16; its output comes back in float32.
        assert bf16.critic(torch.ones(2, 3, OBS), torch.ones(2, 3, ACT)).dtype == torch.float32
    batch = _batch(2)
    for _ in range(5):
        m32, m16 = fp32.update(batch), bf16.update(batch)
    assert all(torch.isfinite(v).all() for v in m16.values())
    torch.testing.assert_close(m16["q"], m32["q"], rtol=0.05, atol=0.05)  # Close, not equal: bfloat16 matmuls.
    for opt in (bf16.actor_optimizer, bf16.critic_optimizer):
        for p in opt.param_groups[0]["params"]:
            assert p.dtype == opt.state[p]["exp_avg"].dtype == torch.float32


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_bfloat16_update_tracks_the_float32_one_over_300_updates(name):
    """The faster update learns what the float32 one learns: same weights and batches, 300 updates.

    Stated tolerances: each loss's trajectory within 2% of float32's (relative L2 over the
    300 updates), and each weight matrix within 30% of its movement from its initial value:
    bfloat16 rounds the gradients to 8 bits and Adam, normalising each coordinate, turns
    that into up to about a fifth of the movement on these noise batches (measured: 6-19%);
    a wrong gradient or a stale weight moves it by all of it.
    """
    if not precision.bfloat16_supported(torch.device("cpu")):
        pytest.skip("this CPU has no fast bfloat16")

    def make(prec):
        cls, config_cls, kwargs = LEARNERS[name]
        config = config_cls(hidden=(64, 64), batch_size=64, **kwargs)
        return cls(OBS, ACT, ReplayBuffer(64, OBS, ACT, seeds=(0, 1)), config, seeds=(0, 1), precision=prec)

    fp32, bf16 = make("float32"), make("bfloat16")
    start = [t.detach().clone() for t in fp32.tensors()]
    losses = {"float32": [], "bfloat16": []}
    for step in range(300):
        batch = _batch(2, seed=step)
        for learner, key in ((fp32, "float32"), (bf16, "bfloat16")):
            metrics = learner.update(batch)
            losses[key].append(torch.stack([metrics[k] for k in ("critic_loss", "actor_loss") if k in metrics]))
    ref, low = torch.stack(losses["float32"]), torch.stack(losses["bfloat16"])  # [steps, losses, K]
    drift = (low - ref).norm(dim=0) / ref.norm(dim=0)
    assert drift.max() < 0.02, drift
    for w0, w32, w16 in zip(start, fp32.tensors(), bf16.tensors()):
        if w0.dim() == 3 and w0.shape[1] > 1:  # Weight matrices (biases start at zero: no scale to hold them to).
            moved = (w32 - w0).norm()
            assert (w16 - w32).norm() < 0.3 * moved, (tuple(w0.shape), ((w16 - w32).norm() / moved).item())


def test_one_unit_output_layer_is_the_same_function_as_a_dot_product_and_as_a_matmul():
    """The critic's output layer: a dot product in float32, a bmm under bfloat16 autocast (`EnsembleMLP.forward`)."""
    from agents.networks import EnsembleMLP

    net = EnsembleMLP(3, [5, 8, 1])
    with torch.no_grad():
        net.biases[-1].normal_()
    x = torch.randn(3, 7, 5)
    w, b = net.weights, net.biases
    as_matmul = torch.baddbmm(b[1], torch.relu(torch.baddbmm(b[0], x, w[0])), w[1])
    torch.testing.assert_close(net(x), as_matmul, rtol=1e-6, atol=1e-6)


def _group_config(tmp_path, name="run", **overrides):
    # Hopper with random actions ends its episodes at different steps per seed, and the
    # time limit of 70 puts every checkpoint (each 200 steps) inside an episode.
    settings = {"env": "gym:Hopper-v5", "time_limit": 70, "num_steps": 600, "eval_every": 200, "eval_episodes": 1}
    return smoke_config(tmp_path / name, **{**settings, **overrides})


def _eval_rows(workdir):
    _, rows = read_rows(os.path.join(workdir, "metrics", "eval.csv"))
    return [(r["step"], r["eval_return_mean"]) for r in rows]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_group_of_seeds_trains_each_as_its_own_run_would(tmp_path):
    group = train(_group_config(tmp_path, "group", seeds=(4, 9)))
    workdir = group["workdir"]
    assert group["steps"] == 600 and len(group["last_eval"]) == 2
    for seed in (4, 9):
        alone = train(_group_config(tmp_path, f"alone{seed}", seed=seed))
        seed_dir = os.path.join(workdir, f"seed{seed}")
        with open(os.path.join(seed_dir, "config.json")) as f:
            saved = json.load(f)
        assert saved["seed"] == seed and saved["seeds"] == [seed] and saved["workdir"] == seed_dir
        got, want = _eval_rows(seed_dir), _eval_rows(alone["workdir"])
        assert [step for step, _ in got] == [step for step, _ in want] == ["200", "400", "600"]
        for (_, x), (_, y) in zip(got, want):
            assert float(x) == pytest.approx(float(y), rel=1e-3, abs=1e-3)
        _, train_rows = read_rows(os.path.join(seed_dir, "metrics", "train.csv"))
        _, alone_rows = read_rows(os.path.join(alone["workdir"], "metrics", "train.csv"))
        assert [r["episode_length"] for r in train_rows] == [r["episode_length"] for r in alone_rows]
    # One group checkpoint, none in the seeds' folders.
    assert checkpoints.list_checkpoints(os.path.join(workdir, "checkpoints"))
    assert not os.path.exists(os.path.join(workdir, "seed4", "checkpoints"))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_killed_group_resumes_to_the_same_rows_and_weights(tmp_path):
    straight = train(_group_config(tmp_path, "a", num_seeds=3, num_steps=1200))
    workdir = str(tmp_path / "b" / "run")
    cmd = [
        sys.executable,
        os.path.join(ROOT, "launch", "run.py"),
        f"--config={os.path.join(ROOT, 'configs', 'smoke.py')}",
        "--config.env=gym:Hopper-v5",
        "--config.time_limit=70",
        "--config.num_steps=1200",
        "--config.eval_every=200",
        "--config.eval_episodes=1",
        "--config.num_seeds=3",
        f"--config.workdir={workdir}",
        "--config.progress=False",
    ]
    kill_at_checkpoint(cmd, workdir, 600)
    resumed = train(_group_config(tmp_path, "b", num_seeds=3, num_steps=1200))
    assert resumed["steps"] == 1200
    for seed in (0, 1, 2):
        a, b = (os.path.join(r["workdir"], f"seed{seed}") for r in (straight, resumed))
        assert _eval_rows(a) == _eval_rows(b)
        _, rows_a = read_rows(os.path.join(a, "metrics", "train.csv"))
        _, rows_b = read_rows(os.path.join(b, "metrics", "train.csv"))
        assert [(r["step"], r["episode_return"]) for r in rows_a] == [(r["step"], r["episode_return"]) for r in rows_b]
    wa, wb = (
        torch.load(os.path.join(r["workdir"], "checkpoints", "latest"), weights_only=True) for r in (straight, resumed)
    )
    for net in ("policy", "critic", "target_critic"):
        for key, value in wa["agent"]["learner"][net].items():
            assert torch.equal(value, wb["agent"]["learner"][net][key]), f"{net}.{key} differs after resume"


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_seed_of_a_group_renders_and_plots_as_a_run(tmp_path):
    workdir = train(smoke_config(tmp_path, num_seeds=2, num_steps=200))["workdir"]
    out = str(tmp_path / "seed1.mp4")
    render = [sys.executable, "eval/render.py", "--max-steps", "3", "--width", "64", "--height", "48"]
    done = subprocess.run(
        [*render, "--ckpt", os.path.join(workdir, "seed1"), "--out", out], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert os.path.getsize(out) > 0
    whole = subprocess.run([*render, "--ckpt", workdir], cwd=ROOT, capture_output=True, text=True)
    assert whole.returncode == 2 and "seed1" in whole.stderr.strip().splitlines()[-1]
    plot = subprocess.run(
        [sys.executable, "eval/plot.py", workdir, "--out", str(tmp_path / "plot")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert plot.returncode == 0, plot.stderr
    assert "| 2 |" in plot.stdout  # Both seeds found and counted.


@pytest.mark.parametrize(
    "overrides,fragment",
    [
        ({"num_seeds": 0}, "num_seeds must be an integer >= 1"),
        ({"num_seeds": -2}, "num_seeds must be an integer >= 1"),
        ({"seeds": (1, 2, 1)}, "seeds must be distinct"),
        ({"seeds": (1, 2), "num_seeds": 3}, "num_seeds=3 but seeds holds 2"),
        ({"precision": "float16"}, "precision must be one of"),
    ],
)
def test_bad_seed_groups_are_one_line_errors(tmp_path, overrides, fragment):
    with pytest.raises(ConfigError, match=fragment) as error:
        train(smoke_config(tmp_path, **overrides))
    assert "\n" not in str(error.value)
    assert not os.path.exists(tmp_path / "run")
