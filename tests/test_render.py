"""`eval/render.py`: bad input in one line, cameras, checkpoints it cannot use, and no partial video left behind."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch

from launch.training import checkpoints
from launch.training.train import train
from tests.cli import RENDER, cli, one_line_error, render_cli, started_until, wait_or_kill
from tests.fakes import checkpointed_run, save_edited_checkpoint, smoke_config

BAD_RENDER_INPUT = [
    (["--episodes", "0"], "--episodes must be >= 1"),
    (["--episodes", "-2"], "--episodes must be >= 1"),
    (["--width", "0", "--height", "0"], "even and positive"),
    (["--width", "65", "--height", "48"], "even and positive"),
    (["--width", "100000", "--height", "48"], "at most"),
    (["--camera", "nosuch"], "no camera named 'nosuch'; its cameras are -1 (free), 0 (fixed), 1 (lookatcart)"),
    (["--camera", "9"], "no camera 9"),
    (["--camera", "-2"], "no camera -2"),
]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("args,fragment", BAD_RENDER_INPUT)
def test_bad_render_input_is_one_line_and_writes_nothing(smoke_ckpt, tmp_path, args, fragment):
    out = tmp_path / "v.mp4"
    one_line_error(render_cli("--ckpt", smoke_ckpt, "--out", str(out), *args), fragment)
    assert not out.exists()


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_render_takes_the_free_camera_as_minus_one(smoke_ckpt, tmp_path):
    out = tmp_path / "v.mp4"
    done = render_cli(
        "--ckpt", smoke_ckpt, "--out", str(out), "--camera", "-1", "--max-steps", "3", "--width", "64", "--height", "48"
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_render_refuses_a_fifo_and_a_checkpoint_whose_task_is_gone(smoke_ckpt, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    one_line_error(render_cli("--ckpt", str(fifo)), "not a regular file")
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    config = json.loads(state["config"])
    config["env"] = "dmc:gone_domain-task"  # A custom task module deleted since.
    state["config"] = json.dumps(config)
    gone = tmp_path / "ckpt-100.pt"
    save_edited_checkpoint(state, gone)
    one_line_error(render_cli("--ckpt", str(gone), "--out", str(tmp_path / "v.mp4")), "task cannot be made here")


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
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
    done = cli(RENDER, "--ckpt", path, "--out", str(tmp_path / "v.mp4"))
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "policy weights do not fit the networks its saved agent config describes" in lines[0], lines[0]
    assert "size mismatch" in lines[0]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("how", ["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_stopped_render_leaves_no_partial_video(tmp_path, how):
    import os

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = checkpointed_run(tmp_path, steps=200)
    out = tmp_path / "v.mp4"
    # Far more frames than the render reaches before the signal: ffmpeg holds back what it encodes (the file
    # stays small for most of a short render), so waiting on its size raced the render's end.
    args = [sys.executable, "eval/render.py", "--ckpt", str(run), "--out", str(out), "--episodes", "1000"]
    partials = lambda: sorted(p.name for p in tmp_path.glob(".v.mp4.partial*"))  # noqa: E731
    proc = started_until(args, root, partials)
    time.sleep(1.0)  # Frames under way.
    assert proc.poll() is None, "the render ended before the signal: give it more episodes"
    assert partials() == [f".v.mp4.partial-{proc.pid}.mp4"]  # Named for its writer.
    proc.send_signal(getattr(signal, how))
    _, err = wait_or_kill(proc, 120)
    assert not out.exists()  # Neither a 48-byte stub nor a partial video under the final name.
    if how != "SIGKILL":  # Stopped, not killed: it ends its encoder and removes its own temporary file.
        lines = [line for line in err.splitlines() if line.strip() and "Rendering" not in line]
        said = "Interrupted" if how == "SIGINT" else f"Stopped by {how}"
        assert proc.returncode == 128 + getattr(signal, how), err
        assert lines == [f"{said}: no video written ({out} is left as it was)."], err
        assert not partials()
        return
    # Killed: nothing could clean up; the next video to that path removes what the dead writer left.
    time.sleep(1.0)  # Its ffmpeg, reading a pipe whose writer is gone, finishes its file and exits.
    again = cli(RENDER, "--ckpt", str(run), "--out", str(out), "--episodes", "1")
    assert again.returncode == 0, again.stderr
    assert out.exists() and not partials(), partials()


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_render_names_what_is_there_for_a_missing_checkpoint_a_csv_and_an_arms_folder(tmp_path):
    run = checkpointed_run(tmp_path, steps=400)
    missing = cli("eval/render.py", "--ckpt", str(run / "checkpoints" / "ckpt-999.pt"))
    assert "does not exist;" in missing.stderr and "holds ckpt-200.pt, ckpt-400.pt" in missing.stderr
    (tmp_path / "eval.csv").write_text("step,eval_return_mean\n1,2\n")
    csv = cli("eval/render.py", "--ckpt", str(tmp_path / "eval.csv"))
    assert "is not a checkpoint" in csv.stderr and "corrupt" not in csv.stderr
    arm = tmp_path / "sweep" / "dmc_cartpole-swingup" / "sac"
    for seed in ("seed0", "seed1"):
        (arm / seed).mkdir(parents=True)
    listed = cli("eval/render.py", "--ckpt", str(arm))
    assert "holds no run: it holds seed0, seed1, give one of them" in listed.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_an_osmesa_render_ends_without_atexit_noise(tmp_path):
    import os

    run = checkpointed_run(tmp_path, steps=200)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = [sys.executable, "eval/render.py", "--ckpt", str(run), "--max-steps", "5", "--out", str(tmp_path / "v.mp4")]
    done = subprocess.run(
        args, cwd=root, env={**os.environ, "MUJOCO_GL": "osmesa"}, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert "Exception ignored" not in done.stderr and "cannot schedule new futures" not in done.stderr, done.stderr
