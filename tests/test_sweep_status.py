"""`launch/sweep.py --status`: where each cell stands, from its files alone, beside a running driver."""

import json
import os
import subprocess
import sys

import pytest

from launch.sweeping import grid, progress, sweep_file
from launch.training.workdir_lock import WorkdirLock

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOW = 1_000_000.0


def _cells(directory):
    sweep = sweep_file.load_python_file(os.path.join(ROOT, "sweeps", "smoke.py"), "sweep file").get_config()
    sweep.envs, sweep.agents, sweep.seeds = ("dmc:cartpole-swingup",), ("sspg",), (0,)
    return grid.expand(sweep, str(directory), check=False)  # One cell of 300 steps.


def _write(path, text, mtime=NOW - 30):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    os.utime(path, (mtime, mtime))


def _train_csv(workdir, step):
    _write(os.path.join(workdir, "metrics", "train.csv"), f"step,episode_return\n100,1\n{step},2\n")


def _clocked_train_csv(workdir, rows):
    """train.csv with the run's clock: `rows` of (step, wall_time)."""
    body = "".join(f"{step},1,{wall}\n" for step, wall in rows)
    _write(os.path.join(workdir, "metrics", "train.csv"), "step,episode_return,wall_time\n" + body)


def _checkpoint(workdir, step):
    _write(os.path.join(workdir, "checkpoints", f"ckpt-{step}.pt"), "")  # Its name is what is read.


def _finished(workdir, record, last_eval_step=300, config=None):
    """A finished cell's files: its record, its arm's config (or `config`) and an evaluation of 5 at the end."""
    import tempfile

    from launch.training.resolve import resolve_config

    if config is None:
        with tempfile.TemporaryDirectory() as scratch:
            config = resolve_config(_cells(scratch)[0].config)
    _write(os.path.join(workdir, "cell.json"), json.dumps(record))
    _write(os.path.join(workdir, "config.json"), json.dumps(config))
    _write(os.path.join(workdir, "metrics", "eval.csv"), f"step,eval_return_mean\n{last_eval_step},5\n")


def _other_arms_config():
    import tempfile

    from launch.training.resolve import resolve_config

    with tempfile.TemporaryDirectory() as scratch:
        config = resolve_config(_cells(scratch)[0].config)
    return {**config, "agent": {**config["agent"], "actor_lr": 0.5}}


