"""A sweep's bad input and faults: one line for a bad sweep file or folder, cell records that are garbled, cut or
tampered, a second driver, and a lock removed under the driver."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from launch.training import checkpoints
from launch.training.workdir_lock import WorkdirLock
from tests.cli import ROOT, SWEEP, cli, one_line_error, started_until, wait_or_kill
from tests.fakes import fake_run, sweep_serially
from tests.test_sweep import _sweep_file

BAD_SWEEPS = [
    ({"seeds": (0.5, 1.7)}, "sweep.seeds must be integers >= 0, got 0.5"),
    ({"seeds": (0.2, 0.7)}, "sweep.seeds must be integers >= 0, got 0.2"),
    ({"seeds": ("a", "b")}, "sweep.seeds must be integers >= 0, got 'a'"),
    ({"base": "BASE"}, "sweep agent 'sspg': RuntimeError: the base config broke"),
]


def _sweep_cli(tmp_path, body: str):
    path = tmp_path / "sweep.py"
    path.write_text(
        "from ml_collections import config_dict\n\n\ndef get_config():\n    sweep = config_dict.ConfigDict()\n"
        "    sweep.base = 'configs/smoke.py'\n    sweep.envs = ('dmc:cartpole-swingup',)\n"
        f"    sweep.seeds = (0, 1)\n{body}    return sweep\n"
    )
    return cli(os.path.join(ROOT, "launch", "sweep.py"), f"--sweep={path}", f"--dir={tmp_path / 'out'}")


@pytest.mark.slow  # Runs a sweep driver: with the Ray tests, on one worker.
@pytest.mark.xdist_group("ray")  # Starts a local Ray: with the other Ray tests, on one worker.
@pytest.mark.parametrize("fields,fragment", BAD_SWEEPS)
def test_bad_sweeps_of_round_two_are_one_line(tmp_path, fields, fragment):
    if fields.get("base") == "BASE":
        base = tmp_path / "broken_base.py"
        base.write_text("def get_config(variant='sspg'):\n    raise RuntimeError('the base config broke')\n")
        fields = {"base": str(base)}
    done = cli(SWEEP, f"--sweep={_sweep_file(tmp_path, **fields)}", f"--dir={tmp_path / 'out'}")
    one_line_error(done, fragment, warnings=True)


@pytest.mark.slow  # Runs a sweep driver: with the Ray tests, on one worker.
@pytest.mark.xdist_group("ray")  # Starts a local Ray: with the other Ray tests, on one worker.
def test_an_unwritable_dir_and_a_cut_sweep_json_are_one_line(tmp_path):
    (tmp_path / "file").write_text("")
    done = cli(SWEEP, f"--sweep={_sweep_file(tmp_path)}", f"--dir={tmp_path / 'file' / 'out'}")
    one_line_error(done, "cannot be written", warnings=True)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sweep.json").write_text('{"base": "configs/sm')
    done = cli(SWEEP, f"--sweep={_sweep_file(tmp_path)}", f"--dir={out}")
    one_line_error(done, "sweep.json is unreadable (JSONDecodeError)", warnings=True)


@pytest.mark.slow  # Trains a cell and runs a sweep driver.
def test_a_second_driver_on_one_dir_is_refused_naming_the_first(tmp_path, monkeypatch):
    out = tmp_path / "out"
    sweep = _sweep_file(tmp_path, overrides={"num_steps": 100, "eval_every": 100, "checkpoint_every": 100})
    # The setup, in this process: a first driver claims the folder and runs its one cell.
    assert sweep_serially(monkeypatch, f"--sweep={sweep}", f"--dir={out}") == 0
    with WorkdirLock(str(out), name="sweep.lock"):  # As a running driver holds it.
        done = cli(SWEEP, f"--sweep={sweep}", f"--dir={out}")
    one_line_error(done, f"is in use by another sweep driver (pid {os.getpid()})", warnings=True)


@pytest.mark.slow  # Runs a sweep driver: with the Ray tests, on one worker.
@pytest.mark.xdist_group("ray")  # Starts a local Ray: with the other Ray tests, on one worker.
def test_garbled_cell_records_are_set_aside_and_rewritten_from_the_runs(tmp_path, monkeypatch):
    out = tmp_path / "out"
    overrides = {"num_steps": 200, "eval_every": 100, "checkpoint_every": 100}
    sweep = _sweep_file(tmp_path, seeds=(0, 1, 2), overrides=overrides)
    # The cells and their records, in this process: the setup. The driver that finds them garbled is the real
    # one, on a local Ray, where each cell resumes (at its last step) to rewrite its record.
    assert sweep_serially(monkeypatch, f"--sweep={sweep}", f"--dir={out}") == 0
    cells = [out / "dmc_cartpole-swingup" / "sspg" / f"seed{s}" for s in range(3)]
    before = [json.loads((c / "cell.json").read_text()) for c in cells]
    for cell, garbage in zip(cells, ("[1, 2]", "null", '{"steps": "800"}')):
        (cell / "cell.json").write_text(garbage)
    done = cli(SWEEP, f"--sweep={sweep}", f"--dir={out}")
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.count("is not a cell record; moved to") == 3
    assert "0 finished, 3 to run." in done.stdout, done.stdout
    for cell, old in zip(cells, before):
        new = json.loads((cell / "cell.json").read_text())
        assert new["steps"] == 200 and len(new["last_eval"]) == 1  # From the run's files, not empty.
        for key, value in old["last_eval"][0].items():
            assert new["last_eval"][0][key] == pytest.approx(value, rel=1e-5), key  # As eval.csv holds it.
        assert len(list(cell.glob("cell.json.unreadable-*"))) == 1


@pytest.mark.slow  # Runs a sweep driver: with the Ray tests, on one worker.
@pytest.mark.xdist_group("ray")  # Starts a local Ray: with the other Ray tests, on one worker.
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


@pytest.mark.slow  # Runs a sweep driver: with the Ray tests, on one worker.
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
    proc = started_until(args, root, lambda: (cell / "metrics" / "train.csv").exists())
    (out_dir / "sweep.lock").unlink()
    out, err = wait_or_kill(proc, 180)
    assert proc.returncode == 2, out + err
    assert "sweep.lock was removed or replaced while this process drove the sweep" in out
    assert list((cell / "checkpoints").glob("ckpt-*.pt"))  # Its cell stopped with a checkpoint.
