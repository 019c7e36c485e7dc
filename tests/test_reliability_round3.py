"""Reliability, round 3: damaged checkpoints caught, seeds never counted twice, resumes that say when they are inexact.

Each test is a case of the round's table; each fails without its fix.
"""

import os
import signal
import subprocess
import sys
import time
import zipfile

import pytest
import torch

from launch.training import checkpoints
from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.fakes import fake_run, save_edited_checkpoint, smoke_config, smoke_run_with_a_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN = os.path.join(ROOT, "launch", "run.py")
TABLE = os.path.join(ROOT, "eval", "table.py")
RENDER = os.path.join(ROOT, "eval", "render.py")


def _cli(*args, timeout=600):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def _flip_a_bit_in_a_tensor(path: str) -> None:
    """Flips one bit in the middle of the largest tensor's bytes inside a checkpoint's zip (no CRC is updated)."""
    with zipfile.ZipFile(path) as zf:
        info = max((i for i in zf.infolist() if "/data/" in i.filename), key=lambda i: i.file_size)
    with open(path, "r+b") as f:
        f.seek(info.header_offset + 26)
        name_len, extra_len = (int.from_bytes(f.read(2), "little") for _ in range(2))
        where = info.header_offset + 30 + name_len + extra_len + info.file_size // 2
        f.seek(where)
        byte = f.read(1)[0]
        f.seek(where)
        f.write(bytes([byte ^ 0x10]))


# --- Damaged checkpoints ------------------------------------------------------------------------


def test_a_flipped_bit_in_a_stored_tensor_is_refused_naming_the_file_and_the_previous_one(tmp_path):
    cfg = smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200)
    train(cfg)
    run = tmp_path / "run"
    older, newest = checkpoints.list_checkpoints(str(run / "checkpoints"))
    _flip_a_bit_in_a_tensor(newest)
    with pytest.raises(checkpoints.CheckpointError) as caught:
        checkpoints.load(newest)
    message = str(caught.value)
    assert f"Checkpoint {newest} is damaged" in message and "checksum" in message, message
    assert f"The previous complete checkpoint is {older}: delete {newest} to resume from it." in message
    checkpoints.load(older)  # The one before it is whole.
    # Resuming and rendering read it through `load`: both are the same one line, nothing resumes.
    resumed = _cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=600")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1 and "is damaged" in err[0], resumed.stderr
    rendered = _cli(RENDER, "--ckpt", str(run), "--out", str(tmp_path / "v.mp4"), "--episodes", "1")
    err = [line for line in rendered.stderr.splitlines() if line.strip()]
    assert rendered.returncode != 0 and len(err) == 1 and "is damaged" in err[0], rendered.stderr


# --- Seeds counted once -------------------------------------------------------------------------


def test_the_table_refuses_a_seed_given_twice_naming_both_runs(tmp_path):
    fake_run(tmp_path / "a", "dmc:cartpole-swingup", "sac", 0, [1.0, 2.0])
    fake_run(tmp_path / "a", "dmc:cartpole-swingup", "sac", 1, [1.0, 3.0])
    for folders in ([tmp_path / "a", tmp_path / "a"], [tmp_path / "a", tmp_path / "copy"]):
        if not (tmp_path / "copy").exists():
            import shutil

            shutil.copytree(tmp_path / "a", tmp_path / "copy")
        done = _cli(TABLE, *map(str, folders), "--out", str(tmp_path / "t"))
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert "dmc:cartpole-swingup sac seed 0" in lines[0] and "twice" in lines[0], lines[0]


# --- Resumes that cannot be exact say so --------------------------------------------------------


def test_a_resume_with_another_thread_count_says_it_is_not_bit_for_bit(tmp_path, capsys):
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200, threads=1))
    capsys.readouterr()
    train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200, threads=2))
    out = capsys.readouterr().out
    assert "Resuming with threads=2 (was 1): the run goes on, but not bit for bit" in out, out


