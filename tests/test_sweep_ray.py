"""A sweep's local Ray: private to the sweep, its workers import only the project, and nothing of it left after a
killed driver and watchdog."""

import pytest

from tests.cli import started_until, wait_or_kill

# Each test starts a local Ray: with the other Ray tests on one test worker, in the slow tier.
pytestmark = [pytest.mark.xdist_group("ray"), pytest.mark.slow]


def _planted(tmp_path):
    """A `dm_control` package in a folder, which writes a mark if anything imports it."""
    package = tmp_path / "cwd" / "dm_control"
    package.mkdir(parents=True)
    mark = tmp_path / "imported"
    (package / "__init__.py").write_text(f"open({str(mark)!r}, 'w').close()\nraise ImportError('planted')\n")
    return tmp_path / "cwd", mark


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

    proc = started_until(args, cwd, started, env={**os.environ, "TMPDIR": temp})
    out, err = wait_or_kill(proc, 300)
    assert proc.returncode == 0, out + err
    assert not mark.exists()  # No cell imported the planted package.
    assert modes and all(mode == 0o700 for mode in modes.values()), modes  # Ray's own 0777 folders sit inside.
    assert not (set(found()) & set(modes))  # Removed when the sweep ended.
    shutil.rmtree(temp)  # Torch's compile cache sits there too.


def test_a_ray_left_by_a_killed_driver_and_watchdog_is_ended_by_the_next_sweep_or_status(tmp_path):
    import os
    import subprocess
    import sys
    import tempfile

    from launch.sweeping import leftovers

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # A driver that is gone: its pid no longer runs.
    # In this test's own folder: a Ray another test left for its `--status` to end is not this test's to end.
    orphan = tempfile.mkdtemp(prefix=leftovers.PREFIX, dir=tmp_path)
    live = tempfile.mkdtemp(prefix=leftovers.PREFIX, dir=tmp_path)
    for folder, pid in ((orphan, dead.pid), (live, os.getpid())):
        with open(os.path.join(folder, leftovers.DRIVER_FILE), "w") as f:
            f.write(f"{pid}\n")
    # A stand-in for Ray's agents: a process whose command line names the folder, as theirs do.
    agent = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)", os.path.join(orphan, "ray")])
    said = []
    try:
        leftovers.clean(said.append, parents=(str(tmp_path),))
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


def test_a_sweep_whose_driver_and_watchdog_are_killed_leaves_no_process_after_the_next_status(tmp_path):
    """The real thing: a cell training under a local Ray, its driver and watchdog SIGKILLed; `--status` then ends
    every process of that Ray (its GCS, raylet, agents and the worker training the cell) and removes its folder."""
    import os
    import signal
    import sys
    import time

    import psutil

    from launch.sweeping import leftovers
    from tests.cli import ROOT, SWEEP, cli
    from tests.test_sweep import _sweep_file

    sweep = _sweep_file(tmp_path, overrides={"num_steps": 100_000, "eval_every": 50_000, "checkpoint_every": 50_000})
    out = tmp_path / "out"
    args = [sys.executable, SWEEP, f"--sweep={sweep}", f"--dir={out}", "--threads=1"]
    train_csv = out / "dmc_cartpole-swingup" / "sspg" / "seed0" / "metrics" / "train.csv"
    driver = started_until(args, ROOT, train_csv.exists, timeout=300)
    folder = None

    def of_the_ray(process) -> bool:
        try:
            return any(folder in p for p in process.cmdline()) or process.environ().get(leftovers.ENV_VAR) == folder
        except psutil.Error:
            return False

    try:
        assert train_csv.exists(), "the cell never started"
        (folder,) = [
            f
            for f in leftovers._folders()
            if open(os.path.join(f, leftovers.DRIVER_FILE)).read().strip() == str(driver.pid)
        ]
        watchdog = [p for p in psutil.process_iter() if of_the_ray(p) and "ray_watchdog" in " ".join(p.cmdline())]
        before = [p for p in psutil.process_iter() if of_the_ray(p)]
        assert watchdog and len(before) >= 4, [p.cmdline()[:2] for p in before]  # GCS, raylet, agents, the cell.
        for p in (driver, *watchdog):
            os.kill(p.pid, signal.SIGKILL)
        driver.wait(timeout=30)
        time.sleep(1.0)
        assert any(p.is_running() for p in before if p.pid not in {driver.pid, *(w.pid for w in watchdog)})
        status = cli(SWEEP, f"--sweep={sweep}", f"--dir={out}", "--status")
        assert status.returncode == 0, status.stdout + status.stderr
        assert f"left {folder}" in status.stdout and "ended and removed" in status.stdout, status.stdout
        deadline = time.time() + 30
        while time.time() < deadline and [p for p in psutil.process_iter() if of_the_ray(p)]:
            time.sleep(0.5)
        left = [p.cmdline()[:2] for p in psutil.process_iter() if of_the_ray(p)]
        assert not left, left
        assert not os.path.exists(folder)
    finally:
        driver.kill()
        if folder and os.path.exists(folder):
            leftovers.end(folder)
