"""What a sweep's local Ray left behind when its driver and its watchdog were both killed: found and ended.

Each local Ray writes `driver.pid` in its private folder (`local_ray.LocalRay`). A folder of this
user's whose driver is gone, with no watchdog left to clean it, is a leftover: its processes get SIGTERM,
then SIGKILL, and the folder is removed. A process is the Ray's when its command line names the folder
(Ray's GCS, raylet and agents) or its environment carries the folder as `ENV_VAR` (every process Ray
started, its workers too, whose command lines Ray rewrites to `ray::run_cell`). `launch/sweep.py` does
this before it starts a Ray, and `--status` too.
"""

from __future__ import annotations

import glob
import os
import shutil
import tempfile
import time

from launch.pids import running

DRIVER_FILE = "driver.pid"
ENV_VAR = "SWEEP_RAY_DIR"  # The private folder, in the environment of every process the sweep's Ray starts.
PREFIX = "sweep-ray-"
GRACE = 5.0  # Seconds between SIGTERM and SIGKILL.


def _folders(parents: tuple[str, ...] | None = None) -> list[str]:
    parents = set(parents or (tempfile.gettempdir(), "/tmp"))
    found = [d for p in parents for d in glob.glob(os.path.join(p, f"{PREFIX}*"))]
    return sorted({d for d in found if os.path.isdir(d) and os.stat(d).st_uid == os.getuid()})


def orphans(parents: tuple[str, ...] | None = None) -> list[str]:
    """This user's sweep-Ray folders whose driver is no longer running, in `parents` (default: the temp dir, /tmp)."""
    out = []
    for folder in _folders(parents):
        try:
            with open(os.path.join(folder, DRIVER_FILE)) as f:
                pid = int(f.read().strip())
        except (OSError, ValueError):
            continue  # Written by a Ray still starting, or an older driver: not judged.
        if not running(pid):
            out.append(folder)
    return out


def end(folder: str) -> list[str]:
    """Ends every process of this user whose command line names `folder`, removes it; returns what was ended."""
    import psutil

    found = []
    for process in psutil.process_iter(["pid", "cmdline", "uids", "name"]):
        try:
            if process.info["uids"] and process.info["uids"].real != os.getuid():
                continue
            if any(folder in part for part in process.info["cmdline"] or ()) or _started_by(process, folder):
                found.append(process)
        except (psutil.Error, TypeError):
            continue
    for process in found:
        try:
            process.terminate()
        except psutil.Error:
            pass
    deadline = time.monotonic() + GRACE
    while any(p.is_running() and p.status() != psutil.STATUS_ZOMBIE for p in found) and time.monotonic() < deadline:
        time.sleep(0.1)
    for process in found:
        try:
            if process.is_running():
                process.kill()
        except psutil.Error:
            pass
    shutil.rmtree(folder, ignore_errors=True)
    return [f"{(p.info['name'] or '?')} (pid {p.info['pid']})" for p in found]


def _started_by(process, folder: str) -> bool:
    """Whether `process` was started by the Ray of `folder` (its environment names it)."""
    import psutil

    try:
        return process.environ().get(ENV_VAR) == folder
    except psutil.Error:
        return False


def clean(say, parents: tuple[str, ...] | None = None) -> None:
    """Ends what each orphaned folder's Ray left, saying in one line per folder what it ended.

    `parents` narrows where folders are looked for (a test's own folder, so it never ends a neighbour's Ray).
    """
    for folder in orphans(parents):
        ended = end(folder)
        say(
            f"note: a sweep's Ray whose driver and watchdog were killed left {folder}"
            + (f" and {', '.join(ended)}" if ended else "")
            + ": ended and removed."
        )
