"""The watchdog of a sweep's local Ray: `python -m launch.sweeping.ray_watchdog DRIVER_PID TEMP_DIR`.

Started by `launch.sweeping.local_ray.LocalRay` with a pipe on its stdin. While the driver
lives it notes the driver's descendants (Ray's servers, agents and workers) every second; when
the pipe closes (the driver finished, or was killed: the kernel closes its end) it sends
SIGTERM to those still running, SIGKILL to any left after 5 s, and removes TEMP_DIR.
"""

from __future__ import annotations

import os
import select
import shutil
import sys
import time

import psutil  # Ray's own dependency.

POLL = 1.0  # Seconds between looks at the driver's descendants.
GRACE = 5.0  # Seconds between SIGTERM and SIGKILL.


def main(driver_pid: int, temp_dir: str) -> None:
    seen: dict[int, psutil.Process] = {}
    try:
        driver = psutil.Process(driver_pid)
    except psutil.NoSuchProcess:
        driver = None
    while driver is not None:
        try:
            for child in driver.children(recursive=True):
                if child.pid != os.getpid():  # The driver started this watchdog too.
                    seen.setdefault(child.pid, child)  # A Process remembers its start time: a reused pid is not it.
        except psutil.NoSuchProcess:
            break
        ready, _, _ = select.select([sys.stdin], [], [], POLL)
        if ready and not sys.stdin.buffer.read1(4096):
            break  # The driver's end of the pipe closed.
    alive = [p for p in seen.values() if _running(p)]
    for process in alive:
        _signal(process, "terminate")
    deadline = time.monotonic() + GRACE
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [p for p in alive if _running(p)]  # A zombie has stopped: its parent reaps it.
    for process in alive:
        _signal(process, "kill")
    shutil.rmtree(temp_dir, ignore_errors=True)


def _running(process: psutil.Process) -> bool:
    try:
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False


def _signal(process: psutil.Process, how: str) -> None:
    try:
        getattr(process, how)()
    except psutil.Error:
        pass


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python -m launch.sweeping.ray_watchdog DRIVER_PID TEMP_DIR")
    main(int(sys.argv[1]), sys.argv[2])
