"""Folders you did not write, and logs damaged since: a workdir someone else gave you runs no code (an import path
in its saved config that points into a run's, a sweep's or a results folder is refused before anything is imported,
by every entry point); a run writes only checkpoints of its own; history cut from a log is named on a resume; a
damaged committed study is refused rather than paged in silence."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import torch

import import_paths
from tests.fakes import save_edited_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Imported, it leaves a marker: a test asserts the file is absent, not that some message was printed.
EVIL = """
import os
open(os.environ["FOREIGN_MARKER"], "w").write("ran")

def make(time_limit=10, random=None, environment_kwargs=None):
    raise SystemExit("never reached")
"""


def _run(*args, env=None, cwd=ROOT):
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL
    )


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    """A real smoke run's workdir, handed over with `env` in config.json and checkpoint naming a module in it."""
    holder = tmp_path_factory.mktemp("given")
    workdir = holder / "foreign"
    done = _run(
        "launch/run.py",
        "--config=configs/smoke.py",
        f"--config.workdir={workdir}",
        "--config.num_steps=200",
        "--config.progress=False",
    )
    assert done.returncode == 0, done.stderr
    (workdir / "__init__.py").write_text("")
    (workdir / "evil.py").write_text(EVIL)
    path = "foreign.evil:make"
    config = json.loads((workdir / "config.json").read_text())
    config["env"] = path
    (workdir / "config.json").write_text(json.dumps(config))
    checkpoint = workdir / "checkpoints" / "ckpt-200.pt"
    state = torch.load(checkpoint, weights_only=True)
    saved = json.loads(state["config"])
    saved["env"] = path
    state["config"] = json.dumps(saved, sort_keys=True)
    save_edited_checkpoint(state, checkpoint)
    marker = holder / "marker"
    # The attacker's best case: the folder holding the workdir is on the user's PYTHONPATH, so it imports.
    env = {**os.environ, "PYTHONPATH": str(holder), "FOREIGN_MARKER": str(marker)}
    return workdir, env, marker


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "entry",
    [
        pytest.param(lambda w: ["eval/render.py", "--ckpt", str(w), "--max-steps", "5"], id="render"),
        pytest.param(
            lambda w: ["launch/run.py", "--config=configs/smoke.py", f"--config.workdir={w}", "--config.num_steps=400"],
            id="resume",
        ),
        pytest.param(
            lambda w: ["launch/run.py", "--config=configs/smoke.py", f"--config.workdir={w}", "--show"], id="show"
        ),
        pytest.param(lambda w: ["eval/table.py", str(w)], id="table"),
    ],
)
def test_a_planted_module_in_a_foreign_workdir_is_never_executed(foreign, entry):
    workdir, env, marker = foreign
    done = _run(*entry(workdir), env=env)
    assert not marker.exists(), f"the planted module ran: {done.stdout[-500:]} {done.stderr[-500:]}"
    said = [line for line in done.stderr.splitlines() if "foreign.evil" in line]
    assert len(said) <= 1, done.stderr  # A reader that needs the code refuses it in one line; others need none.


def test_the_resolver_refuses_a_run_folder_a_sweep_folder_and_the_checkouts_output_folders(tmp_path, monkeypatch):
    marker = tmp_path / "marker"
    monkeypatch.setenv("FOREIGN_MARKER", str(marker))
    planted = []
    for name, files in [
        ("a_run", ("config.json", "metrics/")),
        ("a_sweep", ("sweep.json",)),
        ("a_cell", ("cell.json",)),
    ]:
        folder = tmp_path / name
        (folder / "deep").mkdir(parents=True)
        for file in files:
            if file.endswith("/"):
                (folder / file).mkdir()
            else:
                (folder / file).write_text("{}")
        (folder / "deep" / f"evil_{name}.py").write_text(EVIL)
        planted.append(f"evil_{name}:make")
        monkeypatch.syspath_prepend(str(folder / "deep"))
    runs = os.path.join(ROOT, "runs", f"_planted_{os.getpid()}")
    os.makedirs(runs)
    try:
        with open(os.path.join(runs, f"evil_runs_{os.getpid()}.py"), "w") as f:
            f.write(EVIL)
        monkeypatch.syspath_prepend(runs)
        planted.append(f"evil_runs_{os.getpid()}:make")
        for path in planted:
            with pytest.raises(import_paths.UntrustedPathError) as caught:
                import_paths.resolve(path, "env")
            assert "\n" not in str(caught.value) and "PYTHONPATH" in str(caught.value)
    finally:
        import shutil

        shutil.rmtree(runs)
    assert not marker.exists()