CELL = "dmc:cartpole-swingup sspg seed 0"
CASES = [
    ("nothing yet", lambda w: None, "not started", f"{CELL}: not started."),
    (
        "training, before its first checkpoint",
        lambda w: _train_csv(w, 60),
        "partial",
        f"{CELL}: at step 60 of 300 (train.csv written 30 s ago); no checkpoint yet: a rerun starts it again.",
    ),
    (
        "stopped after a checkpoint",
        lambda w: (_train_csv(w, 250), _checkpoint(w, 100), _checkpoint(w, 200)),
        "partial",
        f"{CELL}: at step 250 of 300 (train.csv written 30 s ago); a rerun resumes it from its checkpoint at step 200.",
    ),
    (
        # 60 steps in the 600 s from the row at 400 s (not the earlier row at 100 s) to the last: 0.1 a second.
        "training, its rate over the last 10 minutes of its clock and the time left at it",
        lambda w: _clocked_train_csv(w, [(10, 100.0), (180, 400.0), (200, 700.0), (240, 1000.0)]),
        "partial",
        f"{CELL}: at step 240 of 300 (train.csv written 30 s ago; 0.1 steps/s over the last 10 min, 10 min to go); "
        "no checkpoint yet: a rerun starts it again.",
    ),
    (
        "training for less than 10 minutes of its clock: no rate yet",
        lambda w: _clocked_train_csv(w, [(10, 100.0), (60, 400.0)]),
        "partial",
        f"{CELL}: at step 60 of 300 (train.csv written 30 s ago); no checkpoint yet: a rerun starts it again.",
    ),
    (
        "finished, its cost across resumes",
        lambda w: _finished(w, {"steps": 300, "seconds": 60.0, "run_seconds": 5400.0}),
        "finished",
        f"{CELL}: finished, 300 steps in 90 min.",
    ),
    (
        "finished in seconds: said in seconds, not as 0.0 h",
        lambda w: _finished(w, {"steps": 300, "seconds": 12.0, "run_seconds": 12.0}),
        "finished",
        f"{CELL}: finished, 300 steps in 12 s.",
    ),
    (
        "finished in hours",
        lambda w: _finished(w, {"steps": 300, "seconds": 60.0, "run_seconds": 9000.0}),
        "finished",
        f"{CELL}: finished, 300 steps in 2.5 h.",
    ),
    (
        "finished by an older driver: its last evaluation's clock, not its last process's seconds",
        lambda w: _finished(w, {"steps": 300, "seconds": 60.0, "last_eval": [{"wall_time": 1800.0}]}),
        "finished",
        f"{CELL}: finished, 300 steps in 30 min.",
    ),
    (
        "finished, its last evaluation what its record says",
        lambda w: _finished(
            w, {"steps": 300, "run_seconds": 12.0, "last_eval": [{"step": 300, "eval_return_mean": 5.0}]}
        ),
        "finished",
        f"{CELL}: finished, 300 steps in 12 s.",
    ),
    (
        "tampered: an evaluation edited since the cell finished",
        lambda w: _finished(w, {"steps": 300, "last_eval": [{"step": 300, "eval_return_mean": 4.0}]}),
        "damaged",
        f"{CELL}: damaged: seed 0's metrics/eval.csv ends at step 300 with 5, where cell.json recorded 4 at step 300; "
        "restore its files (git checkout, or the copy it came from), or delete the cell to rerun it.",
    ),
    (
        "tampered: a config.json of another run",
        lambda w: _finished(w, {"steps": 300}, config=_other_arms_config()),
        "damaged",
        f"{CELL}: damaged: its config.json is not its arm's: agent.actor_lr: 0.5 there, 0.0003 now; restore its files "
        "(git checkout, or the copy it came from), or delete the cell to rerun it.",
    ),
    (
        "a record whose evaluations were cut is not finished",
        lambda w: (_finished(w, {"steps": 300}, last_eval_step=150), _checkpoint(w, 200)),
        "partial",
        f"{CELL}: a rerun resumes it from its checkpoint at step 200.",
    ),
]


