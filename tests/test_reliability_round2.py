"""Reliability, round 2: sweeps that never lie, numbers checked at the door, reproducible checkpoint bytes.

Each test is a case of the round's table; each fails without its fix.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

import environments
from environments import dmc
from launch.training import checkpoints
from launch.training.guard import NonFiniteError
from launch.training.resolve import ConfigError
from launch.training.train import EVAL_SEED_OFFSET, train
from launch.training.workdir_lock import WorkdirLock
from tests.fakes import fake_run, smoke_config, smoke_run_with_a_checkpoint
from tests.test_sweep import _sweep_file

# Sweeps start a local Ray each: these files run on one test worker, never two Rays at once.
pytestmark = pytest.mark.xdist_group("ray")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP = os.path.join(ROOT, "launch", "sweep.py")
RUN = os.path.join(ROOT, "launch", "run.py")
TABLE = os.path.join(ROOT, "eval", "table.py")
PLOT = os.path.join(ROOT, "eval", "plot.py")


def _cli(*args, timeout=600):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def _one_line(done, fragment, code=2):
    lines = [line for line in done.stderr.splitlines() if line.strip() and not line.startswith("warning:")]
    assert done.returncode == code, done.stdout + done.stderr
    assert len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert fragment in lines[0], lines[0]


# --- Reproducible checkpoint bytes ------------------------------------------------------------


def _tensors(value, prefix=""):
    if isinstance(value, torch.Tensor):
        yield prefix, value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _tensors(v, f"{prefix}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _tensors(v, f"{prefix}[{i}]")


def test_two_runs_of_one_config_write_identical_checkpoint_tensors(tmp_path):
    """Replay's slots that hold only an episode's last observation are zeros, not uninitialised memory."""
    saved = []
    for name in ("a", "b"):
        config = smoke_config(tmp_path / name, num_steps=250, checkpoint_every=250, eval_every=250)
        train(config)
        saved.append(dict(_tensors(torch.load(tmp_path / name / "run" / "checkpoints" / "latest", weights_only=True))))
    assert saved[0].keys() == saved[1].keys() and any("replay" in k for k in saved[0])
    for key, value in saved[0].items():
        assert value.dtype == saved[1][key].dtype and value.shape == saved[1][key].shape, key
        assert value.numpy().tobytes() == saved[1][key].numpy().tobytes(), f"{key} differs between identical runs"


# --- Numbers checked at the door --------------------------------------------------------------


def _corrupting(monkeypatch, role, what, value, at_call):
    """Makes the `role` environments ('training' or 'evaluation') return `value` as their `what` at a step."""
    make = environments.make

    def corrupted_make(name, seed=0, **kwargs):
        env = make(name, seed=seed, **kwargs)
        if (seed >= EVAL_SEED_OFFSET) == (role == "evaluation"):
            original, calls = env._step_task, [0]

            def step_task(action):
                obs, reward, terminated, truncated = original(action)
                calls[0] += 1
                if calls[0] == at_call:
                    if what == "reward":
                        reward = value
                    else:
                        obs = obs.copy()
                        obs[0] = value
                return obs, reward, terminated, truncated

            env._step_task = step_task
        return env

    monkeypatch.setattr("launch.training.train.environments.make", corrupted_make)


@pytest.mark.parametrize(
    "role,what,value,at_call",
    [
        ("training", "reward", float("nan"), 150),
        ("training", "observation", float("inf"), 150),
        ("evaluation", "reward", float("nan"), 30),
        ("evaluation", "observation", float("-inf"), 30),
    ],
)
def test_a_non_finite_number_from_an_environment_stops_the_run_at_the_door(
    tmp_path, monkeypatch, role, what, value, at_call
):
    _corrupting(monkeypatch, role, what, value, at_call)
    config = smoke_config(tmp_path, num_steps=400, checkpoint_every=100, eval_every=200)
    with pytest.raises(NonFiniteError) as info:
        train(config)
    message = str(info.value)
    assert f"the {role} environment: dmc:cartpole-swingup returned a non-finite {what}" in message
    assert "at training step" in message and "\n" not in message
    run = tmp_path / "run"
    latest = os.path.basename(os.path.realpath(run / "checkpoints" / "latest"))
    assert latest in ("ckpt-100.pt", "ckpt-200.pt")  # The last good checkpoint stays; none of the bad state.
    for name in ("train.csv", "eval.csv"):
        path = run / "metrics" / name
        assert not path.exists() or "nan" not in path.read_text() and "inf" not in path.read_text()


def test_the_door_is_one_line_from_the_command_line(tmp_path):
    code = "\n".join(
        [
            "import runpy, sys",
            "from environments import dmc",
            "original, calls = dmc.DMCEnvironment._step_task, [0]",
            "def step_task(self, action):",
            "    obs, reward, terminated, truncated = original(self, action)",
            "    calls[0] += 1",
            "    return obs, float('nan') if calls[0] == 20 else reward, terminated, truncated",
            "dmc.DMCEnvironment._step_task = step_task",
            f"sys.argv = ['run.py', '--config=configs/smoke.py', '--config.workdir={tmp_path}/run', "
            "'--config.progress=False']",
            f"runpy.run_path('{RUN}', run_name='__main__')",
        ]
    )
    done = _cli("-c", code)
    _one_line(done, "the training environment: dmc:cartpole-swingup returned a non-finite reward (nan) at step 20")


# --- One-line errors and warnings of a run ----------------------------------------------------


def test_gymnasiums_retired_versions_get_one_line_pointing_at_v5(tmp_path):
    done = _cli(RUN, "--config=configs/smoke.py", "--config.env=gym:Hopper-v3", f"--config.workdir={tmp_path}/run")
    _one_line(done, "v2/v3 need mujoco-py")
    assert "use gym:Hopper-v5" in done.stderr
    with pytest.raises(ValueError) as info:
        environments.make("gym:Hoper-v3")
    assert "Hopper-v3" not in str(info.value) and "Hopper-v2" not in str(info.value)  # No retired id offered.


def test_start_steps_past_num_steps_is_warned_once(tmp_path, capsys):
    train(smoke_config(tmp_path, num_steps=100, start_steps=200, eval_every=100, checkpoint_every=100))
    out = capsys.readouterr().out
    assert out.count("warning: start_steps (200) >= num_steps (100)") == 1


def test_a_sac_workdir_resumed_as_sspg_names_the_agent_first(tmp_path):
    train(smoke_config(tmp_path, "sac", num_steps=100, eval_every=100, checkpoint_every=100))
    with pytest.raises(ConfigError) as info:
        train(smoke_config(tmp_path, "sspg", num_steps=200))
    assert "(agent.name: 'sac' there, 'sspg' now)" in str(info.value)


def test_a_workdir_deleted_under_a_run_stops_it_with_one_line(tmp_path):
    workdir = tmp_path / "run"
    proc = smoke_run_with_a_checkpoint(ROOT, workdir)
    shutil.rmtree(workdir)
    _, err = proc.communicate(timeout=300)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert "vanished while the run trained" in lines[0]
    assert not workdir.exists() or not checkpoints.list_checkpoints(str(workdir / "checkpoints"))


def test_a_rerun_of_a_finished_run_reports_its_evaluations_from_its_files(tmp_path):
    first = train(smoke_config(tmp_path, num_steps=200, eval_every=100, checkpoint_every=100))
    again = train(smoke_config(tmp_path, num_steps=200, eval_every=100, checkpoint_every=100))
    assert again["steps"] == 200 and len(again["last_eval"]) == 1
    assert again["last_eval"][0]["eval_return_mean"] == pytest.approx(first["last_eval"][0]["eval_return_mean"])
    assert again["last_eval"][0]["step"] == 200


# --- Sweeps -----------------------------------------------------------------------------------


BAD_SWEEPS = [
    ({"seeds": (0.5, 1.7)}, "sweep.seeds must be integers >= 0, got 0.5"),
    ({"seeds": (0.2, 0.7)}, "sweep.seeds must be integers >= 0, got 0.2"),
    ({"seeds": ("a", "b")}, "sweep.seeds must be integers >= 0, got 'a'"),
    ({"base": "BASE"}, "sweep agent 'sspg': RuntimeError: the base config broke"),
]


@pytest.mark.parametrize("fields,fragment", BAD_SWEEPS)
def test_bad_sweeps_of_round_two_are_one_line(tmp_path, fields, fragment):
    if fields.get("base") == "BASE":
        base = tmp_path / "broken_base.py"
        base.write_text("def get_config(variant='sspg'):\n    raise RuntimeError('the base config broke')\n")
        fields = {"base": str(base)}
    done = _cli(SWEEP, f"--sweep={_sweep_file(tmp_path, **fields)}", f"--dir={tmp_path / 'out'}")
    _one_line(done, fragment)


def test_an_unwritable_dir_and_a_cut_sweep_json_are_one_line(tmp_path):
    (tmp_path / "file").write_text("")
    done = _cli(SWEEP, f"--sweep={_sweep_file(tmp_path)}", f"--dir={tmp_path / 'file' / 'out'}")
    _one_line(done, "cannot be written")
    out = tmp_path / "out"
    out.mkdir()
    (out / "sweep.json").write_text('{"base": "configs/sm')
    done = _cli(SWEEP, f"--sweep={_sweep_file(tmp_path)}", f"--dir={out}")
    _one_line(done, "sweep.json is unreadable (JSONDecodeError)")


def test_a_second_driver_on_one_dir_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "out"
    sweep = _sweep_file(tmp_path, overrides={"num_steps": 100, "eval_every": 100, "checkpoint_every": 100})
    first = _cli(SWEEP, f"--sweep={sweep}", f"--dir={out}")  # Claims the folder, runs its one cell.
    assert first.returncode == 0, first.stderr
    with WorkdirLock(str(out), name="sweep.lock"):  # As a running driver holds it.
        done = _cli(SWEEP, f"--sweep={sweep}", f"--dir={out}")
    _one_line(done, f"is in use by another sweep driver (pid {os.getpid()})")


def test_garbled_cell_records_are_set_aside_and_rewritten_from_the_runs(tmp_path):
    out = tmp_path / "out"
    overrides = {"num_steps": 200, "eval_every": 100, "checkpoint_every": 100}
    sweep = _sweep_file(tmp_path, seeds=(0, 1, 2), overrides=overrides)
    assert _cli(SWEEP, f"--sweep={sweep}", f"--dir={out}").returncode == 0
    cells = [out / "dmc_cartpole-swingup" / "sspg" / f"seed{s}" for s in range(3)]
    before = [json.loads((c / "cell.json").read_text()) for c in cells]
    for cell, garbage in zip(cells, ("[1, 2]", "null", '{"steps": "800"}')):
        (cell / "cell.json").write_text(garbage)
    done = _cli(SWEEP, f"--sweep={sweep}", f"--dir={out}")
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.count("is not a cell record; moved to") == 3
    for cell, old in zip(cells, before):
        new = json.loads((cell / "cell.json").read_text())
        assert new["steps"] == 200 and len(new["last_eval"]) == 1  # From the run's files, not empty.
        for key, value in old["last_eval"][0].items():
            assert new["last_eval"][0][key] == pytest.approx(value, rel=1e-5), key  # As eval.csv holds it.
        assert len(list(cell.glob("cell.json.unreadable-*"))) == 1


def test_a_cell_whose_folder_is_deleted_under_it_fails_the_sweep_and_a_rerun_redoes_it(tmp_path):
    out = tmp_path / "out"
    overrides = {"num_steps": 20000, "eval_every": 10000, "checkpoint_every": 100}
    sweep = _sweep_file(tmp_path, overrides=overrides)
    cell = out / "dmc_cartpole-swingup" / "sspg" / "seed0"
    proc = subprocess.Popen(
        [sys.executable, SWEEP, f"--sweep={sweep}", f"--dir={out}", "--max_retries=0"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 300
    while not checkpoints.list_checkpoints(str(cell / "checkpoints")) and time.time() < deadline:
        time.sleep(0.2)
    shutil.rmtree(cell)
    try:
        stdout, _ = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    assert proc.returncode == 1, stdout
    assert "failed dmc:cartpole-swingup sspg seed 0:" in stdout and "vanished while the run trained" in stdout
    assert not (cell / "cell.json").exists()


# --- Results tools: numbers checked at the door -----------------------------------------------


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_the_tables_refuse_non_finite_returns_naming_the_file_and_row(tmp_path, bad):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    run = fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 2.0])
    path = run / "metrics" / "eval.csv"
    path.write_text(path.read_text().replace("\n2000,2.0,", f"\n2000,{bad},"))
    for tool in (TABLE, PLOT):
        done = _cli(tool, str(tmp_path), "--out", str(tmp_path / "out" / "x"))
        _one_line(done, f"{path}: the row at step 2000 has eval_return_mean {float(bad)}")


def test_cut_rows_are_warned_with_the_file_and_seeds_yet_to_evaluate_are_in_progress(tmp_path):
    for seed in (0, 1, 2):
        fake_run(tmp_path, "dmc:walker-walk", "sac", seed, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 1, [1.0, 2.0])
    cut = fake_run(tmp_path, "dmc:walker-walk", "sspg", 2, [1.0, 2.0]) / "metrics" / "eval.csv"
    cut.write_text(cut.read_text() + "3000,7.")  # A row cut mid-write.
    empty = fake_run(tmp_path, "dmc:walker-walk", "sspg", 3, [])  # A header, no rows yet.
    started = tmp_path / "sspg-started" / "seed4"  # A run that has written only its config.
    started.mkdir(parents=True)
    (started / "config.json").write_text((empty / "config.json").read_text().replace('"seed": 3', '"seed": 4'))
    done = _cli(TABLE, str(tmp_path), "--baseline", "sac", "--steps", "2000", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    assert f"warning: dropped 1 cut or unreadable row(s) of {cut}" in done.stderr
    assert "| sspg | 3 of 5 |" in done.stdout
    assert "In progress at 2000 steps: sspg (2 seeds short)." in done.stdout


@pytest.mark.parametrize(
    "reference,fragment",
    [
        ({"normalise": {"dmc:walker-walk": float("nan")}}, "the normalising score of dmc:walker-walk is nan"),
        ({"normalise": {"dmc:walker-walk": float("inf")}}, "the normalising score of dmc:walker-walk is inf"),
        (
            {"published": [{"agent": "SAC", "source": "x", "step": 2000, "scores": {"dmc:walker-walk": "700"}}]},
            "'SAC' on dmc:walker-walk is '700', not a finite number",
        ),
        (
            {"published": [{"agent": "SAC", "source": "x", "step": 2000, "scores": {"dmc:walker-walk": [1, "NaN"]}}]},
            "'SAC''s spread on dmc:walker-walk is 'NaN'",
        ),
    ],
)
def test_reference_files_hold_finite_numbers_only(tmp_path, reference, fragment):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps(reference))  # json writes NaN and Infinity as Python reads them back.
    done = _cli(TABLE, str(tmp_path), "--reference", str(ref), "--out", str(tmp_path / "t"))
    _one_line(done, fragment)


def test_one_seed_per_agent_gets_no_verdict(tmp_path):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 9.0])
    done = _cli(TABLE, str(tmp_path), "--baseline", "sac", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    assert "no verdict: fewer than 2 seeds" in done.stdout and "ahead" not in done.stdout


def test_replay_arrays_start_as_zeros():
    from agents.replay import ReplayBuffer

    replay = ReplayBuffer(64, 3, 2, seeds=(0, 1))
    for name in ("obs", "action", "reward", "discount"):
        assert not np.any(getattr(replay, name)), name


def test_dmc_reset_is_checked_too(monkeypatch):
    env = environments.make("dmc:cartpole-swingup", seed=0)
    original = dmc.DMCEnvironment._reset_task
    monkeypatch.setattr(dmc.DMCEnvironment, "_reset_task", lambda self: original(self) * np.nan)
    with pytest.raises(environments.NonFiniteStep, match="non-finite observation .* at step 0"):
        env.reset()


@pytest.mark.parametrize(
    "damage",
    ["none", "record", "record steps short", "group config", "seed config", "seed eval.csv", "eval rows short"],
)
def test_a_cell_is_finished_only_when_its_record_config_and_evaluations_agree(tmp_path, damage):
    from launch.sweeping.grid import Cell
    from launch.sweeping.records import finished

    cell = Cell("dmc:walker-walk", "sspg", (0, 1), str(tmp_path / "cell"), {"num_steps": 2000})
    (tmp_path / "cell").mkdir()
    (tmp_path / "cell" / "config.json").write_text("{}")
    (tmp_path / "cell" / "cell.json").write_text(json.dumps({"steps": 2000, "last_eval": []}))
    for seed in (0, 1):
        run = fake_run(tmp_path / "cell", "dmc:walker-walk", "sspg", seed, [1.0, 2.0])
        run.rename(tmp_path / "cell" / f"seed{seed}")
    where = tmp_path / "cell"
    if damage == "record":
        (where / "cell.json").unlink()
    elif damage == "record steps short":
        (where / "cell.json").write_text(json.dumps({"steps": 1000}))
    elif damage == "group config":
        (where / "config.json").unlink()
    elif damage == "seed config":
        (where / "seed1" / "config.json").unlink()
    elif damage == "seed eval.csv":
        (where / "seed0" / "metrics" / "eval.csv").unlink()
    elif damage == "eval rows short":
        path = where / "seed1" / "metrics" / "eval.csv"
        path.write_text(path.read_text().rsplit("2000,", 1)[0])
    assert (finished(cell) is not None) == (damage == "none")