def test_threads_beyond_the_machines_cores_are_warned_and_the_callers_count_is_restored(tmp_path, capsys):
    before, many = torch.get_num_threads(), (os.cpu_count() or 1) + 1
    train(smoke_config(tmp_path, num_steps=200, eval_every=200, checkpoint_every=200, threads=many))
    out = capsys.readouterr().out
    assert f"warning: threads={many} is more than this machine's {os.cpu_count()} CPU cores" in out, out
    # Left at `many`, every later test in this process would run oversubscribed (one ran 100x slower so).
    assert torch.get_num_threads() == before


# --- Stops that stop --------------------------------------------------------------------------


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stop_during_an_evaluation_ends_it_checkpoints_and_exits_non_zero(tmp_path, sig, code):
    """An evaluation of many episodes is abandoned within a step of the signal, not finished first; the
    resumed run redoes it at the step it was due, as the run never stopped would have."""
    workdir = tmp_path / "run"
    cmd = [RUN, "--config=configs/smoke.py", f"--config.workdir={workdir}", "--config.progress=False"]
    cmd += ["--config.num_steps=400", "--config.eval_every=200", "--config.eval_episodes=600"]
    proc = subprocess.Popen([sys.executable, *cmd], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Step 200's evaluation (600 episodes of 50 steps, seconds) starts once the training rows of step 200 are written.
    train_csv = workdir / "metrics" / "train.csv"
    deadline = time.time() + 300
    while time.time() < deadline and not (train_csv.exists() and "\n200," in train_csv.read_text()):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(sig)
    start = time.time()
    out, err = proc.communicate(timeout=300)
    assert time.time() - start < 30, "the evaluation ran on after the signal"
    assert proc.returncode == code, out + err
    assert f"Stopped by {sig.name} at step 200" in out and "Done:" not in out, out
    assert (
        not (workdir / "metrics" / "eval.csv").exists()
        or "\n200," not in (workdir / "metrics" / "eval.csv").read_text()
    )
    # Resumed: step 200's evaluation is done first, at step 200 (no row was written for the abandoned one).
    again = _cli(*cmd)
    assert again.returncode == 0, again.stdout + again.stderr
    # The abandoned evaluation was never written, so nothing of the history is missing: no warning says so.
    assert "was lost" not in again.stdout + again.stderr, again.stdout + again.stderr
    steps = [line.split(",")[0] for line in (workdir / "metrics" / "eval.csv").read_text().splitlines()[1:]]
    assert steps == ["200", "400"], steps


# --- Reruns that write nothing ------------------------------------------------------------------


def test_a_rerun_of_a_finished_run_adds_no_row_and_a_smaller_num_steps_is_refused(tmp_path):
    settings = {"num_steps": 300, "eval_every": 200, "checkpoint_every": 200}  # The last evaluation off the grid.
    train(smoke_config(tmp_path, **settings))
    eval_csv = tmp_path / "run" / "metrics" / "eval.csv"
    before = eval_csv.read_text()
    for _ in range(2):
        train(smoke_config(tmp_path, **settings))
    assert eval_csv.read_text() == before
    config = (tmp_path / "run" / "config.json").read_text()
    with pytest.raises(ConfigError, match="has trained 300 steps, more than num_steps=200"):
        train(smoke_config(tmp_path, **{**settings, "num_steps": 200}))
    assert (tmp_path / "run" / "config.json").read_text() == config


# --- Sweeps -------------------------------------------------------------------------------------


def _sweep_cli(tmp_path, body: str):
    path = tmp_path / "sweep.py"
    path.write_text(
        "from ml_collections import config_dict\n\n\ndef get_config():\n    sweep = config_dict.ConfigDict()\n"
        "    sweep.base = 'configs/smoke.py'\n    sweep.envs = ('dmc:cartpole-swingup',)\n"
        f"    sweep.seeds = (0, 1)\n{body}    return sweep\n"
    )
    return _cli(os.path.join(ROOT, "launch", "sweep.py"), f"--sweep={path}", f"--dir={tmp_path / 'out'}")


@pytest.mark.parametrize(
    "body,fragment",
    [
        (
            "    sweep.arms = {'fixed': {'config': 'sspg', 'overrides': {}},\n"
            "                  'fixed': {'config': 'sac', 'overrides': {}}}\n",
            "'fixed' is a key twice in one dict (lines 9 and 10)",
        ),
        ("    sweep.agents = ('sspg',)\n    sweep.overrides = {'num_seeds': 2}\n", "sweep override 'num_seeds'"),
        ("    sweep.agents = ('sspg',)\n    sweep.overrides = {'seeds': (3, 4)}\n", "sweep override 'seeds'"),
    ],
)
def test_sweeps_that_would_lose_an_arm_or_count_a_seed_twice_are_one_line(tmp_path, body, fragment):
    done = _sweep_cli(tmp_path, body)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert fragment in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


# --- One line for what a user gave ----------------------------------------------------------------


def test_a_config_or_sweep_file_whose_get_config_raises_is_one_line_naming_it(tmp_path):
    broken = tmp_path / "broken.py"
    broken.write_text("def get_config(variant=None):\n    raise RuntimeError('broken on purpose')\n")
    for entry, flag in (("run.py", "config"), ("sweep.py", "sweep")):
        args = [os.path.join(ROOT, "launch", entry), f"--{flag}={broken}"]
        done = _cli(*args, *([f"--dir={tmp_path / 'out'}"] if flag == "sweep" else []))
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert lines[0] == f"error: bad {flag} ({broken}): RuntimeError: broken on purpose", lines[0]


def test_rendering_a_checkpoint_whose_weights_do_not_fit_its_config_is_one_line(tmp_path):
    import json

    import torch

    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200))
    (path,) = checkpoints.list_checkpoints(str(tmp_path / "run" / "checkpoints"))
    state = torch.load(path, weights_only=True)
    config = json.loads(state["config"])
    config["agent"]["hidden"] = [48, 48]  # The weights are 32 wide.
    state["config"] = json.dumps(config)
    save_edited_checkpoint(state, path)
    done = _cli(RENDER, "--ckpt", path, "--out", str(tmp_path / "v.mp4"))
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "policy weights do not fit the networks its saved agent config describes" in lines[0], lines[0]
    assert "size mismatch" in lines[0]


