"""Videos of a smoke checkpoint with both GL backends, and plots of fake runs."""

import os
import re
import subprocess
import sys

import numpy as np
import pytest

from configs import smoke
from launch.training.train import train
from tests.fakes import fake_run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def smoke_runs(tmp_path_factory):
    """A tiny trained checkpoint on a dm_control and a Gymnasium task."""
    runs = {}
    for env in ("dmc:cartpole-swingup", "gym:Hopper-v5", "gym:Pendulum-v1"):
        config = smoke.get_config()
        config.env = env
        config.num_steps = 200
        config.progress = False
        config.workdir = str(tmp_path_factory.mktemp("run") / env.replace(":", "_"))
        runs[env] = train(config)["workdir"]
    return runs


def _render(*args, gl):
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["MUJOCO_GL"] = gl
    cmd = [sys.executable, os.path.join(ROOT, "eval", "render.py"), *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("gl", ["egl", "osmesa"])
@pytest.mark.parametrize("env", ["dmc:cartpole-swingup", "gym:Hopper-v5"])
def test_render_writes_an_mp4_of_real_frames(smoke_runs, tmp_path, env, gl):
    import imageio.v3 as iio

    out = tmp_path / "video.mp4"
    done = _render(
        "--ckpt", smoke_runs[env], "--max-steps", "29", "--width", "160", "--height", "120", "--out", str(out), gl=gl
    )
    assert done.returncode == 0, done.stderr
    assert f"MUJOCO_GL={gl}" in done.stdout and "episode 0: return" in done.stdout and str(out) in done.stdout
    # The policy may end a Hopper episode (unhealthy) before --max-steps.
    steps = int(re.search(r"episode 0: return \S+ in (\d+) steps", done.stdout).group(1))
    assert 5 <= steps <= 29 and (steps == 29 or env.startswith("gym"))
    frames = iio.imread(out)
    assert frames.shape == (steps + 1, 120, 160, 3)  # The first frame and one per control step.
    assert frames.std() > 5  # Not blank.
    assert np.abs(np.diff(frames.astype(np.float32), axis=0)).mean() > 0  # Not all identical.
    fps = iio.immeta(out)["fps"]
    assert fps == pytest.approx(100.0 if env.startswith("dmc") else 125.0)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_render_defaults_to_the_run_videos_folder(smoke_runs):
    done = _render(
        "--ckpt", smoke_runs["dmc:cartpole-swingup"], "--max-steps", "3", "--width", "64", "--height", "48", gl="egl"
    )
    assert done.returncode == 0, done.stderr
    assert os.path.exists(os.path.join(smoke_runs["dmc:cartpole-swingup"], "videos", "ckpt-200-seed0.mp4"))


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["--ckpt", "/no/such/run"], "does not exist"),
        (["--ckpt", ROOT], "holds no run"),
    ],
)
def test_render_bad_checkpoint_paths(args, fragment):
    done = _render(*args, gl="egl")
    assert done.returncode == 2 and fragment in done.stderr and "Traceback" not in done.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_render_corrupt_checkpoint_and_unwritable_output(smoke_runs, tmp_path):
    bad = tmp_path / "ckpt-5.pt"
    bad.write_bytes(b"not a checkpoint")
    done = _render("--ckpt", str(bad), gl="egl")
    assert done.returncode == 2 and str(bad) in done.stderr and "corrupt" in done.stderr
    blocker = tmp_path / "file"
    blocker.write_text("")
    done = _render("--ckpt", smoke_runs["gym:Hopper-v5"], "--out", str(blocker / "v.mp4"), gl="egl")
    assert done.returncode == 2 and "Cannot create the folder" in done.stderr and "Rendering with" not in done.stdout