def test_a_package_of_the_users_own_still_resolves(tmp_path, monkeypatch):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "__init__.py").write_text("")
    (tmp_path / "mine" / "tasks.py").write_text("def make():\n    return 7\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert import_paths.resolve("mine.tasks:make", "env")() == 7


@pytest.mark.parametrize("link", ["folder", "file"])
def test_a_run_refuses_checkpoints_that_resolve_outside_its_workdir(tmp_path, link):
    from configs import smoke
    from launch.training import train
    from launch.training.resolve import ConfigError

    other = tmp_path / "other" / "checkpoints"
    other.mkdir(parents=True)
    (other / "ckpt-200.pt").write_bytes(b"theirs")
    workdir = tmp_path / "mine"
    workdir.mkdir()
    if link == "folder":
        (workdir / "checkpoints").symlink_to(other)
    else:
        (workdir / "checkpoints").mkdir()
        (workdir / "checkpoints" / "ckpt-200.pt").symlink_to(other / "ckpt-200.pt")
    config = smoke.get_config()
    config.workdir = str(workdir)
    with pytest.raises(ConfigError, match="resolves outside this run's workdir"):
        train.setup(config)
    assert (other / "ckpt-200.pt").read_bytes() == b"theirs"  # Neither written nor pruned.


def test_training_rows_cut_from_the_middle_of_train_csv_are_named_on_a_resume(tmp_path):
    from launch.training import history

    (tmp_path / "metrics").mkdir()
    rows = [(100 * e, e) for e in (1, 2, 3, 6, 7)]  # Episodes 4 and 5 deleted by hand.
    (tmp_path / "metrics" / "train.csv").write_text(
        "step,episode,episode_return\n" + "".join(f"{s},{e},1.0\n" for s, e in rows)
    )
    (tmp_path / "metrics" / "eval.csv").write_text("step,eval_return_mean\n700,1.0\n")
    said = history.gaps({"eval_every": 700}, [str(tmp_path)], 700, 100)
    assert len(said) == 1 and "has no rows for episodes 4 to 5 (2 missing)" in said[0], said
    whole = tmp_path / "whole"
    (whole / "metrics").mkdir(parents=True)
    (whole / "metrics" / "train.csv").write_text("step,episode,episode_return\n100,1,1.0\n200,2,1.0\n")
    (whole / "metrics" / "eval.csv").write_text("step,eval_return_mean\n200,1.0\n")
    assert history.gaps({"eval_every": 200}, [str(whole)], 200, 100) == []


def _cut(path):
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:-2]))  # The last evaluations gone: the cell no longer reaches its budget.


def _edit_last_return(path):
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[-1].split(",")
    fields[1] = str(float(fields[1]) + 100.0)  # A better last evaluation, written by hand.
    path.write_text("".join(lines[:-1]) + ",".join(fields))


@pytest.mark.parametrize(
    "damage, said",
    [
        (lambda cell: (cell / "seed2" / "metrics" / "eval.csv").unlink(), "files do not agree"),
        (lambda cell: _cut(cell / "seed0" / "metrics" / "eval.csv"), "files do not agree"),
        (lambda cell: (cell / "cell.json").write_text("{not json"), "files do not agree"),
        (lambda cell: (cell.parent.parent / "stray-arm" / "seeds0-4").mkdir(parents=True), "is not a cell of"),
        (lambda cell: _edit_last_return(cell / "seed3" / "metrics" / "eval.csv"), "where cell.json recorded"),
    ],
)
def test_a_damaged_committed_study_is_refused_not_paged_in_silence(tmp_path, monkeypatch, damage, said):
    import shutil

    from eval.results import page

    results = tmp_path / "results"
    shutil.copytree(os.path.join(ROOT, "benchmarks", "results", "sac_parity"), results / "sac_parity")
    monkeypatch.setattr(page, "RESULTS", str(results))
    assert len(page.study_cells("sac_parity")) == 5  # The copy as committed reads.
    damage(results / "sac_parity" / "gym_Hopper-v4" / "sac" / "seeds0-4")
    with pytest.raises(page.ResultsError, match=said) as caught:
        page.study_cells("sac_parity")
    assert "\n" not in str(caught.value)
