"""The SAC parity study's pieces: the initialisation field, the relative target entropy, the sweep's
`exclude`, and the SB3 peer's cells in our layout, read by `eval/table.py`."""

import json
import math
import os

import pytest
import torch
from torch import nn

from agents.config import AgentConfigError
from agents.networks import EnsembleMLP, init_generators
from agents.replay import ReplayBuffer
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner
from eval.plot import find_runs, load_groups
from launch.sweeping import grid, sweep_file


def test_the_default_initialisation_is_xavier_with_zero_biases_as_before():
    assert SACConfig().init == "xavier"
    g = init_generators([3])
    net = EnsembleMLP(1, [11, 64, 5], g)
    expected = torch.Generator().manual_seed(3)  # What the networks drew before the field existed.
    for w, b in zip(net.weights, net.biases):
        w0 = torch.empty(w.shape[1], w.shape[2])
        nn.init.xavier_uniform_(w0.T, generator=expected)
        assert torch.equal(w[0], w0)
        assert torch.count_nonzero(b) == 0


@pytest.mark.parametrize("fan_in, fan_out", [(11, 256), (256, 256), (256, 6)])
def test_torch_initialisation_is_nn_linears_default(fan_in, fan_out):
    torch.manual_seed(7)
    linear = nn.Linear(fan_in, fan_out)
    torch.manual_seed(7)
    net = EnsembleMLP(1, [fan_in, fan_out], None, init="torch")
    assert torch.equal(net.weights[0][0].T, linear.weight.data)  # The very draws of nn.Linear, weight then bias.
    assert torch.equal(net.biases[0][0, 0], linear.bias.data)
    bound = 1 / math.sqrt(fan_in)
    assert net.weights[0].abs().max() <= bound and net.biases[0].abs().max() <= bound
    assert net.biases[0].abs().max() > bound / 2  # Non-zero biases, spread over their range.


def test_each_seed_draws_its_own_torch_initialisation_from_its_generator():
    alone = EnsembleMLP(1, [4, 8, 2], init_generators([5]), init="torch")
    group = EnsembleMLP(2, [4, 8, 2], init_generators([1, 5]), init="torch")
    for w1, w2, b1, b2 in zip(alone.weights, group.weights, alone.biases, group.biases):
        assert torch.equal(w1[0], w2[1]) and torch.equal(b1[0], b2[1])


def test_an_unknown_initialisation_is_one_line_naming_the_choices():
    with pytest.raises(AgentConfigError, match="init.*xavier.*torch"):
        SACConfig(init="orthogonal")


@pytest.mark.parametrize("scale, target, expected", [(1.0, None, -3.0), (0.5, None, -1.5), (1.0, -2.0, -2.0)])
def test_target_entropy_relative_to_the_action_size(scale, target, expected):
    config = SACConfig(hidden=(8,), batch_size=4, target_entropy_scale=scale, target_entropy=target)
    learner = SACLearner(5, 3, ReplayBuffer(16, 5, 3), config)
    assert learner.target_entropy == expected


def test_an_absolute_and_a_relative_target_entropy_together_are_refused():
    with pytest.raises(AgentConfigError, match="keep one"):
        SACConfig(target_entropy=-2.0, target_entropy_scale=0.5)


SWEEP = {
    "base": "configs/smoke.py",
    "envs": ("dmc:point_reach-easy", "dmc:cartpole-swingup"),
    "agents": ("sac", "sspg"),
    "seeds": (0,),
}


def test_exclude_leaves_pairs_out_of_the_grid(tmp_path):
    cells = grid.expand({**SWEEP, "exclude": (("dmc:cartpole-swingup", "sspg"),)}, str(tmp_path), check=False)
    assert [(c.env, c.agent) for c in cells] == [
        ("dmc:point_reach-easy", "sac"),
        ("dmc:point_reach-easy", "sspg"),
        ("dmc:cartpole-swingup", "sac"),
    ]


