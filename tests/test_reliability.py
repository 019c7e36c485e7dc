"""Faults and bad input: one writer per workdir, no NaN checkpoints, CSVs that survive, one-line errors."""

import contextlib
import json
import os
import pickle
import re
import signal
import subprocess
import sys
import time

import pytest
import torch

from agents import registry
from configs import smoke
from launch.training import checkpoints
from launch.training.guard import NonFiniteError
from launch.training.train import train
from tests.fakes import save_edited_checkpoint, smoke_config

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN = os.path.join(ROOT, "launch", "run.py")
SMOKE = os.path.join(ROOT, "configs", "smoke.py")


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def _one_line_error(done, fragment):
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert fragment in lines[0], lines[0]


@contextlib.contextmanager
def _tmpfs(path, options):
    """A small tmpfs at `path` (root with mount rights only; the test is skipped otherwise)."""
    os.makedirs(path, exist_ok=True)
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", path]).returncode:
        pytest.skip("needs root and mount to make a small tmpfs")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", path])


# --- Bad input: one line, exit 2, no traceback, nothing written ---------------------------

BAD_TRAIN_INPUT = [
    (["--config.agent.n_step=0"], "agent.n_step must be >= 1"),
    (["--config.agent.updates_per_step=0"], "agent.updates_per_step"),
    (["--config.agent.alpha=inf"], "agent.alpha must be a finite number"),
    (["--config.agent.alpha=nan"], "agent.alpha must be a finite number"),
    (["--config.agent.tau=5"], "agent.tau must be in (0, 1]"),
    (["--config.agent.actor_lr=0"], "agent.actor_lr must be a finite number > 0"),
    (["--config.agent.critic_lr=-1"], "agent.critic_lr"),
    (["--config.agent.hidden=()"], "agent.hidden"),
    (["--config.video_every=-5"], "video_every must be an integer >= 0"),
    (["--config.threads=-3"], "threads must be an integer >= 0"),
    (["--config.keep_checkpoints=0"], "keep_checkpoints"),
    (["--config.agent.name=sac", "--config.agent.entropy_estimator=gaussian"], "a field of sspg"),
]


@pytest.mark.parametrize("overrides,fragment", BAD_TRAIN_INPUT)
def test_bad_training_input_is_one_line(tmp_path, overrides, fragment):
    workdir = tmp_path / "run"
    done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", *overrides)
    _one_line_error(done, fragment)
    assert not workdir.exists()


SWEEP = os.path.join(ROOT, "launch", "sweep.py")


@pytest.mark.parametrize("tool, flag", [(RUN, "config"), (SWEEP, "sweep")])
def test_missing_and_broken_config_files_are_one_line(tmp_path, tool, flag):
    extra = [f"--dir={tmp_path / 'out'}"] if tool == SWEEP else []
    _one_line_error(
        _cli(tool, f"--{flag}={tmp_path / 'nope.py'}", *extra), f"{flag} file {tmp_path / 'nope.py'} does not"
    )
    broken = tmp_path / "broken.py"
    broken.write_text("def get_config(:\n    pass\n")
    _one_line_error(_cli(tool, f"--{flag}={broken}", *extra), "syntax error at line 1")
    base = SMOKE if tool == RUN else os.path.join(ROOT, "sweeps", "smoke.py")
    _one_line_error(_cli(tool, f"--{flag}={base}", f"--{flag}.nonsense=1", *extra), f"bad {flag} (--{flag}.nonsense)")
    assert not (tmp_path / "out").exists()


def test_an_unknown_config_variant_is_its_own_message_without_the_traceback(tmp_path):
    done = _cli(RUN, f"--config={SMOKE}:td3-fujimot", f"--config.workdir={tmp_path / 'run'}")
    _one_line_error(done, f"bad config ({SMOKE}:td3-fujimot): Unknown config variant 'td3-fujimot': expected an agent")
    assert "Traceback" not in done.stderr and "td3-fujimoto" in done.stderr  # The presets are listed.


def test_a_workdir_that_is_a_file_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    _one_line_error(_cli(RUN, f"--config={SMOKE}", f"--config.workdir={blocker}"), "is a file")


