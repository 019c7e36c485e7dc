"""`train(config)` end to end: files, resume after SIGKILL, signals, and bad input."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch

from launch.loggers.csv import read_rows
from launch.training import checkpoints
from launch.training.train import ConfigError, train
from tests.fakes import kill_at_checkpoint, smoke_config

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize(
    "agent,env",
    [
        ("sspg", "dmc:cartpole-swingup"),
        ("sac", "dmc:cartpole-swingup"),
        ("sspg", "gym:Hopper-v5"),
        ("sac", "gym:Hopper-v5"),
    ],
)
def test_train_writes_every_file_of_a_run(tmp_path, agent, env):
    summary = train(smoke_config(tmp_path, agent, env=env, num_steps=300))
    workdir = summary["workdir"]
    assert summary["steps"] == 300
    with open(os.path.join(workdir, "config.json")) as f:
        saved = json.load(f)
    assert saved["env"] == env and saved["agent"]["name"] == agent and saved["agent"]["alpha"] is not None
    train_rows = _rows(os.path.join(workdir, "metrics", "train.csv"))
    eval_rows = _rows(os.path.join(workdir, "metrics", "eval.csv"))
    learner_metrics = {"critic_loss", "actor_loss", "entropy", "alpha", "q", "log_std", "log_std_at_max", "mu_abs_max"}
    assert {"step", "episode", "episode_return", "episode_length", "steps_per_second", "wall_time"} <= set(
        train_rows[0]
    )
    assert learner_metrics <= set(train_rows[0])  # Whatever the learner reports, with no list to edit.
    assert list(eval_rows[0]) == ["step", "eval_return_mean", "eval_return_std", "eval_episodes", "wall_time"]
    assert int(train_rows[-1]["step"]) <= 300  # Rows are finished episodes; one may be in progress at 300.
    assert [int(r["step"]) for r in eval_rows] == [200, 300]
    assert float(train_rows[-1]["critic_loss"]) >= 0
    assert os.listdir(os.path.join(workdir, "metrics", "tensorboard"))
    latest = os.path.join(workdir, "checkpoints", "latest")
    assert os.path.basename(os.path.realpath(latest)) == "ckpt-300.pt"
    state = torch.load(latest, weights_only=True)
    assert {"agent", "config", "rng", "loop", "eval_env_rng"} <= set(state)


def _weights(workdir):
    state = torch.load(os.path.join(workdir, "checkpoints", "latest"), weights_only=True)
    return state["agent"]["learner"]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_killed_and_resumed_run_matches_an_uninterrupted_one(tmp_path):
    steps = 600  # Checkpoints every 200: killed after the one at 400, resumed for 200 updates.
    straight = train(smoke_config(tmp_path / "a", num_steps=steps))

    workdir = str(tmp_path / "b" / "run")
    cmd = [
        sys.executable,
        os.path.join(ROOT, "launch", "run.py"),
        f"--config={os.path.join(ROOT, 'configs', 'smoke.py')}",
        f"--config.num_steps={steps}",
        f"--config.workdir={workdir}",
        "--config.progress=False",
    ]
    kill_at_checkpoint(cmd, workdir, steps // 2)
    killed_at = int(os.path.basename(checkpoints.list_checkpoints(os.path.join(workdir, "checkpoints"))[-1])[5:-3])
    assert killed_at < steps

    resumed = train(smoke_config(tmp_path / "b", num_steps=steps))
    assert resumed["steps"] == steps
    eval_a = _rows(os.path.join(straight["workdir"], "metrics", "eval.csv"))
    eval_b = _rows(os.path.join(resumed["workdir"], "metrics", "eval.csv"))
    assert [(r["step"], r["eval_return_mean"]) for r in eval_a] == [(r["step"], r["eval_return_mean"]) for r in eval_b]
    a, b = _weights(straight["workdir"]), _weights(resumed["workdir"])
    for net in ("policy", "critic", "target_critic"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key]), f"{net}.{key} differs after resume"


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_sigterm_writes_a_final_checkpoint_and_exits_143(tmp_path):
    """Stopped, not finished: 143 (128 + SIGTERM), so a scheduler does not read the run as done."""
    workdir = str(tmp_path / "run")
    cmd = [
        sys.executable,
        os.path.join(ROOT, "launch", "run.py"),
        f"--config={os.path.join(ROOT, 'configs', 'smoke.py')}",
        "--config.num_steps=100000",
        f"--config.workdir={workdir}",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # Signalled once training is past the periodic checkpoint at step 200 (a training row past it is on
    # disk): a signal right after that checkpoint would stop the run at 200 and test nothing.
    train_csv = os.path.join(workdir, "metrics", "train.csv")
    seen, deadline = 0, time.time() + 120
    while time.time() < deadline and seen <= 200:
        if os.path.exists(train_csv):
            seen = max([int(float(r["step"])) for r in read_rows(train_csv)[1]], default=0)
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 143, out
    assert "Stopped by SIGTERM" in out and "Done:" not in out
    final = os.path.realpath(os.path.join(workdir, "checkpoints", "latest"))
    state = torch.load(final, weights_only=True)
    # Written where the run stopped: at or past every step it had logged, not the periodic one before.
    assert state["loop"]["total_steps"] == int(os.path.basename(final)[5:-3]) >= seen > 200


BAD_CONFIGS = [
    ({"num_steps": 0}, "num_steps"),
    ({"num_steps": -5}, "num_steps"),
    ({"agent.batch_size": 20_000}, "replay capacity"),
    ({"agent.name": "ppo"}, "Unknown agent.name"),
    ({"env": "dmc:walker-wlak"}, "dmc:walker-walk"),
    ({"env": "walker-walk"}, "family prefix"),
    ({"agent.name": "sac", "agent.num_action_samples": 4}, "a field of sspg"),
]


@pytest.mark.parametrize("overrides,fragment", BAD_CONFIGS)
def test_bad_configs_fail_before_training(tmp_path, overrides, fragment):
    with pytest.raises(ConfigError, match=fragment):
        train(smoke_config(tmp_path, **overrides))
    assert not os.path.exists(tmp_path / "run" / "checkpoints")


def test_workdir_of_another_run_is_refused(tmp_path):
    train(smoke_config(tmp_path, num_steps=100))
    with pytest.raises(ConfigError, match="another run's config"):
        train(smoke_config(tmp_path, num_steps=100, seed=7))


def test_rerun_with_more_steps_resumes(tmp_path):
    train(smoke_config(tmp_path, num_steps=200))
    summary = train(smoke_config(tmp_path, num_steps=400))
    assert summary["steps"] == 400
    steps = [int(r["step"]) for r in _rows(os.path.join(summary["workdir"], "metrics", "eval.csv"))]
    assert steps == [200, 400]


def test_a_run_of_an_earlier_default_resumes_with_its_own_values_and_a_set_field_must_match(tmp_path, capsys):
    """A workdir of SSPG's old default (alpha 0.2 fixed) resumes with it, not with today's learned alpha."""
    train(smoke_config(tmp_path, num_steps=200, **{"agent.alpha": 0.2, "agent.tune_alpha": False}))
    capsys.readouterr()
    summary = train(smoke_config(tmp_path, num_steps=400))  # Today's default learns alpha from 1.0.
    out = capsys.readouterr().out
    assert summary["steps"] == 400
    assert "Resuming with the run's own agent.alpha=0.2, agent.tune_alpha=False" in out
    saved = json.load(open(os.path.join(summary["workdir"], "config.json")))["agent"]
    assert (saved["alpha"], saved["tune_alpha"]) == (0.2, False)
    alphas = [float(r["alpha"]) for r in _rows(os.path.join(summary["workdir"], "metrics", "train.csv")) if r["alpha"]]
    assert alphas and all(a == pytest.approx(0.2) for a in alphas)
    with pytest.raises(ConfigError, match="agent.tune_alpha: False there, True now"):
        train(smoke_config(tmp_path, num_steps=600, **{"agent.tune_alpha": True}))


def test_a_relative_workdir_resumes_from_a_relative_checkpoint(tmp_path, monkeypatch, capsys):
    # A sweep's logs are committed: they must not name the machine's absolute paths.
    monkeypatch.chdir(tmp_path)
    config = smoke_config(tmp_path, num_steps=200)
    config.workdir = "run"
    train(config)
    config.num_steps = 400
    capsys.readouterr()
    summary = train(config)
    first = os.path.join("run", "checkpoints", "ckpt-200.pt")
    assert f"Resumed run from {first} at step 200." in capsys.readouterr().out
    assert summary["checkpoint"] == os.path.join("run", "checkpoints", "ckpt-400.pt")


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_corrupt_checkpoint_names_the_file_and_the_previous_one(tmp_path):
    summary = train(smoke_config(tmp_path, num_steps=400))
    latest = os.path.realpath(os.path.join(summary["workdir"], "checkpoints", "latest"))
    with open(latest, "r+b") as f:
        f.truncate(100)
    with pytest.raises(checkpoints.CheckpointError) as info:
        train(smoke_config(tmp_path, num_steps=600))
    message = str(info.value)
    assert latest in message and "corrupt" in message and "ckpt-200.pt" in message
    os.remove(latest)  # As the message says: then the previous checkpoint is used.
    assert train(smoke_config(tmp_path, num_steps=600))["steps"] == 600


def test_checkpoint_of_another_architecture_is_refused(tmp_path):
    summary = train(smoke_config(tmp_path, num_steps=200))
    with open(os.path.join(summary["workdir"], "config.json")) as f:
        saved = json.load(f)
    saved["agent"]["hidden"] = [64, 64]
    with open(os.path.join(summary["workdir"], "config.json"), "w") as f:
        json.dump(saved, f)
    with pytest.raises(checkpoints.CheckpointError, match=r"agent\.hidden: \[32, 32\] there, \[64, 64\] now"):
        train(smoke_config(tmp_path, num_steps=400, **{"agent.hidden": (64, 64)}))


def _run_cli(*overrides):
    cmd = [
        sys.executable,
        os.path.join(ROOT, "launch", "run.py"),
        f"--config={os.path.join(ROOT, 'configs', 'smoke.py')}",
    ]
    return subprocess.run(cmd + list(overrides), capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "override,fragment",
    [
        ("--config.agent.alhpa=0.1", "alpha"),
        ("--config.num_stepz=10", "num_stepz"),
        ("--config.num_steps=abc", "num_steps"),
        ("--config.num_steps=0", "num_steps must be a positive integer"),
    ],
)
def test_cli_bad_input_is_one_line_and_nonzero(override, fragment):
    done = _run_cli(override, "--config.workdir=/nonexistent-never-created")
    assert done.returncode != 0
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("error:") and fragment in lines[-1]
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize(
    "value,shown", [(0.0211, "0.0211"), (0.0, "0"), (23.08, "23.1"), (-5.43, "-5.43"), (823.4, "823"), (1234.6, "1235")]
)
def test_the_terminal_shows_returns_to_three_significant_figures(value, shown):
    from launch.loggers.terminal import significant

    assert significant(value) == shown  # 0.0211 printed as 0.0 looked like broken learning.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_show_prints_every_field_with_its_value_and_origin_and_trains_nothing(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "launch/run.py",
            "--config=configs/smoke.py:official",
            "--config.seed=3",
            "--config.agent.tau=0.01",
            f"--config.workdir={tmp_path / 'run'}",
            "--show",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    rows = {line.split()[0]: line.split(None, 2)[1:] for line in done.stdout.splitlines()}
    assert rows["seed"] == ["3", "flag"] and rows["agent.tau"] == ["0.01", "flag"]
    assert rows["agent.entropy_estimator"] == ["'gaussian'", "preset official"]
    assert rows["time_limit"] == ["50", "config file"] and rows["device"] == ["'cpu'", "default"]
    assert rows["agent.num_critics"] == ["2", "default (SSPGConfig)"]
    assert not (tmp_path / "run").exists()


def test_show_gives_what_an_unset_field_resolves_to_on_the_task():
    """`agent.target_entropy` None is -|A| x the scale on the task (walker: 6 actions); a None time limit the task's."""
    done = subprocess.run(
        [
            sys.executable,
            "launch/run.py",
            "--config=configs/walker.py:sac",
            "--config.agent.target_entropy_scale=0.5",
            "--show",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    rows = {line.split()[0]: line for line in done.stdout.splitlines()}
    assert "None (resolves to -3: -0.5 x |A| = 6 on dmc:walker-walk)" in rows["agent.target_entropy"]
    assert "None (the task's own: 1000 steps)" in rows["time_limit"]
