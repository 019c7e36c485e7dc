"""The pages' generated pieces, from small hand-written logs: the learner table, a study's status line and machines."""

import json
import math
import os
import pathlib

import pytest

from eval.results.learners import learner_stats, learners_table
from eval.results.page import cells_status, machines_table

TRAIN = "step,episode,episode_return,alpha,entropy,q,log_std_at_max,mu_abs_max\n"


def _run(root, agent, seed, rows, variant="", estimator=None, tuned=False):
    run = root / f"{agent}{variant}" / f"seed{seed}"
    os.makedirs(run / "metrics")
    agent_config = {"name": agent, **({"entropy_estimator": estimator} if estimator else {})}
    if tuned:
        agent_config.update(tune_alpha=True, target_entropy=None)
    config = {"env": "dmc:cartpole-swingup", "agent": agent_config, "variant": variant, "seed": seed}
    (run / "config.json").write_text(json.dumps(config))
    (run / "metrics" / "eval.csv").write_text("step,eval_return_mean\n100000,1.0\n")
    (run / "metrics" / "train.csv").write_text(TRAIN + "".join(f"{','.join(map(str, r))}\n" for r in rows))


def test_the_learner_table_reads_the_last_episode_before_the_budget_and_names_near_uniform_policies(tmp_path):
    uniform = math.log(2)  # cartpole has one action dimension.
    # sspg: the row at 100000 counts, the one past the budget does not; entropy 0.68, 0.013 nats below uniform.
    _run(tmp_path, "sspg", 0, [(99000, 99, 1, 0.2, 0.1, 5.0, 0, 1), (100000, 100, 1, 0.2, 0.68, 27.0, 0, 2)])
    _run(tmp_path, "sspg", 1, [(100000, 100, 1, 0.2, 0.68, 29.0, 0.5, 4), (101000, 101, 1, 0.2, -3.0, 99.0, 1, 9)])
    # sac: a seed short of the budget (its last episode ends at 50000) is left out.
    _run(tmp_path, "sac", 0, [(100000, 100, 1, 0.01, -1.0, 60.0, 0, 0.5)], tuned=True)
    _run(tmp_path, "sac", 1, [(50000, 50, 1, 0.05, 0.0, 30.0, 0, 0.5)], tuned=True)
    # The authors' preset reports the pre-tanh Gaussian's entropy: 3.4 is above A log 2 and means nothing against it.
    _run(tmp_path, "sspg", 0, [(100000, 100, 1, 0.2, 3.4, 5.0, 1.0, 800)], "official", "gaussian")
    text = learners_table(learner_stats([str(tmp_path)], 100_000), 100_000)
    # A fixed alpha has no target; SAC's tuned one targets -|A| = -1, and its entropy -1.00 sits on it.
    sspg = f"| dmc:cartpole-swingup | sspg | 2 | 0.2 | 0.68 | - | - | {uniform:.2f} | {uniform - 0.68:.2f} | 0.25 | 3 |"
    assert sspg + " 28.0 |" in text
    sac = f"| dmc:cartpole-swingup | sac | 1 | 0.01 | -1.00 | -1 | +0.00 | {uniform:.2f} | {uniform + 1:.2f} | 0.00 |"
    assert sac + " 0.5 | 60.0 |" in text
    official = f"| dmc:cartpole-swingup | sspg:official | 1 | 0.2 | 3.40 | - | - | {uniform:.2f} | - | 1.00 | 800 |"
    assert official + " 5.0 |" in text
    assert f"in training: sspg on cartpole-swingup ({uniform - 0.68:.2f} nats below).\n" in text
    note = 'sspg:official reports the entropy of its pre-tanh Gaussian (`agent.entropy_estimator="gaussian"`, '
    assert text.rstrip().endswith(note + "the authors' choice), which A log 2 does not bound, so no gap is given.")