@pytest.mark.parametrize("files,state,line", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_cell_is_described_by_its_files(tmp_path, files, state, line):
    (cell,) = _cells(tmp_path / "out")
    files(cell.workdir)
    assert progress.describe(cell, now=NOW) == (state, line)


def test_the_report_counts_each_state(tmp_path):
    (cell,) = _cells(tmp_path / "out")
    _checkpoint(cell.workdir, 100)
    assert progress.report([cell], now=NOW)[-1] == "1 cells: 0 finished, 1 partial, 0 not started."
    _finished(cell.workdir, {"steps": 300}, config=_other_arms_config())
    assert progress.report([cell], now=NOW)[-1] == "1 cells: 0 finished, 1 damaged, 0 partial, 0 not started."


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_status_reads_a_sweep_whose_driver_holds_its_folder_and_writes_nothing(tmp_path):
    directory = tmp_path / "out"
    (cell,) = _cells(directory)
    _train_csv(cell.workdir, 60)
    with WorkdirLock(str(directory), name="sweep.lock"):  # As a running driver holds it.
        before = sorted(os.listdir(directory))
        done = subprocess.run(
            [sys.executable, "launch/sweep.py", "--sweep=sweeps/smoke.py", f"--dir={directory}", "--status"],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=300,
        )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("dmc:cartpole-swingup sspg seed 0: at step 60 of 300 (train.csv written ")
    assert "dmc:point_reach-easy sac seed 1: not started." in lines
    assert lines[-1] == "8 cells: 0 finished, 1 partial, 7 not started."
    assert sorted(os.listdir(directory)) == before  # No sweep.json claimed, no other folder made.


@pytest.fixture
def no_bfloat16(monkeypatch):
    """A machine without bfloat16 matmuls (an AVX2-only CPU), whatever this one has."""
    from agents import precision

    monkeypatch.setattr(precision, "bfloat16_supported", lambda device: False)


def _begun_in_bfloat16(directory):
    """The one cell, begun in bfloat16 on another machine (its config.json and a checkpoint), re-expanded."""
    (cell,) = _cells(directory)
    _write(os.path.join(cell.workdir, "config.json"), json.dumps({"precision": "bfloat16"}))
    _checkpoint(cell.workdir, 200)
    (cell,) = _cells(directory)  # The cell keeps its saved precision whatever the sweep asks.
    assert cell.config["precision"] == "bfloat16"
    return cell


def test_status_names_a_partial_cell_in_a_precision_this_machine_lacks(tmp_path, no_bfloat16):
    cell = _begun_in_bfloat16(tmp_path / "out")
    assert progress.describe(cell, now=NOW) == (
        "partial",
        f"{CELL}: a rerun resumes it from its checkpoint at step 200; "
        "it began in bfloat16, which this machine cannot run.",
    )


def test_a_sweep_skips_a_cell_in_a_precision_this_machine_lacks_in_one_line_and_keeps_its_files(
    tmp_path, no_bfloat16, capsys
):
    from launch import sweep

    cell = _begun_in_bfloat16(tmp_path / "out")
    before = sorted(os.listdir(cell.workdir))
    assert sweep._sweep([cell], str(tmp_path / "out")) == 0  # Nothing left to run: no Ray is started.
    out = capsys.readouterr().out.splitlines()
    assert out == [
        f"1 cells in {tmp_path / 'out'}: 0 finished, 1 to run.",
        f"skipped {CELL}: it began in bfloat16, which this machine has no matmuls for; it resumes on one that "
        "has them (or delete its folder to rerun it in the sweep's precision).",
    ]
    assert sorted(os.listdir(cell.workdir)) == before  # Its checkpoint is kept for a machine that has them.


def test_negative_threads_are_one_line_before_ray_starts():
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    done = subprocess.run(
        [sys.executable, "launch/sweep.py", "--sweep=sweeps/smoke.py", "--dir=/nonexistent/x", "--threads=-1"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and done.stderr.strip().startswith("error: --threads=-1"), done.stderr
    assert "\n" not in done.stderr.strip()


def _imported_modules(source: str) -> list[str]:
    """Every module `source` imports, at its top or inside a function: `from a.b import c` names a.b, and a.b.c
    where c is a module."""
    import ast
    import importlib.util

    modules = set()
    for node in ast.walk(ast.parse(open(source).read())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module != "__future__":
            modules.add(node.module)
            if importlib.util.find_spec(node.module).submodule_search_locations:  # A package: its modules too.
                names = (f"{node.module}.{alias.name}" for alias in node.names)
                modules.update(name for name in names if importlib.util.find_spec(name) is not None)
    return sorted(modules)


@pytest.mark.parametrize("flag", ["--ray_address=127.0.0.1:9", "--status"])
def test_the_sweep_driver_never_imports_torch(tmp_path, flag):
    """Only the cells train: torch's import (seconds) is no part of a sweep's start or of its `--status`. Checked
    on the driver's path up to Ray's start (a cluster that does not answer ends it there) and through a status of
    a partial cell, and for every module `launch/sweep.py` imports (what runs once Ray is up)."""
    source = os.path.join(ROOT, "launch", "sweep.py")
    modules = _imported_modules(source)
    out = tmp_path / "out"
    if flag == "--status":  # A partial cell, with a checkpoint: the status reads its files.
        workdir = _cells(out)[0].workdir  # The smoke sweep's first cell.
        _train_csv(workdir, 150)
        _checkpoint(workdir, 100)
    argv = [source, "--sweep=sweeps/smoke.py", f"--dir={out}", flag]
    probe = (
        "import atexit, runpy, sys; "
        f"atexit.register(lambda: ([__import__(m) for m in {modules!r}], print('torch:', 'torch' in sys.modules))); "
        f"sys.argv = {argv!r}; runpy.run_path({source!r}, run_name='__main__')"
    )
    done = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=300)
    if flag == "--status":
        assert "resumes it from its checkpoint at step 100" in done.stdout, done.stdout + done.stderr
    else:
        assert "cannot reach Ray at 127.0.0.1:9" in done.stderr, done.stderr  # It went as far as Ray's start.
    assert "torch: False" in done.stdout, (modules, done.stdout, done.stderr)
    for module in ("launch.training.signals", "launch.sweeping.cell", "launch.sweeping.progress"):
        assert module in modules, modules