def test_a_read_only_workdir_is_refused_before_anything_is_built(tmp_path):
    with _tmpfs(str(tmp_path / "ro"), "ro,size=1m") as ro:
        done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={ro}/run")
        _one_line_error(done, "read-only")


@pytest.fixture(scope="module")
def smoke_ckpt(tmp_path_factory):
    config = smoke.get_config()
    config.num_steps = 100
    config.eval_every = 100
    config.checkpoint_every = 100
    config.progress = False
    config.workdir = str(tmp_path_factory.mktemp("ckpt") / "run")
    return train(config)["workdir"]


def _render(*args):
    return _cli(os.path.join(ROOT, "eval", "render.py"), *args, timeout=300)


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


@pytest.mark.parametrize("args,fragment", BAD_RENDER_INPUT)
def test_bad_render_input_is_one_line_and_writes_nothing(smoke_ckpt, tmp_path, args, fragment):
    out = tmp_path / "v.mp4"
    _one_line_error(_render("--ckpt", smoke_ckpt, "--out", str(out), *args), fragment)
    assert not out.exists()


def test_render_takes_the_free_camera_as_minus_one(smoke_ckpt, tmp_path):
    out = tmp_path / "v.mp4"
    done = _render(
        "--ckpt", smoke_ckpt, "--out", str(out), "--camera", "-1", "--max-steps", "3", "--width", "64", "--height", "48"
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0


def test_render_refuses_a_fifo_and_a_checkpoint_whose_task_is_gone(smoke_ckpt, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    _one_line_error(_render("--ckpt", str(fifo)), "not a regular file")
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    config = json.loads(state["config"])
    config["env"] = "dmc:gone_domain-task"  # A custom task module deleted since.
    state["config"] = json.dumps(config)
    gone = tmp_path / "ckpt-100.pt"
    save_edited_checkpoint(state, gone)
    _one_line_error(_render("--ckpt", str(gone), "--out", str(tmp_path / "v.mp4")), "task cannot be made here")


@pytest.mark.parametrize("tool", ["render", "resume"])
@pytest.mark.parametrize("written_by", ["before the seed axis", "a newer version"])
def test_a_checkpoint_of_another_format_is_refused_in_one_line(smoke_ckpt, tmp_path, tool, written_by):
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    assert state["format"] == checkpoints.FORMAT
    if written_by == "before the seed axis":  # No format field; one evaluation environment's state, counters only.
        del state["format"]
        state["eval_env_rng"] = state["eval_env_rng"][0]
        state["loop"] = {"total_steps": 100, "total_episodes": 1}
    else:
        state["format"] = checkpoints.FORMAT + 1
    workdir = tmp_path / "run"
    (workdir / "checkpoints").mkdir(parents=True)
    save_edited_checkpoint(state, workdir / "checkpoints" / "ckpt-100.pt")
    if tool == "render":
        done = _render("--ckpt", str(workdir), "--out", str(tmp_path / "v.mp4"))
    else:
        done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}")
    version = 1 if written_by == "before the seed axis" else checkpoints.FORMAT + 1
    _one_line_error(done, f"has format {version} and this code reads format {checkpoints.FORMAT}")
    assert not (tmp_path / "v.mp4").exists()


def test_a_checkpoint_of_format_2_from_before_the_field_still_loads(smoke_ckpt):
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    del state["format"], state[checkpoints.CHECKSUMS]  # Written before the format field existed: told by its layout.
    state[checkpoints.CHECKSUMS] = checkpoints.checksums(state)  # (One without checksums is refused: round 4.)
    path = os.path.join(os.path.dirname(smoke_ckpt), "unversioned.pt")
    torch.save(state, path)
    assert checkpoints.load(path)["seed_index"] == 0


class _Payload:
    def __reduce__(self):
        return (os.system, ("touch /tmp/sspg-pwned",))


@pytest.mark.parametrize("tool", ["render", "resume"])
def test_a_pickle_with_code_is_refused_without_running_it_or_suggesting_the_unsafe_load(tmp_path, tool):
    if os.path.exists("/tmp/sspg-pwned"):
        os.remove("/tmp/sspg-pwned")
    workdir = tmp_path / "run"
    (workdir / "checkpoints").mkdir(parents=True)
    with open(workdir / "checkpoints" / "ckpt-100.pt", "wb") as f:
        torch.save({"config": "{}", "agent": _Payload()}, f, pickle_module=pickle)
    if tool == "render":
        done = _render("--ckpt", str(workdir))
    else:
        done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}")
    _one_line_error(done, "holds objects other than tensors and plain values")
    assert "weights_only=False" not in done.stderr and not os.path.exists("/tmp/sspg-pwned")