@pytest.mark.parametrize(
    "exclude, message",
    [
        ((("dmc:walker-walkk", "sac"),), "'dmc:walker-walkk' is no task"),
        ((("walker-walk", "sac"),), "'walker-walk' is no task"),
        ((("dmc:cartpole-swingup", "sacc"),), "'sacc' is no arm, agent or preset"),
        (("dmc:cartpole-swingup",), "each entry is an \\(env, arm\\) pair"),
    ],
)
def test_a_bad_exclude_is_one_line(tmp_path, exclude, message):
    with pytest.raises(sweep_file.SweepError, match=message):
        grid.expand({**SWEEP, "exclude": exclude}, str(tmp_path), check=False)


def test_narrowing_envs_on_the_command_line_keeps_the_files_exclude_valid(tmp_path):
    # `--sweep.envs="('dmc:point_reach-easy',)"` on a file whose exclude names cartpole: its pair excludes nothing.
    narrowed = {**SWEEP, "envs": ("dmc:point_reach-easy",), "exclude": (("dmc:cartpole-swingup", "sspg"),)}
    cells = grid.expand(narrowed, str(tmp_path), check=False)
    assert [(c.env, c.agent) for c in cells] == [("dmc:point_reach-easy", "sac"), ("dmc:point_reach-easy", "sspg")]


def test_the_parity_sweep_is_gym100ks_protocol_with_one_change_an_arm(tmp_path):
    ours = sweep_file.load_python_file("sweeps/sac_parity.py", "sweep file").get_config()
    theirs = sweep_file.load_python_file("sweeps/gym100k.py", "sweep file").get_config()
    assert ours.overrides.to_dict() == theirs.overrides.to_dict() and ours.base == theirs.base
    cells = grid.expand(ours, str(tmp_path), check=False)
    assert sorted((c.env, c.agent) for c in cells) == [
        ("gym:Hopper-v4", "sac"),
        ("gym:Hopper-v5", "sac-half-entropy"),
        ("gym:Hopper-v5", "sac-no-warmup-updates"),
        ("gym:Hopper-v5", "sac-torch-init"),
        ("gym:Walker2d-v5", "sac-no-warmup-updates"),  # The arm ahead on Hopper-v5, on a second task.
    ]
    pinned = theirs.overrides.agent.to_dict()  # The study's protocol, pinned in gym100k: not an arm's change.
    changed = {
        c.agent: {k: v for k, v in c.config["agent"].items() if v is not None and k != "name" and pinned.get(k) != v}
        for c in cells
    }
    assert changed == {  # One dict per arm: the Walker2d-v5 cell changes what its Hopper-v5 cell does.
        "sac-no-warmup-updates": {"min_replay": 10_000},
        "sac-half-entropy": {"target_entropy_scale": 0.5},
        "sac-torch-init": {"init": "torch"},
        "sac": {},
    }


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_sb3_peer_writes_cells_eval_table_reads_and_resumes_by_seed(tmp_path, capsys):
    from benchmarks import sb3_sac_cells

    args = ["--env=gym:Hopper-v5", f"--dir={tmp_path}", "--seeds=0,1", "--steps=200", "--eval_every=100"]
    args += ["--eval_episodes=1", "--learning_starts=50"]
    assert sb3_sac_cells.main(args) == 0
    cell = tmp_path / "gym_Hopper-v5" / "sb3-sac" / "seeds0-1"
    with open(cell / "cell.json") as f:
        record = json.load(f)
    assert record["steps"] == 200 and record["threads"] == 1 and record["library"].startswith("stable-baselines3")
    groups = load_groups(find_runs([str(tmp_path)]))
    seeds = groups[("gym:Hopper-v5", "sb3-sac")]
    assert sorted(s["seed"] for s in seeds) == [0, 1]
    assert all(s["steps"].tolist() == [100, 200] for s in seeds)
    with open(cell / "seed1" / "config.json") as f:
        config = json.load(f)
    assert config["agent"]["library"] == "stable-baselines3" and config["agent"]["learning_starts"] == 50
    # A rerun keeps finished seeds and starts a partial one again.
    os.remove(cell / "seed1" / "done")
    capsys.readouterr()
    assert sb3_sac_cells.main(args) == 0
    out = capsys.readouterr().out
    assert "seed 0: finished earlier, kept" in out and "seed 1: training 200 steps" in out