def test_a_single_run_on_a_groups_seed_folder_is_refused(tmp_path):
    group = tmp_path / "run"
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200, seeds=(0, 1)))
    with pytest.raises(ConfigError, match=f"{group / 'seed0'} is a seed's folder of the group trained in {group}"):
        train(smoke_config(tmp_path, num_steps=400, workdir=str(group / "seed0")))
    assert not (group / "seed0" / "checkpoints").exists()


def test_metrics_deleted_under_a_run_stop_it_with_one_line(tmp_path):
    import shutil

    workdir = tmp_path / "run"
    proc = smoke_run_with_a_checkpoint(ROOT, workdir)
    saved = checkpoints.list_checkpoints(str(workdir / "checkpoints"))
    shutil.rmtree(workdir / "metrics")
    _, err = proc.communicate(timeout=300)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert "metrics vanished while the run trained" in lines[0], lines[0]
    assert checkpoints.list_checkpoints(str(workdir / "checkpoints"))[-1] in saved or len(saved) == 0


def test_a_group_too_large_for_the_machines_memory_is_refused_before_it_allocates(tmp_path):
    fits = r"num_seeds=1000 needs about [\d.]+ GiB \([\d.]+ GiB of replay .* agent.replay_size=1000000"
    with pytest.raises(ConfigError, match=fits):
        train(smoke_config(tmp_path, num_steps=1_000_000, num_seeds=1000, **{"agent.replay_size": 1_000_000}))


def test_the_replays_memory_estimate_is_what_it_allocates():
    from agents.replay import ReplayBuffer

    replay = ReplayBuffer(500, 7, 3, seeds=(0, 1, 2))
    assert ReplayBuffer.bytes_for(500, 7, 3, 3) == replay.nbytes