# --- One writer per workdir ------------------------------------------------------------------


def test_a_second_run_on_a_busy_workdir_is_refused_and_the_csvs_stay_intact(tmp_path):
    workdir = tmp_path / "run"
    args = [RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=3000"]
    first = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (workdir / "metrics" / "train.csv").exists():
        time.sleep(0.05)
    second = _cli(*args)
    _one_line_error(second, f"in use by another run (pid {first.pid})")
    out, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    with open(workdir / "metrics" / "train.csv") as f:
        lines = f.read().splitlines()
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines)
    steps = [int(line.split(",")[0]) for line in lines[1:]]
    assert steps == list(range(50, 3001, 50))  # Every 50-step episode once, in order.


def test_a_killed_run_never_blocks_its_own_resume(tmp_path):
    workdir = tmp_path / "run"
    args = [RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=100000"]
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not checkpoints.list_checkpoints(str(workdir / "checkpoints")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = _cli(*args[:-1], "--config.num_steps=400")
    assert done.returncode == 0, done.stderr


# --- Non-finite values never reach a checkpoint ----------------------------------------------

NAN_AGENT = "tests.nan_agent:NaNAtUpdateConfig"


def test_a_nan_stops_the_run_names_the_step_and_keeps_the_last_good_checkpoint(tmp_path, monkeypatch):
    monkeypatch.setitem(registry.AGENTS, "nan_at_update", NAN_AGENT)
    config = smoke_config(tmp_path, checkpoint_every=50, **{"agent.name": "nan_at_update", "agent.nan_at_update": 250})
    with pytest.raises(NonFiniteError) as info:
        train(config)
    # Updates start once replay holds 32 transitions (step 32): update 250 is at step 281.
    assert "critic_loss became nan at step 281" in str(info.value)
    # README's promise, said where it matters: which checkpoint a resume starts from.
    assert re.search(r"the last good one, \S*ckpt-250\.pt, is kept", str(info.value)), info.value
    latest = os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")
    assert os.path.basename(latest) == "ckpt-250.pt"  # The last checkpoint (every 50 steps) before the NaN.
    state = checkpoints.load(latest)
    weights = state["agent"]["learner"]
    assert all(t.isfinite().all() for net in ("policy", "critic") for t in weights[net].values())
    assert len(checkpoints.list_checkpoints(str(tmp_path / "run" / "checkpoints"))) == 2


def test_the_nan_error_is_one_line_from_the_command_line(tmp_path):
    code = (
        "import sys; sys.argv[0] = 'run.py'; from agents import registry; "
        f"registry.AGENTS['nan_at_update'] = {NAN_AGENT!r}; "
        "import runpy; runpy.run_path('launch/run.py', run_name='__main__')"
    )
    workdir = tmp_path / "run"
    done = _cli(
        "-c",
        code,
        f"--config={SMOKE}",
        f"--config.workdir={workdir}",
        "--config.agent.name=nan_at_update",
        "--config.agent.nan_at_update=100",
    )
    _one_line_error(done, "critic_loss became nan at step 131")
    assert "there is no earlier checkpoint to keep" in done.stderr, done.stderr  # The first one is at step 200.


# --- Metrics and config files that survive faults ------------------------------------------------


@pytest.mark.parametrize(
    "damage,lost",
    [
        (lambda text: text + "garbage,line\n", []),
        (lambda text: text + "\0\0\0\0\n", []),
        (lambda text: text[: text.rindex("\n", 0, len(text) - 1) + 5], [400]),  # The last row cut mid-line.
        (lambda text: text.replace("\n", "\n\0\0,x\n", 1), []),
    ],
    ids=["garbage", "nul", "cut", "garbage-in-the-middle"],
)
def test_resume_drops_damaged_metric_rows_with_a_warning_and_keeps_the_rest(tmp_path, damage, lost, capsys):
    train(smoke_config(tmp_path, num_steps=400))
    path = tmp_path / "run" / "metrics" / "train.csv"
    good = path.read_text()
    path.write_text(damage(good))
    summary = train(smoke_config(tmp_path, num_steps=600))
    assert summary["steps"] == 600
    assert "warning: dropped" in capsys.readouterr().out
    lines = path.read_text().splitlines()
    steps = [int(line.split(",")[0]) for line in lines[1:]]
    assert steps == [s for s in range(50, 601, 50) if s not in lost]


def test_an_empty_or_cut_config_json_is_rebuilt_from_the_checkpoint(tmp_path):
    train(smoke_config(tmp_path, num_steps=200))
    path = tmp_path / "run" / "config.json"
    full = path.read_text()
    for broken in ("", full[: len(full) // 2]):
        path.write_text(broken)
        assert train(smoke_config(tmp_path, num_steps=200))["steps"] == 200
        assert json.loads(path.read_text())["env"] == "dmc:cartpole-swingup"


def test_stale_temporary_checkpoints_are_removed_at_start(tmp_path):
    train(smoke_config(tmp_path, num_steps=200))
    stale = tmp_path / "run" / "checkpoints" / "ckpt-400.pt.tmp"
    stale.write_bytes(b"half a checkpoint")
    train(smoke_config(tmp_path, num_steps=400))
    assert not stale.exists()
    assert os.path.basename(os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")) == "ckpt-400.pt"


def test_the_guard_warns_once_when_a_loss_diverges_and_stops_at_inf():
    from launch.training.guard import FinitenessGuard

    seen = []
    guard = FinitenessGuard(list, warn=seen.append)
    guard.check_metrics({"critic_loss": torch.tensor(3e12), "q": torch.tensor(1.0)}, 10)
    guard.check_metrics({"critic_loss": torch.tensor(5e12), "q": torch.tensor(1.0)}, 11)
    assert seen == ["warning: critic_loss is 3e+12 at step 10: the run is diverging."]
    with pytest.raises(NonFiniteError, match="q became inf at step 12"):
        guard.check_metrics({"critic_loss": torch.tensor(1.0), "q": torch.tensor(float("inf"))}, 12)


def test_wall_time_carries_over_a_resume(tmp_path):
    # The checkpoint is made to say a day had passed: a clock started afresh at the resume could not reach it.
    train(smoke_config(tmp_path, num_steps=200))
    path = os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")
    state = checkpoints.load(path)
    save_edited_checkpoint({**state, "wall_time": 86400.0}, path)
    summary = train(smoke_config(tmp_path, num_steps=400))
    last = float((tmp_path / "run" / "metrics" / "eval.csv").read_text().splitlines()[-1].split(",")[-1])
    # The CSV keeps 6 significant digits (86400.66 is written 86400.7): the summary is compared as written.
    assert 86400.0 < last <= float(f"{summary['wall_time']:.6g}") and summary["wall_time"] < 86400.0 + 600


# --- A full disk -----------------------------------------------------------------------------------


def test_a_full_disk_is_named_leaves_no_tmp_and_resume_works_after(tmp_path):
    with _tmpfs(str(tmp_path / "small"), "size=160k") as small:
        workdir = os.path.join(small, "run")
        done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=400")
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and lines[-1].startswith("error:"), done.stderr
        assert "no space left on device" in lines[-1] and "ckpt-" in lines[-1]
        assert "Traceback" not in done.stderr
        ckpts = os.path.join(workdir, "checkpoints")
        assert not [n for n in os.listdir(ckpts) if n.endswith(".tmp")]
        subprocess.run(["mount", "-o", "remount,size=8m", small], check=True)
        done = _cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=400")
        assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(
    "bad,where",
    [
        ("--config.num_step=3", "(--config.num_step): no such config field: 'num_step' Did you mean"),
        ("--config.agent.alpah=3", "(--config.agent.alpah): no such config field: 'alpah'"),
        ("--config.num_steps=abc", "(--config.num_steps): flag --config.num_steps=abc"),
    ],
)
def test_a_bad_override_is_named_alone_not_beside_the_good_ones(bad, where, tmp_path):
    done = _cli("launch/run.py", f"--config={SMOKE}", bad, f"--config.workdir={tmp_path}", "--config.seed=1")
    _one_line_error(done, f"bad config {where}")