def test_the_status_line_counts_finished_cells_by_the_precision_they_ran_in(tmp_path):
    from launch.sweeping import grid, sweep_file

    sweep = sweep_file.load_python_file("sweeps/smoke.py", "sweep file").get_config()  # 2 tasks x 2 agents x 2 seeds.
    cells = grid.expand(sweep, str(tmp_path / "out"), check=False)
    for cell, precision in zip(cells, ["bfloat16", "float32", "float32"]):
        workdir = pathlib.Path(cell.workdir)
        os.makedirs(workdir / "metrics")
        (workdir / "cell.json").write_text(json.dumps({"steps": 300}))
        (workdir / "config.json").write_text(json.dumps({"precision": precision}))
        (workdir / "metrics" / "eval.csv").write_text("step,eval_return_mean\n300,1\n")
    os.makedirs(os.path.join(cells[3].workdir, "metrics"))  # Started, with no record: not finished.
    assert (
        cells_status(cells)
        == "Cells finished: 3 of 8 (a cell is one task x arm x 1 seed; 2 in float32, 1 in bfloat16).\n"
    )
    assert cells_status(cells[4:]) == "Cells finished: 0 of 4 (a cell is one task x arm x 1 seed).\n"


def test_the_machines_table_names_each_machine_and_says_not_recorded_for_old_cells(tmp_path):
    records = [
        {"steps": 1, "cpu": "AMD EPYC, 2 cores, AVX2"},  # Before torch and threads were recorded.
        {"steps": 1, "cpu": "AMD EPYC, 2 cores, AVX2"},
        {"steps": 1, "cpu": "Xeon, 2 cores, AMX", "torch": "2.13.0+cpu", "threads": 1},
        {"steps": 1},  # Before the CPU was.
    ]
    dirs = []
    for i, record in enumerate(records):
        os.makedirs(tmp_path / f"c{i}")
        (tmp_path / f"c{i}" / "cell.json").write_text(json.dumps(record))
        dirs.append(str(tmp_path / f"c{i}"))
    assert machines_table(dirs).splitlines()[2:] == [
        "| AMD EPYC, 2 cores, AVX2 | not recorded | not recorded | 2 |",
        "| Xeon, 2 cores, AMX | 2.13.0+cpu | 1 | 1 |",
        "| not recorded | not recorded | not recorded | 1 |",
    ]
    assert machines_table(dirs[:2]) == ""  # All alike: nothing to tell apart.


def _sweep_files_and_their_folders():
    """Each sweep file with the results folder its docstring's command names (`--dir=benchmarks/results/...`)."""
    import re

    root = pathlib.Path(__file__).resolve().parent.parent
    for path in sorted((root / "sweeps").glob("*.py")):
        found = re.search(r"--dir=(benchmarks/results/\S+)", path.read_text())
        if found:
            yield path, root / found.group(1)


def test_every_committed_campaign_folder_is_claimed_by_its_sweep_file():
    """A clone can finish a committed campaign with the command RESULTS.md names: the folder's `sweep.json`
    must be there and be its sweep file's (a folder of cells without one is refused at the door)."""
    import runpy

    from launch.sweeping import records

    checked = 0
    for sweep_file, folder in _sweep_files_and_their_folders():
        if not folder.is_dir():
            continue  # Not started: the first run makes it.
        assert (folder / records.SWEEP_FILE).is_file(), f"{folder} holds cells but no {records.SWEEP_FILE}"
        records.claim(str(folder), runpy.run_path(str(sweep_file))["get_config"]())  # Raises if not this sweep's.
        checked += 1
    assert checked >= 3  # dmc100k, dmc100k_official and gym100k are committed.


def test_committed_logs_and_pages_name_no_machines_paths():
    """A cell copied from a campaign's folder keeps that folder in its configs and logs unless rewritten: the
    committed ones say `benchmarks/results/...` (as the sweep would have, run there) and `<python>`."""
    import re
    import subprocess

    root = pathlib.Path(__file__).resolve().parent.parent
    listed = subprocess.run(
        ["git", "ls-files", "benchmarks/results", "docs", "RESULTS.md"], cwd=root, capture_output=True, text=True
    )
    if listed.returncode != 0:
        pytest.skip("not a git checkout")
    machine_path = re.compile(r"(^|[^\w.])/(work|root|home|Users|mnt)/")
    found = []
    for name in listed.stdout.split():
        if name.endswith((".json", ".txt", ".md")):
            for number, line in enumerate((root / name).read_text(errors="replace").splitlines(), 1):
                if machine_path.search(line):
                    found.append(f"{name}:{number}")
    assert not found, found[:5]
