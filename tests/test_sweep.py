"""Sweeps on a real local Ray: a 2 x 2 x 2 grid and its table, reruns, a killed cell, a failing cell, bad input."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from launch.sweeping.machine import cpu
from launch.training import checkpoints
from launch.training.train import train
from tests.fakes import smoke_config, sweep_in_process, sweep_serially

# Sweeps start a local Ray each: the Ray tests run on one test worker, never two Rays at once, in the slow tier.
pytestmark = [pytest.mark.xdist_group("ray"), pytest.mark.slow]

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP = os.path.join(ROOT, "launch", "sweep.py")
GRID = ("dmc:cartpole-swingup", "dmc:point_reach-easy"), ("sspg", "sac"), (0, 1)


def _sweep(*args, timeout=900, cwd=ROOT):
    cmd = [sys.executable, SWEEP, *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _sweep_here(monkeypatch, capsys, *args) -> subprocess.CompletedProcess:
    """`_sweep`'s answer from a driver in this process, its cells one after another (`tests/fakes.py::SerialRay`):
    for a test of what the driver makes of a sweep file, where Ray is not what it checks."""
    code = sweep_serially(monkeypatch, *args)
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["sweep.py", *args], code, out, err)


def _sweep_file(tmp_path, name="sweep.py", **fields):
    values = {"base": "configs/smoke.py", "envs": ["dmc:cartpole-swingup"], "agents": ["sspg"], "seeds": [0]}
    values.update(fields)
    body = "\n".join(f"    sweep.{k} = {v!r}" for k, v in values.items())
    path = tmp_path / name
    path.write_text(
        f"from ml_collections import config_dict\n\n\ndef get_config():\n"
        f"    sweep = config_dict.ConfigDict()\n{body}\n    return sweep\n"
    )
    return str(path)


def _table_page(directory, tmp_path):
    """The page `eval/table.py` writes for a sweep's folder."""
    table = subprocess.run(
        [sys.executable, "eval/table.py", directory, "--out", str(tmp_path / "table")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert table.returncode == 0, table.stderr
    return open(str(tmp_path / "table") + ".md").read()


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def smoke_sweep(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp("sweep") / "out")
    done = _sweep("--sweep=sweeps/smoke.py", f"--dir={directory}")
    assert done.returncode == 0, done.stdout + done.stderr
    return directory, done.stdout


def _cell(directory, env, agent, seed):
    return os.path.join(directory, env.replace(":", "_"), agent, f"seed{seed}")


def test_the_smoke_sweep_completes_every_cell(smoke_sweep):
    directory, out = smoke_sweep
    envs, agents, seeds = GRID
    for env in envs:
        for agent in agents:
            for seed in seeds:
                cell = _cell(directory, env, agent, seed)
                with open(os.path.join(cell, "cell.json")) as f:
                    record = json.load(f)
                assert record["steps"] == 300 and record["cpu"] == cpu()  # Its seconds name their machine.
                assert record["torch"] == torch.__version__ and record["threads"] >= 1
                # At the driver's priority, not Ray's default 15: a niced cell gives way to anything beside it.
                assert record["niceness"] == os.nice(0)
                # What shared the machine with it: the driver's limit of cells at once, there to read its seconds by.
                assert 1 <= record["concurrent"] <= len(envs) * len(agents) * len(seeds), record
                with open(os.path.join(cell, "config.json")) as f:
                    config = json.load(f)
                assert (config["env"], config["agent"]["name"], config["seed"]) == (env, agent, seed)
                # Its name says its task and arm (a W&B or TensorBoard label), not the base config's task.
                assert config["name"] == f"{env.partition(':')[2]}-{agent}", config["name"]
                assert int(_rows(os.path.join(cell, "metrics", "eval.csv"))[-1]["step"]) == 300
                assert f"done {env} {agent} seed {seed}: eval return" in out
    assert "[8/8, elapsed" in out
    # The smoke base's 50-step episodes apply to every task: said before any cell runs.
    assert "note: dmc:cartpole-swingup: episodes end at 50 steps (time_limit, from the sweep's base" in out
    assert "the task's own at 1000" in out and out.index("note: dmc:cartpole") < out.index("done ")


def _by_hand(values):
    values = np.sort(values)
    cut = int(np.floor(0.25 * len(values)))
    return values.mean(), values[cut : len(values) - cut].mean()  # Mean and IQM (25% trimmed from each end).


def test_the_table_holds_the_numbers_of_the_csvs(smoke_sweep, tmp_path):
    directory, _ = smoke_sweep
    out = str(tmp_path / "results")
    done = subprocess.run(
        [sys.executable, os.path.join(ROOT, "eval", "table.py"), directory, "--out", out],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    table = open(out + ".md").read()
    assert os.path.getsize(out + ".png") > 0
    envs, agents, seeds = GRID
    finals = {}
    for env in envs:
        for agent in agents:
            finals[env, agent] = np.array(
                [
                    float(
                        _rows(os.path.join(_cell(directory, env, agent, s), "metrics", "eval.csv"))[-1][
                            "eval_return_mean"
                        ]
                    )
                    for s in seeds
                ]
            )
            mean, iqm = _by_hand(finals[env, agent])
            section = table[table.index(f"### {env} at 300 steps") :]
            # Two seeds: the row says its interval spans their values (a bootstrap of two can do no more).
            row = re.search(
                rf"\| {agent} \| 2 \(the interval spans its 2 seeds' values\) \| (\S+) \[(\S+), (\S+)\] \| (\S+) \[",
                section,
            )
            assert row, section
            assert float(row.group(1)) == pytest.approx(mean, rel=5e-3, abs=1e-3)
            assert float(row.group(2)) <= float(row.group(1)) <= float(row.group(3))
            assert float(row.group(4)) == pytest.approx(iqm, rel=5e-3, abs=1e-3)
    # 300 steps of 2 seeds: each task's best mean is near zero or within its noise, so no aggregate
    # divides by it (the arithmetic of one is tests/test_table.py's).
    (line,) = [line for line in table.splitlines() if line.startswith("No aggregate")]
    assert "dividing by the best mean would magnify noise" in line
    for env in envs:
        best = max(finals[env, a].mean() for a in agents)
        assert f"{env} (best mean {best:.3g}, " in line


def test_a_rerun_leaves_finished_cells_untouched(smoke_sweep):
    directory, _ = smoke_sweep
    before = {}  # Every file of the cells (the driver's own lock is rewritten by each driver).
    for root, _, files in os.walk(directory):
        for name in files:
            if name != "sweep.lock":
                before[os.path.join(root, name)] = os.stat(os.path.join(root, name)).st_mtime_ns
    done = _sweep("--sweep=sweeps/smoke.py", f"--dir={directory}")
    assert done.returncode == 0, done.stderr
    assert "8 cells" in done.stdout and "8 finished, 0 to run" in done.stdout
    after = {p: os.stat(p).st_mtime_ns for p in before}
    assert after == before


def test_a_killed_cell_is_retried_and_resumes_to_the_same_result(tmp_path):
    overrides = {"num_steps": 900, "eval_every": 300, "checkpoint_every": 100}
    sweep = _sweep_file(tmp_path, overrides=overrides)
    directory = str(tmp_path / "out")
    proc = subprocess.Popen(
        [sys.executable, SWEEP, f"--sweep={sweep}", f"--dir={directory}", "--max_retries=2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    cell = _cell(directory, "dmc:cartpole-swingup", "sspg", 0)
    deadline, killed = time.time() + 600, False
    while time.time() < deadline and proc.poll() is None:
        found = checkpoints.list_checkpoints(os.path.join(cell, "checkpoints"))
        if found and int(os.path.basename(found[-1])[5:-3]) >= 500:
            pid = int(open(os.path.join(cell, ".lock")).read().split()[0])
            os.kill(pid, signal.SIGKILL)  # The Ray worker running the cell.
            killed = True
            break
        time.sleep(0.05)
    out, err = proc.communicate(timeout=900)
    assert killed, "the cell finished before it could be killed"
    assert proc.returncode == 0, out + err
    log = open(os.path.join(cell, "log.txt")).read()
    # Each part names the machine it ran on: a cell resumed elsewhere says where its seconds went.
    assert log.count("--- cell started") == 2 and log.count(f", on {cpu()})\n") == 2
    straight = train(smoke_config(tmp_path / "straight", **overrides))
    a = _rows(os.path.join(straight["workdir"], "metrics", "eval.csv"))
    b = _rows(os.path.join(cell, "metrics", "eval.csv"))
    assert [(r["step"], r["eval_return_mean"]) for r in a] == [(r["step"], r["eval_return_mean"]) for r in b]


def test_sigterm_stops_the_sweep_with_a_checkpoint_and_a_rerun_finishes_it(tmp_path):
    # A sweep in the background ignores Ctrl-C's SIGINT, so `kill PID` is how it is stopped. One cell at a
    # time, so one runs and the other waits: a stop must not trip over the cell that has not started. One
    # thread a cell: a cell on both cores beside the other test worker made this test 4x slower than alone
    # (benchmarks/results/test_durations.txt).
    overrides = {"num_steps": 900, "eval_every": 300, "checkpoint_every": 100, "threads": 1}
    sweep = _sweep_file(tmp_path, seeds=[0, 1], overrides=overrides)
    directory = str(tmp_path / "out")
    args = [f"--sweep={sweep}", f"--dir={directory}", "--max_concurrent=1"]
    proc = subprocess.Popen(
        [sys.executable, SWEEP, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    cell = _cell(directory, "dmc:cartpole-swingup", "sspg", 0)
    deadline = time.time() + 600
    while time.time() < deadline and proc.poll() is None:
        if checkpoints.list_checkpoints(os.path.join(cell, "checkpoints")):
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 130, out + err
    assert "Stopped; rerun the same command to resume." in out and "Traceback" not in err, err
    assert not os.path.exists(os.path.join(cell, "cell.json"))
    assert not os.path.exists(_cell(directory, "dmc:cartpole-swingup", "sspg", 1))  # Never submitted.
    final = os.path.realpath(os.path.join(cell, "checkpoints", "latest"))
    saved = torch.load(final, weights_only=True)
    stopped = saved["loop"]["total_steps"]
    assert stopped == int(os.path.basename(final)[5:-3]) < 900  # Written where the cell stopped.
    done = _sweep(*args)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 finished, 2 to run" in done.stdout
    record = json.load(open(os.path.join(cell, "cell.json")))
    assert record["steps"] == 900
    rows = _rows(os.path.join(cell, "metrics", "eval.csv"))
    assert [int(r["step"]) for r in rows] == list(range(300, 901, 300))  # Resumed: no eval lost or written twice.
    # Its cost counts the part before the stop: the run's clock, as its last evaluation read it.
    # As the CSV writes it (6 significant digits, which may round the last evaluation's clock up).
    assert float(f"{record['run_seconds']:.6g}") >= float(rows[-1]["wall_time"]) > saved["wall_time"]


class _LateStartingRay:
    """One cell, submitted but not started: it starts on the first wait, removing a stop file as `train` does
    at its start, and returns once it sees one."""

    def __init__(self, workdir: str):
        self.stop, self.started = os.path.join(workdir, "STOP"), False

    def wait(self, refs, num_returns, timeout):
        if not self.started:
            self.started = True
            os.remove(self.stop)
            return [], refs
        return (refs, []) if os.path.exists(self.stop) else ([], refs)


def test_a_stop_reaches_a_cell_that_starts_after_it(tmp_path):
    from types import SimpleNamespace

    from launch import sweep

    workdir = str(tmp_path / "cell")  # Not created yet: the cell has not started.
    ray, running = _LateStartingRay(workdir), {"ref": SimpleNamespace(workdir=workdir)}
    sweep._stop(ray, running, "STOP", timeout=5, every=0.01)
    assert ray.started and running == {}


def test_a_cell_failing_on_a_user_error_is_reported_once_and_the_others_complete(tmp_path):
    """A checkpoint that cannot be written is a user error: a retry could not fix it, so none is made
    (a crashed cell is retried: `test_a_killed_cell_is_retried_and_resumes_to_the_same_result`)."""
    sweep = _sweep_file(tmp_path, seeds=[0, 1], overrides={"num_steps": 200, "checkpoint_every": 100})
    directory = str(tmp_path / "out")
    bad = _cell(directory, "dmc:cartpole-swingup", "sspg", 1)
    os.makedirs(bad)
    open(os.path.join(bad, "checkpoints"), "w").close()  # Its checkpoints cannot be written.
    # The directory is the sweep's: claim it as this sweep would, before blocking one cell.
    from ml_collections import config_dict

    from launch.sweeping import records

    spec = config_dict.ConfigDict(
        {"base": "configs/smoke.py", "overrides": {"num_steps": 200, "checkpoint_every": 100}}
    )
    with open(os.path.join(directory, "sweep.json"), "w") as f:
        json.dump(records.identity(spec), f)
    done = _sweep(f"--sweep={sweep}", f"--dir={directory}", "--max_retries=1")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "failed dmc:cartpole-swingup sspg seed 1: " in done.stdout and "retries" not in done.stdout
    assert "checkpoints is a file, not a folder" in done.stdout  # Found at the start (round 4), not at the first save.
    assert f"log: {os.path.join(bad, 'log.txt')}" in done.stdout
    assert open(os.path.join(bad, "log.txt")).read().count("--- cell started") == 1
    assert os.path.exists(os.path.join(_cell(directory, "dmc:cartpole-swingup", "sspg", 0), "cell.json"))


def test_a_relative_dir_is_rooted_where_the_sweep_runs_and_recorded_as_given(tmp_path):
    # Ray's workers start in a folder of their own; the cells must still land under the sweep's working
    # directory, and config.json must name no machine's path, so committed logs are portable.
    sweep = _sweep_file(tmp_path, overrides={"num_steps": 200, "checkpoint_every": 100})
    done = _sweep(f"--sweep={sweep}", "--dir=out/../out", cwd=str(tmp_path))
    assert done.returncode == 0, done.stdout + done.stderr
    cell = os.path.join("out", "dmc_cartpole-swingup", "sspg", "seed0")
    assert json.load(open(tmp_path / cell / "cell.json"))["steps"] == 200
    assert json.load(open(tmp_path / cell / "config.json"))["workdir"] == cell
    assert not os.path.exists(os.path.join(ROOT, "out"))


BAD_SWEEPS = [
    ({"seed": [0]}, "unknown field 'seed'"),
    ({"envs": ["dmc:walker-wlak"]}, "dmc:walker-walk"),
    ({"agents": ["offical"]}, "offical"),
    ({"overrides": {"num_stepz": 10}}, "sweep override 'num_stepz' is not a config field (did you mean 'num_steps'?)"),
    ({"overrides": {"agent": {"tau": 5.0}}}, "agent.tau must be in (0, 1]"),
    ({"overrides": {"agent": {"alhpa": 0.1}}}, "sweep override 'agent.alhpa' is not a config field"),
    ({"overrides": {"precision": "fp16"}}, "precision must be one of ('float32', 'bfloat16', 'auto')"),
    ({"seeds": [0, 0]}, "duplicates"),
    ({"base": "configs/walkr.py"}, "configs/walkr.py is not a config file for the sweep's base"),
    # Named arms: a misspelt field, an unknown config, a bad shape or name, an arm that is not defined.
    (
        {"agents": ["sac-fixed"], "arms": {"sac-fixed": {"config": "sac", "overrides": {"agent": {"tune_alph": 0}}}}},
        "sweep arm 'sac-fixed': override 'agent.tune_alph' is not a config field (did you mean 'agent.tune_alpha'?)",
    ),
    ({"agents": ["x"], "arms": {"x": {"config": "sacc"}}}, "sweep arm 'x' (config 'sacc')"),
    ({"agents": ["x"], "arms": {"x": {"config": "sac", "overides": {}}}}, "(did you mean 'overrides' for 'overides'?)"),
    ({"agents": ["sac"], "arms": {"sac": {"config": "sac"}}}, "has an agent's or preset's own name"),
    ({"agents": ["td3-fujimoto"], "arms": {"td3-fujimoto": {"config": "td3"}}}, "has an agent's or preset's own name"),
    ({"agents": ["a/b"], "arms": {"a/b": {"config": "sac"}}}, "must be a plain folder name"),
    ({"agents": ["sac-fixd"], "arms": {"sac-fixed": {"config": "sac"}}}, "sweep agent 'sac-fixd'"),
    ({"agents": ["sspg", "sspg"]}, "sweep.agents holds duplicates"),
]


@pytest.mark.parametrize("fields,fragment", BAD_SWEEPS)
def test_bad_sweeps_are_one_line_before_any_cell_starts(tmp_path, fields, fragment):
    directory = tmp_path / "out"
    done = _sweep(f"--sweep={_sweep_file(tmp_path, **fields)}", f"--dir={directory}")
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert fragment in lines[0]
    assert not directory.exists()


def test_a_dir_of_another_sweep_and_an_unreachable_cluster_are_refused(smoke_sweep, tmp_path):
    directory, _ = smoke_sweep
    other = _sweep_file(tmp_path, overrides={"num_steps": 400})
    done = _sweep(f"--sweep={other}", f"--dir={directory}")
    assert done.returncode == 2 and "holds another sweep's cells" in done.stderr.splitlines()[-1]
    done = _sweep(f"--sweep={other}", f"--dir={tmp_path / 'new'}", "--ray_address=127.0.0.1:1")
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and lines[-1].startswith("error: cannot reach Ray at 127.0.0.1:1"), done.stderr


def test_a_local_ray_that_does_not_start_is_one_line_and_runs_nothing(tmp_path, monkeypatch, capsys):
    from launch import sweep

    def no_ray(threads):  # What ray.init raises when its processes time out on a loaded machine.
        raise Exception("The current node timed out during startup. This could happen because some of the raylet\n...")

    monkeypatch.setattr(sweep, "_start_ray", no_ray)
    code = sweep_in_process(f"--sweep={_sweep_file(tmp_path)}", f"--dir={tmp_path / 'out'}")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("error: cannot start Ray: The current node timed out during startup.")
    assert not any(name not in ("sweep.json", "sweep.lock") for name in os.listdir(tmp_path / "out"))


def test_a_local_rays_token_lives_only_as_long_as_it(monkeypatch):
    """The token made for a sweep is in its processes' environment while Ray runs, and gone after."""
    import ray

    from launch.sweeping.local_ray import LocalRay

    monkeypatch.delenv("RAY_AUTH_TOKEN", raising=False)
    monkeypatch.delenv("RAY_AUTH_MODE", raising=False)
    seen = []

    def init(**kwargs):
        seen.append(os.environ.get("RAY_AUTH_TOKEN"))
        raise RuntimeError("no Ray in this test")

    monkeypatch.setattr(ray, "init", init)
    with pytest.raises(RuntimeError, match="no Ray"):
        LocalRay(1).__enter__()
    assert seen and len(seen[0]) == 64  # Made for it: 32 random bytes.
    assert "RAY_AUTH_TOKEN" not in os.environ


def test_a_local_rays_env_is_what_its_processes_start_with_and_is_undone_after(monkeypatch):
    """The variables given reach Ray's processes through the environment its raylet starts with, not a
    runtime_env (which makes Ray start new workers for the first cells); the driver's own are restored."""
    import ray

    from launch.sweeping.local_ray import LocalRay

    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.delenv("SWEEP_TEST_VAR", raising=False)
    seen = []

    def init(**kwargs):
        seen.append((os.environ.get("MUJOCO_GL"), os.environ.get("SWEEP_TEST_VAR"), "runtime_env" in kwargs))
        raise RuntimeError("no Ray in this test")

    monkeypatch.setattr(ray, "init", init)
    with pytest.raises(RuntimeError, match="no Ray"):
        LocalRay(1, {"MUJOCO_GL": "egl", "SWEEP_TEST_VAR": "1"}).__enter__()
    assert seen == [("egl", "1", False)]
    assert os.environ["MUJOCO_GL"] == "osmesa" and "SWEEP_TEST_VAR" not in os.environ


def test_seed_groups_run_as_one_cell_each_at_the_threads_asked_and_the_table_counts_every_seed(
    tmp_path, monkeypatch, capsys
):
    directory = str(tmp_path / "out")
    # The sweep's configs ask for two threads and --threads for one: one thread, as the other test worker has.
    overrides = {"num_steps": 200, "eval_every": 100, "checkpoint_every": 100, "threads": 2}
    path = _sweep_file(tmp_path, seeds=(0, 1, 2), seeds_per_cell=2, overrides=overrides)
    done = _sweep_here(
        monkeypatch, capsys, f"--sweep={path}", f"--dir={directory}", "--threads=1", "--max_concurrent=1"
    )
    assert done.returncode == 0, done.stdout + done.stderr
    cells = os.path.join(directory, "dmc_cartpole-swingup", "sspg")
    assert sorted(os.listdir(cells)) == ["seed2", "seeds0-1"]  # Two cells: a group of two, and one seed.
    for cell in ("seeds0-1", "seed2"):  # --threads overrides the configs' two threads, and each record says so.
        with open(os.path.join(cells, cell, "cell.json")) as f:
            assert json.load(f)["threads"] == 1
    assert "seeds 0-1" in done.stdout
    for seed_dir in ("seeds0-1/seed0", "seeds0-1/seed1", "seed2"):
        assert len(_rows(os.path.join(cells, seed_dir, "metrics", "eval.csv"))) == 2
    assert re.search(r"\| sspg \| 3 \|", _table_page(directory, tmp_path))
    again = _sweep_here(monkeypatch, capsys, f"--sweep={path}", f"--dir={directory}")
    assert again.returncode == 0 and "2 cells in" in again.stdout and "2 finished, 0 to run" in again.stdout


def test_two_arms_of_one_agent_run_as_separate_cells_labelled_by_arm_and_a_rerun_skips_them(
    tmp_path, monkeypatch, capsys
):
    """`sspg` and `sspg-fixed` (alpha 0.2 fixed) of one agent: two cells, each its own config and row."""
    directory = str(tmp_path / "out")
    overrides = {"num_steps": 200, "eval_every": 100, "checkpoint_every": 100}
    fixed = {"agent": {"tune_alpha": False, "alpha": 0.2}}
    arms = {"sspg-fixed": {"config": "sspg", "overrides": fixed}}
    path = _sweep_file(tmp_path, agents=("sspg", "sspg-fixed"), arms=arms, overrides=overrides)
    done = _sweep_here(monkeypatch, capsys, f"--sweep={path}", f"--dir={directory}")
    assert done.returncode == 0, done.stdout + done.stderr
    cells = os.path.join(directory, "dmc_cartpole-swingup")
    assert sorted(os.listdir(cells)) == ["sspg", "sspg-fixed"]
    learned = json.load(open(os.path.join(cells, "sspg", "seed0", "config.json")))
    pinned = json.load(open(os.path.join(cells, "sspg-fixed", "seed0", "config.json")))
    assert (learned["agent"]["tune_alpha"], learned["agent"]["alpha"], learned["variant"]) == (True, 1.0, "")
    assert (pinned["agent"]["tune_alpha"], pinned["agent"]["alpha"], pinned["variant"]) == (False, 0.2, "sspg-fixed")
    assert (learned["name"], pinned["name"]) == ("cartpole-swingup-sspg", "cartpole-swingup-sspg-fixed")

    def alphas(arm):
        rows = _rows(os.path.join(cells, arm, "seed0", "metrics", "train.csv"))
        return [float(r["alpha"]) for r in rows if r.get("alpha")]

    assert alphas("sspg-fixed") and all(a == pytest.approx(0.2) for a in alphas("sspg-fixed"))
    assert alphas("sspg")[-1] != pytest.approx(1.0)  # Learned: it has moved from its initial value.
    page = _table_page(directory, tmp_path)
    assert re.search(r"\| sspg \| 1 \|", page) and re.search(r"\| sspg-fixed \| 1 \|", page)
    again = _sweep_here(monkeypatch, capsys, f"--sweep={path}", f"--dir={directory}")
    assert again.returncode == 0 and "2 cells in" in again.stdout and "2 finished, 0 to run" in again.stdout
    # The arm redefined under the same name: its finished cell is not passed off as the new arm's.
    arms["sspg-fixed"]["overrides"] = {"agent": {"tune_alpha": False, "alpha": 0.1}}
    changed = _sweep_here(
        monkeypatch,
        capsys,
        f"--sweep={_sweep_file(tmp_path, 'changed.py', agents=('sspg', 'sspg-fixed'), arms=arms, overrides=overrides)}",
        f"--dir={directory}",
    )
    lines = [line for line in changed.stderr.splitlines() if line.strip()]
    assert changed.returncode == 2 and len(lines) == 1, changed.stderr
    assert "cell dmc:cartpole-swingup sspg-fixed seed 0" in lines[0] and "agent.alpha: 0.2 there, 0.1 now" in lines[0]


@pytest.mark.parametrize(
    "env,time_limit,action_repeat,note",
    [
        ("dmc:cartpole-swingup", 50, 1, "episodes end at 50 steps (time_limit, from the sweep's base config or "),
        ("dmc:cartpole-swingup", 250, 4, None),  # The task's own 1000 steps at action repeat 4.
        ("dmc:cartpole-swingup", 200, 4, "the task's own at 250"),
        ("dmc:cartpole-swingup", None, 1, None),
        ("gym:Pendulum-v1", 100, 1, "the task's own at 200"),
        ("gym:Pendulum-v1", 500, 1, None),  # Longer than the task's own: asked for, not inherited.
    ],
)
def test_a_time_limit_shorter_than_a_tasks_own_is_said_per_task(env, time_limit, action_repeat, note):
    from launch.sweeping import checks, grid

    config = {"time_limit": time_limit, "action_repeat": action_repeat}
    cells = [grid.Cell(env, arm, (0,), "unused", config) for arm in ("sspg", "sac")]
    notes = checks.time_limit_notes(cells)
    assert notes == [] if note is None else (len(notes) == 1 and note in notes[0]), notes


@pytest.fixture
def private_env(tmp_path):
    """A home and a temporary directory of the test's own, to see what a sweep leaves in them (the
    temporary one short: Ray's socket paths must fit in 107 bytes)."""
    import shutil
    import tempfile

    short = tempfile.mkdtemp(prefix="t-", dir="/tmp")
    (tmp_path / "home").mkdir()
    yield {**os.environ, "HOME": str(tmp_path / "home"), "TMPDIR": short}, short
    shutil.rmtree(short, ignore_errors=True)


def _ray_folders(temp: str) -> list[str]:
    return [name for name in os.listdir(temp) if name.startswith(("sweep-ray-", "ray"))]


def test_a_killed_driver_leaves_no_ray_process_and_no_ray_folder_and_a_rerun_resumes_its_cell(tmp_path, private_env):
    """A session's end kills the driver; a later session on the same machine reruns the command and goes on."""
    import psutil

    env, temp = private_env
    overrides = {"num_steps": 900, "eval_every": 300, "checkpoint_every": 200, "threads": 1}
    cmd = [sys.executable, SWEEP, f"--sweep={_sweep_file(tmp_path, overrides=overrides)}", f"--dir={tmp_path / 'out'}"]
    driver = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT, env=env)
    cell = _cell(str(tmp_path / "out"), "dmc:cartpole-swingup", "sspg", 0)
    deadline = time.time() + 300
    while time.time() < deadline and driver.poll() is None:
        if checkpoints.list_checkpoints(os.path.join(cell, "checkpoints")):
            break
        time.sleep(0.1)
    ray_processes = psutil.Process(driver.pid).children(recursive=True)
    assert any("DashboardAgent" in p.name() for p in ray_processes), [p.name() for p in ray_processes]
    driver.kill()  # SIGKILL: nothing in the driver runs after it.
    driver.wait()
    deadline = time.time() + 60
    alive = ray_processes
    while alive and time.time() < deadline:
        time.sleep(0.5)
        alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert alive == [], [p.name() for p in alive]
    while _ray_folders(temp) and time.time() < deadline:
        time.sleep(0.5)
    assert _ray_folders(temp) == []
    assert not os.path.exists(os.path.join(cell, "cell.json"))

    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
    assert done.returncode == 0 and "0 finished, 1 to run" in done.stdout, done.stdout + done.stderr
    assert "Resumed" in open(os.path.join(cell, "log.txt")).read()
    # A sweep that ends as it should leaves nothing of Ray's either, and says nothing of it.
    assert _ray_folders(temp) == []
    assert not (tmp_path / "home" / ".ray").exists()  # Its token lived in the processes' environment only.
    assert "Token authentication" not in done.stdout + done.stderr and "Started a local Ray" not in done.stderr
    steps = [int(r["step"]) for r in _rows(os.path.join(cell, "metrics", "eval.csv"))]
    assert steps == [300, 600, 900]  # From its checkpoint: no evaluation lost or written twice.