def test_plot_writes_a_png_and_a_table_with_the_right_numbers(tmp_path, capsys, monkeypatch):
    import matplotlib.axes

    from eval import plot

    labels = []
    draw = matplotlib.axes.Axes.plot
    monkeypatch.setattr(
        matplotlib.axes.Axes, "plot", lambda ax, *a, **kw: labels.append(kw.get("label")) or draw(ax, *a, **kw)
    )

    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [10, 50, 90])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 1, [20, 70, 70])
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [5, 6, 7])
    fake_run(tmp_path, "gym:Hopper-v5", "sac", 0, [1, 2, 3])
    out = tmp_path / "out" / "curves.png"
    assert plot.main([str(tmp_path), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (tmp_path / "out" / "curves.md").read_text()
    assert "| dmc:walker-walk | sspg | 2 | 3000 | 80.0 ± 14.1 | 80.0 |" in table  # Sample std of 70 and 90.
    assert "| dmc:walker-walk | sac | 1 | 3000 | 7.0 ± 0.0 | 7.0 |" in table
    assert "| gym:Hopper-v5 | sac | 1 | 3000 | 3.0 ± 0.0 | 3.0 |" in table
    assert sorted(labels) == ["sac (n=1 seeds)", "sac (n=1 seeds)", "sspg (n=2 seeds)"]  # The table's labels.
    assert "left out" not in capsys.readouterr().out


def test_plot_says_which_runs_it_left_out_and_why(tmp_path, capsys):
    from eval import plot

    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [10, 50])
    waiting = fake_run(tmp_path, "dmc:walker-walk", "sspg", 1, [])  # Started, not yet at its first evaluation.
    assert plot.main([str(tmp_path), "--out", str(tmp_path / "c.png")]) == 0
    out = capsys.readouterr().out
    assert f"note: left out 1 run(s) with no evaluation yet (before their first eval_every): {waiting}" in out


def test_plot_refuses_a_folder_without_runs(tmp_path, capsys):
    from eval import plot

    assert plot.main([str(tmp_path)]) == 2
    assert "holds no run" in capsys.readouterr().err


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_training_saves_evaluation_videos_every_n_steps(tmp_path):
    import imageio.v3 as iio

    config = smoke.get_config()
    config.num_steps = 200
    config.video_every = 100
    config.video_size = (48, 64)
    config.progress = False
    config.workdir = str(tmp_path / "run")
    workdir = train(config)["workdir"]
    videos = sorted(os.listdir(os.path.join(workdir, "videos")))
    assert videos == ["step-100.mp4", "step-200.mp4"]
    frames = iio.imread(os.path.join(workdir, "videos", "step-100.mp4"))
    assert frames.shape == (51, 48, 64, 3)  # One 50-step evaluation episode.


def test_render_names_the_packages_when_no_gl_backend_works(smoke_runs):
    done = _render("--ckpt", smoke_runs["dmc:cartpole-swingup"], gl="no-such-backend")
    assert done.returncode == 2
    for fragment in ("MUJOCO_GL=no-such-backend", "apt-get install", "libosmesa6"):
        assert fragment in done.stderr


@pytest.mark.parametrize(
    "name,variant,label",
    [
        ("sspg", "", "sspg"),  # An agent's defaults.
        ("sspg", "official", "sspg:official"),  # A preset.
        ("sspg", "tanh-gaussian", "sspg:tanh-gaussian"),  # A user's label.
        ("sspg", "sspg-fixed", "sspg-fixed"),  # A sweep arm named after its agent.
        ("sac", "sac-fixed", "sac-fixed"),
        ("sac", "sspg-fixed", "sac:sspg-fixed"),  # Another agent's name does not pass for this one's.
        ("mypkg.tqc:TQCConfig", "tqc", "tqc"),  # An outside agent's sweep arm: as its user named it.
        ("mypkg.tqc:TQCConfig", "", "mypkg.tqc:TQCConfig"),  # A run of it: as it was given.
    ],
)
def test_runs_are_labelled_by_agent_preset_or_arm(name, variant, label):
    from eval.plot import agent_label

    assert agent_label({"agent": {"name": name}, "variant": variant}) == label


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_classic_control_task_trains_and_renders_through_its_own_drawing(smoke_runs, tmp_path):
    """gym:Pendulum-v1 is drawn by pygame (`render_mode="rgb_array"`), scaled to the size asked for."""
    import imageio.v3 as iio

    out = tmp_path / "pendulum.mp4"
    args = ["--ckpt", smoke_runs["gym:Pendulum-v1"], "--max-steps", "9", "--width", "96", "--height", "64"]
    done = _render(*args, "--out", str(out), gl="egl")
    assert done.returncode == 0, done.stderr
    frames = iio.imread(out)
    assert frames.shape == (10, 64, 96, 3) and frames.std() > 5
    assert iio.immeta(out)["fps"] == pytest.approx(30.0)  # Pendulum's own render_fps.
    camera = _render(*args, "--camera", "0", "--out", str(tmp_path / "c.mp4"), gl="egl")
    lines = camera.stderr.strip().splitlines()
    assert camera.returncode == 2 and len(lines) == 1 and "has no cameras to choose" in lines[0], camera.stderr
