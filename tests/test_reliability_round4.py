"""Reliability, round 4: bad input to the results tools gets one line and leaves the last page in place; a table says
what its numbers are where they could mislead."""

import json

import numpy as np
import pytest

from eval import table
from eval.plot import find_runs, load_groups
from eval.results import figures, tables
from eval.results.reference import load_reference
from tests.fakes import fake_run


def _runs(root, seeds: int = 5):
    for agent, base in (("sspg", 900), ("sac", 100)):
        for seed in range(seeds):
            fake_run(root, "dmc:a-run", agent, seed, [base / 2 + seed, base + seed])
    return root


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--steps", "-5"], "--steps -5: a step budget is a positive number of steps"),
        (["--steps", "0"], "--steps 0: a step budget is a positive number of steps"),
        (["--steps", "1500"], "--steps 1500: no run evaluated at that step (they evaluate at 1000, 2000)"),
    ],
)
def test_a_bad_step_budget_is_one_line_and_leaves_the_last_table(tmp_path, capsys, flags, message):
    runs = _runs(tmp_path / "runs")
    out = tmp_path / "r"
    assert table.main([str(runs), "--out", str(out)]) == 0
    before = (tmp_path / "r.md").read_text()
    capsys.readouterr()
    assert table.main([str(runs), *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {message}") and "\n" not in err
    assert (tmp_path / "r.md").read_text() == before  # Not overwritten with an empty table.


@pytest.mark.parametrize("content", ['{"scores": {"dmc:a-run": 1}}', "[1, 2, 3]", '{"about": "only words"}'])
def test_a_json_that_is_not_a_reference_set_is_refused_not_ignored(tmp_path, capsys, content):
    runs = _runs(tmp_path / "runs")
    (tmp_path / "ref.json").write_text(content)
    assert table.main([str(runs), "--reference", str(tmp_path / "ref.json"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "is not a reference file" in err and "expected" in err


def test_a_two_seed_interval_says_it_spans_its_two_values(tmp_path):
    groups = load_groups(find_runs([str(_runs(tmp_path / "runs", seeds=2))]))
    text = tables.tables(groups, [2000])
    assert "| sspg | 2 (the interval spans its 2 seeds' values) |" in text


def test_a_reference_at_another_budget_is_named_not_dropped(tmp_path):
    runs = _runs(tmp_path / "runs")
    ref = {"published": [{"agent": "SAC", "source": "a CSV", "step": 300000, "scores": {"dmc:a-run": 700}}]}
    (tmp_path / "ref.json").write_text(json.dumps(ref))
    text = tables.tables(load_groups(find_runs([str(runs)])), [2000], load_reference(str(tmp_path / "ref.json")))
    assert "Reference figures at budgets these tables do not show (pass `--steps` to see them): SAC at 300000." in text


def test_the_figure_says_what_its_band_is(tmp_path):
    fig = figures.draw(load_groups(find_runs([str(_runs(tmp_path / "runs"))])))
    assert fig.legends[0].get_title().get_text() == "line: mean over seeds; band: its 95% bootstrap interval"


def test_a_small_difference_keeps_a_decimal(tmp_path):
    from eval.results.verdicts import Verdict

    assert Verdict(0.6, -26.5, 28.3, 83.1).shown() == "+0.6 [-26.5, +28.3]"
    assert Verdict(-33.3, -116.8, 64.6, 30.2).shown() == "-33 [-117, +65]"


# --- Checksums that cannot be switched off; checkpoints from the run's own folder only -------------------------

RUN = "launch/run.py"


def _checkpointed(tmp_path, steps=400):
    from launch.training.train import train
    from tests.fakes import smoke_config

    train(smoke_config(tmp_path, num_steps=steps, checkpoint_every=200, eval_every=200))
    return tmp_path / "run"


def _cli(*args):
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return subprocess.run([sys.executable, *args], cwd=root, capture_output=True, text=True, timeout=300)


def test_a_damaged_weight_with_its_checksums_key_renamed_is_refused(tmp_path):
    """The round's attack: one bit in a tensor, and `checksums` renamed `checksumr`, so that no check would run."""
    import torch

    from launch.training import checkpoints

    run = _checkpointed(tmp_path)
    older, newest = checkpoints.list_checkpoints(str(run / "checkpoints"))
    state = torch.load(newest, weights_only=True)
    state["checksumr"] = state.pop(checkpoints.CHECKSUMS)
    weight = next(v for v in state["agent"]["learner"]["policy"].values() if isinstance(v, torch.Tensor))
    weight.view(-1).view(torch.int32)[0] ^= 1 << 3  # One flipped bit: still a finite weight.
    torch.save(state, newest)
    with pytest.raises(checkpoints.CheckpointError) as caught:
        checkpoints.load(newest)
    message = str(caught.value)
    assert "is damaged: its 'checksums' entry, which is missing or unreadable" in message, message
    assert f"The previous complete checkpoint is {older}" in message
    resumed = _cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=600")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1 and "is damaged" in err[0], resumed.stderr


@pytest.mark.parametrize("how", ["absolute", "relative"])
def test_latest_pointing_outside_the_runs_own_checkpoints_is_refused(tmp_path, how):
    import os

    from launch.training import checkpoints

    other = _checkpointed(tmp_path / "other", steps=600)
    run = _checkpointed(tmp_path / "mine", steps=400)
    foreign = checkpoints.list_checkpoints(str(other / "checkpoints"))[-1]
    target = foreign if how == "absolute" else os.path.relpath(foreign, run / "checkpoints")
    latest = run / "checkpoints" / checkpoints.LATEST
    latest.unlink()
    latest.symlink_to(target)
    resumed = _cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=800")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1, resumed.stderr
    assert f"points at {target}, which is not a checkpoint of" in err[0] and "resumes only from its own" in err[0]
    assert "ckpt-400.pt" in err[0]  # The fix names the run's own newest.


def test_latest_as_a_folder_names_the_checkpoints_that_exist(tmp_path):
    from launch.training import checkpoints

    run = _checkpointed(tmp_path)
    latest = run / "checkpoints" / checkpoints.LATEST
    latest.unlink()
    latest.mkdir()
    with pytest.raises(
        checkpoints.CheckpointError,
        match="is a folder, not a link to a checkpoint: remove .* to resume from the newest, .*ckpt-400.pt",
    ):
        checkpoints.load(str(run))


# --- train.py's own modules: the memory estimate, the door, the history, the signals ----------------------------


def test_a_huge_num_seeds_is_refused_before_its_environments_are_built(tmp_path):
    """A small replay fits; 100,000 seeds' environments and networks do not: counted from the first seed."""
    import time

    from launch.training.resolve import ConfigError
    from launch.training.train import train
    from tests.fakes import smoke_config

    start = time.perf_counter()
    with pytest.raises(ConfigError, match=r"num_seeds=100000 needs about [\d.]+ GiB .* MiB a seed for its two env"):
        train(smoke_config(tmp_path, num_steps=1000, num_seeds=100_000, **{"agent.replay_size": 1000}))
    assert time.perf_counter() - start < 60  # One seed's environments built, not 100,000.


def _patched_step(monkeypatch, bad, after: int):
    """The DMC training task's step returns `bad(obs, reward)` from its `after`-th call on."""
    from environments.dmc import DMCEnvironment

    original, calls, training = DMCEnvironment._step_task, [0], []

    def step(self, action):
        obs, reward, terminated, truncated = original(self, action)
        training[:] = training or [self]  # The training environment steps first; evaluation's are not counted.
        calls[0] += self is training[0]
        if self is training[0] and calls[0] >= after:
            obs, reward = bad(obs, reward)
        return obs, reward, terminated, truncated

    monkeypatch.setattr(DMCEnvironment, "_step_task", step)


@pytest.mark.parametrize(
    "bad, after, said",
    [
        (lambda o, r: (o, float("nan")), 50, "there is no earlier checkpoint to keep"),
        (lambda o, r: (o, float("nan")), 250, "the last good one, .*ckpt-200.pt, is kept"),
        (lambda o, r: (np.concatenate([o, o[:1]]), r), 50, r"observation of shape \(6,\) .* spec says \(5,\)"),
    ],
)
def test_a_bad_step_at_the_door_says_whether_a_checkpoint_is_kept(tmp_path, monkeypatch, bad, after, said):
    from launch.training.guard import NonFiniteError
    from launch.training.train import train
    from tests.fakes import smoke_config

    _patched_step(monkeypatch, bad, after)
    with pytest.raises(NonFiniteError, match=said):
        train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200))


@pytest.mark.parametrize(
    "damage, said",
    [
        (
            lambda m: __import__("shutil").rmtree(m),
            ["eval.csv has no rows for steps 200 to 400", "train.csv has no rows"],
        ),
        (lambda m: (m / "train.csv").write_text(""), ["train.csv has no rows, though the checkpoint is at step 400"]),
    ],
)
def test_history_lost_between_runs_is_said_on_resume(tmp_path, capsys, damage, said):
    from launch.training.train import train
    from tests.fakes import smoke_config

    run = _checkpointed(tmp_path)
    damage(run / "metrics")
    capsys.readouterr()
    train(smoke_config(tmp_path, num_steps=600, checkpoint_every=200, eval_every=200))
    out = capsys.readouterr().out
    for line in said:
        assert line in out, out


def test_a_metrics_file_with_a_foreign_header_is_refused_not_merged(tmp_path):
    from launch.loggers.csv import ForeignMetricsFile
    from launch.training.train import train
    from tests.fakes import smoke_config

    run = _checkpointed(tmp_path)
    (run / "metrics" / "eval.csv").write_text("garbage;header\n1;2\n")
    with pytest.raises(ForeignMetricsFile, match="does not begin with a metrics header .* move it aside"):
        train(smoke_config(tmp_path, num_steps=600, checkpoint_every=200, eval_every=200))
    assert (run / "metrics" / "eval.csv").read_text() == "garbage;header\n1;2\n"  # Nothing merged into it.


def test_a_checkpoints_path_that_is_a_file_is_refused_at_the_start(tmp_path):
    from launch.training.resolve import ConfigError
    from launch.training.train import train
    from tests.fakes import smoke_config

    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "checkpoints").write_text("not a folder")
    with pytest.raises(ConfigError, match="checkpoints is a file, not a folder"):
        train(smoke_config(tmp_path, num_steps=400))


def test_sighup_stops_a_run_with_a_checkpoint(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = tmp_path / "run"
    args = [sys.executable, RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=100000"]
    proc = subprocess.Popen(args, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (run / "metrics" / "train.csv").exists() and time.time() < deadline:
        time.sleep(0.5)
    time.sleep(2)
    proc.send_signal(signal.SIGHUP)
    out, err = _finished(proc, 120)
    assert proc.returncode == 129, err  # 128 + SIGHUP's 1: stopped, not finished.
    assert "Stopped by SIGHUP" in out and list((run / "checkpoints").glob("ckpt-*.pt")), out


# --- Locks that hold when their file is unlinked; sweep workers that import only the project; a private Ray --------


def _finished(proc, timeout):
    """`proc.communicate(timeout)`, the process killed if it runs past it (a failed test leaves nothing running)."""
    import subprocess

    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise


def _started(args, cwd, until, timeout=180, env=None):
    import subprocess
    import time

    proc = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + timeout
    while not until() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
    return proc


def test_a_run_whose_lock_file_is_unlinked_stops_in_one_line(tmp_path):
    import os
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = tmp_path / "run"
    args = [sys.executable, RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=100000"]
    proc = _started(args, root, lambda: (run / "metrics" / "train.csv").exists())
    (run / ".lock").unlink()
    out, err = _finished(proc, 120)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert ".lock was removed or replaced while this process trained" in lines[0]


def _planted(tmp_path):
    """A `dm_control` package in a folder, which writes a mark if anything imports it."""
    package = tmp_path / "cwd" / "dm_control"
    package.mkdir(parents=True)
    mark = tmp_path / "imported"
    (package / "__init__.py").write_text(f"open({str(mark)!r}, 'w').close()\nraise ImportError('planted')\n")
    return tmp_path / "cwd", mark


@pytest.mark.xdist_group("ray")  # With the other Ray tests, which start Rays of their own.
def test_sweep_workers_never_import_from_the_folder_the_sweep_started_in_and_ray_stays_private(tmp_path):
    import glob
    import os
    import shutil
    import stat
    import sys
    import tempfile

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cwd, mark = _planted(tmp_path)
    # The sweep's own temporary directory (short, for Ray's socket paths): a sweep that another test runs
    # beside this one makes its Ray folder elsewhere, so every folder found here is this sweep's.
    temp = tempfile.mkdtemp(prefix="t", dir="/tmp")
    args = [
        sys.executable,
        os.path.join(root, "launch", "sweep.py"),
        f"--sweep={os.path.join(root, 'sweeps', 'smoke.py')}",
        "--sweep.envs=('dmc:cartpole-swingup',)",
        "--sweep.agents=('sac',)",
        "--sweep.seeds=(0,)",
        "--dir=out",  # Relative: the cells chdir to the sweep's folder, where the planted package sits.
    ]
    found = lambda: set(glob.glob(os.path.join(temp, "sweep-ray-*")))  # noqa: E731
    modes = {}

    def started() -> bool:  # Each poll reads the modes, so a sweep that ends quickly is still seen.
        for d in found():
            try:
                modes[d] = stat.S_IMODE(os.stat(d).st_mode)
            except FileNotFoundError:
                pass
        return bool(modes) and (cwd / "out" / "dmc_cartpole-swingup").exists()

    proc = _started(args, cwd, started, env={**os.environ, "TMPDIR": temp})
    out, err = _finished(proc, 300)
    assert proc.returncode == 0, out + err
    assert not mark.exists()  # No cell imported the planted package.
    assert modes and all(mode == 0o700 for mode in modes.values()), modes  # Ray's own 0777 folders sit inside.
    assert not (set(found()) & set(modes))  # Removed when the sweep ended.
    shutil.rmtree(temp)  # Torch's compile cache sits there too.


@pytest.mark.xdist_group("ray")
def test_a_sweep_whose_lock_file_is_unlinked_stops_its_cells_in_one_line(tmp_path):
    import os
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out_dir = tmp_path / "out"
    args = [
        sys.executable,
        "launch/sweep.py",
        "--sweep=sweeps/smoke.py",
        "--sweep.envs=('dmc:cartpole-swingup',)",
        "--sweep.agents=('sac',)",
        "--sweep.seeds=(0,)",
        "--sweep.overrides.num_steps=100000",
        f"--dir={out_dir}",
    ]
    cell = out_dir / "dmc_cartpole-swingup" / "sac" / "seed0"
    proc = _started(args, root, lambda: (cell / "metrics" / "train.csv").exists())
    (out_dir / "sweep.lock").unlink()
    out, err = _finished(proc, 180)
    assert proc.returncode == 2, out + err
    assert "sweep.lock was removed or replaced while this process drove the sweep" in out
    assert list((cell / "checkpoints").glob("ckpt-*.pt"))  # Its cell stopped with a checkpoint.


# --- One line for what a newcomer mistypes ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, said",
    [
        (["--config=/dev/zero"], "config file /dev/zero is not a regular file (a folder or a device?)"),
        (["--config=configs"], "config file configs is not a regular file"),
        (
            ["--config=configs/smoke.py", "--confg.num_steps=5"],
            "unknown flag --confg in --confg.num_steps (did you mean --config.num_steps?)",
        ),
        (
            ["--config=configs/smoke.py", "--config.agent.learning_rate=0.1"],
            "(did you mean config.agent.actor_lr or config.agent.critic_lr?)",
        ),
    ],
)
def test_a_mistyped_flag_or_file_is_one_line_naming_the_fix(args, said):
    done = _cli(RUN, *args)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and said in lines[0], done.stderr


# --- A render that is stopped leaves no MP4 under the name asked for ---------------------------------------------


@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_a_stopped_render_leaves_no_partial_video(tmp_path, how):
    import os
    import signal
    import sys
    import time

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = _checkpointed(tmp_path, steps=200)
    out = tmp_path / "v.mp4"
    # Far more frames than the render reaches before the signal: ffmpeg holds back what it encodes (the file
    # stays small for most of a short render), so waiting on its size raced the render's end.
    args = [sys.executable, "eval/render.py", "--ckpt", str(run), "--out", str(out), "--episodes", "1000"]
    partial = tmp_path / ".v.mp4.partial.mp4"
    proc = _started(args, root, lambda: partial.exists())
    time.sleep(1.0)  # Frames under way.
    assert proc.poll() is None, "the render ended before the signal: give it more episodes"
    proc.send_signal(getattr(signal, how))
    _, err = _finished(proc, 120)
    assert not out.exists()  # Neither a 48-byte stub nor a partial video under the final name.
    if how == "SIGINT":
        lines = [line for line in err.splitlines() if line.strip() and "Rendering" not in line]
        assert proc.returncode == 130 and lines == [f"Interrupted: no video written ({out} is left as it was)."], err
        assert not partial.exists()


# --- A newcomer's edges -------------------------------------------------------------------------------------------


def test_an_unknown_task_leaves_no_workdir_behind(tmp_path):
    done = _cli(RUN, "--config=configs/smoke.py", "--config.env=dmc:walker-wlak", f"--config.workdir={tmp_path / 'r'}")
    assert done.returncode == 2 and "Unknown task 'dmc:walker-wlak'" in done.stderr
    assert not (tmp_path / "r").exists()  # Not an empty folder holding a .lock.


def test_render_names_what_is_there_for_a_missing_checkpoint_a_csv_and_an_arms_folder(tmp_path):
    run = _checkpointed(tmp_path, steps=400)
    missing = _cli("eval/render.py", "--ckpt", str(run / "checkpoints" / "ckpt-999.pt"))
    assert "does not exist;" in missing.stderr and "holds ckpt-200.pt, ckpt-400.pt" in missing.stderr
    (tmp_path / "eval.csv").write_text("step,eval_return_mean\n1,2\n")
    csv = _cli("eval/render.py", "--ckpt", str(tmp_path / "eval.csv"))
    assert "is not a checkpoint" in csv.stderr and "corrupt" not in csv.stderr
    arm = tmp_path / "sweep" / "dmc_cartpole-swingup" / "sac"
    for seed in ("seed0", "seed1"):
        (arm / seed).mkdir(parents=True)
    listed = _cli("eval/render.py", "--ckpt", str(arm))
    assert "holds no run: it holds seed0, seed1, give one of them" in listed.stderr


def test_an_osmesa_render_ends_without_atexit_noise(tmp_path):
    import os
    import subprocess
    import sys

    run = _checkpointed(tmp_path, steps=200)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = [sys.executable, "eval/render.py", "--ckpt", str(run), "--max-steps", "5", "--out", str(tmp_path / "v.mp4")]
    done = subprocess.run(
        args, cwd=root, env={**os.environ, "MUJOCO_GL": "osmesa"}, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert "Exception ignored" not in done.stderr and "cannot schedule new futures" not in done.stderr, done.stderr


def test_the_curves_of_eval_plot_say_their_band_is_one_std(tmp_path):
    from eval import plot

    fig = plot.curves(load_groups(find_runs([str(_runs(tmp_path / "runs"))])))
    assert [ax.get_legend().get_title().get_text() for ax in fig.axes] == ["band: one std over seeds"]


def test_no_aggregate_says_why_in_one_readable_sentence(tmp_path):
    """Two tasks, one whose best mean is near zero: left out, fewer than 2 remain; the line reads as a sentence."""
    for agent in ("sspg", "sac"):
        for seed in range(3):
            fake_run(tmp_path / "runs", "dmc:a-run", agent, seed, [500 + seed])
            fake_run(tmp_path / "runs", "dmc:b-run", agent, seed, [0.001 * (seed - 1)])
    text = tables.tables(load_groups(find_runs([str(tmp_path / "runs")])), None)
    line = next(line for line in text.splitlines() if line.startswith("No aggregate"))
    assert line.startswith("No aggregate: fewer than 2 tasks are left. Left out of the aggregate, where dividing")


def test_a_ray_left_by_a_killed_driver_and_watchdog_is_ended_by_the_next_sweep_or_status(tmp_path):
    import os
    import subprocess
    import sys
    import tempfile

    from launch.sweeping import leftovers

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # A driver that is gone: its pid no longer runs.
    orphan = tempfile.mkdtemp(prefix=leftovers.PREFIX)
    live = tempfile.mkdtemp(prefix=leftovers.PREFIX)
    for folder, pid in ((orphan, dead.pid), (live, os.getpid())):
        with open(os.path.join(folder, leftovers.DRIVER_FILE), "w") as f:
            f.write(f"{pid}\n")
    # A stand-in for Ray's agents: a process whose command line names the folder, as theirs do.
    agent = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)", os.path.join(orphan, "ray")])
    said = []
    try:
        leftovers.clean(said.append)
        assert agent.wait(timeout=30) is not None  # Ended.
        assert not os.path.exists(orphan) and os.path.exists(live)  # A live driver's Ray is left alone.
        assert (
            len(said) == 1 and orphan in said[0] and f"(pid {agent.pid})" in said[0] and "ended and removed" in said[0]
        )
    finally:
        agent.kill()
        import shutil

        shutil.rmtree(live, ignore_errors=True)
        shutil.rmtree(orphan, ignore_errors=True)
