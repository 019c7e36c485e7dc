"""Runs a grid of training runs on Ray: `python launch/sweep.py --sweep=sweeps/dmc100k.py --dir=sweeps-out/dmc100k`.

With no `--ray_address` a local Ray starts inside this process (nothing to set up);
with `--ray_address=auto` or `ray://host:port` the cells go to an existing cluster.
Each cell (env x arm x seed, see `launch/sweeping/grid.py`) is a Ray task with its own
CPUs (`threads` of its config, 1 if unset) and `--gpus_per_cell`. Rerunning the same
command resumes unfinished cells from their checkpoints and skips finished ones. A
failing cell is retried `--max_retries` times, then reported with its log; the
others go on, and the sweep exits 1. Ctrl-C stops every running cell with a
checkpoint (each gets a STOP file) and exits 130; so does SIGTERM (`kill PID`, a
cluster's scheduler), since a sweep in the background (`nohup ... &`) ignores Ctrl-C's
SIGINT.
"""

from __future__ import annotations

import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from absl import app, flags  # noqa: E402
from ml_collections import config_flags  # noqa: E402

from launch.flag_errors import parser_for  # noqa: E402

_SWEEP = config_flags.DEFINE_config_file("sweep", None, "A sweep file, e.g. sweeps/dmc100k.py.")
_DIR = flags.DEFINE_string("dir", None, "Where the cells' workdirs go: <dir>/<env>/<arm>/seed<k>.")
_ADDRESS = flags.DEFINE_string("ray_address", "", "Empty: a local Ray; 'auto' or 'ray://host:port': a cluster.")
_CONCURRENT = flags.DEFINE_integer("max_concurrent", 0, "Cells at a time; 0: what the CPUs hold at threads each.")
_THREADS = flags.DEFINE_integer(
    "threads",
    0,
    "Torch threads a cell, overriding its config's (a compute setting, resumable: not the sweep's identity); 0: "
    "each config's own, 1 if unset.",
)
_RETRIES = flags.DEFINE_integer("max_retries", 2, "Retries of a failing cell before it is reported.")
_GPUS = flags.DEFINE_float(
    "gpus_per_cell", 0.0, "GPUs each cell asks Ray for: > 0 with device='cuda' in the sweep's overrides, 0 on CPUs."
)
_STATUS = flags.DEFINE_bool(
    "status",
    False,
    "Print where each cell stands (finished; its last step and checkpoint; not started) and exit: nothing runs "
    "and no lock is taken, so it reads a sweep while its driver runs.",
)
flags.mark_flags_as_required(["sweep", "dir"])


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def _clock(seconds: float) -> str:
    seconds = int(seconds)
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def main(argv) -> int:
    if len(argv) > 1:
        return _fail(f"unexpected arguments: {' '.join(argv[1:])}")
    from absl import logging

    logging.set_verbosity(logging.WARNING)
    from launch.sweeping import checks, grid, records, sweep_file

    # As given: a relative --dir stays relative in every cell's config.json, so logs committed from a
    # checkout name no machine's path; the cells run from this process's working directory.
    directory = os.path.normpath(_DIR.value)
    if _CONCURRENT.value < 0 or _RETRIES.value < 0 or _GPUS.value < 0:
        return _fail("--max_concurrent, --max_retries and --gpus_per_cell must be >= 0.")
    if _THREADS.value < 0:
        return _fail(f"--threads={_THREADS.value}: torch threads a cell are >= 1, or 0 for each config's own.")
    from launch.sweeping import leftovers
    from launch.training.workdir_lock import WorkdirLock, WorkdirLocked

    leftovers.clean(lambda line: print(line, flush=True))  # A killed driver's and watchdog's Ray, if any.
    if _STATUS.value:
        return _status(directory)
    try:
        sweep_file.refuse_duplicate_keys(config_flags.get_config_filename(flags.FLAGS["sweep"]), "sweep file")
        cells = grid.expand(_SWEEP.value, directory)
        checks.check_devices(cells, _GPUS.value)
        records.claim(directory, _SWEEP.value)
        # One driver per --dir: a second one would start every cell again beside the first's.
        lock = WorkdirLock(
            directory, name=SWEEP_LOCK, holder="another sweep driver", fix="or choose another --dir"
        ).acquire()
        checks.check_existing(cells)
        records.set_aside_bad_records(cells, warn=lambda line: print(line, flush=True))
    except (sweep_file.SweepError, WorkdirLocked) as error:
        return _fail(str(error))
    except OSError as error:
        return _fail(f"--dir {directory} cannot be written ({error.strerror or error}): choose another --dir.")
    try:
        return _sweep(cells, directory, lock)
    finally:
        lock.release()


def _status(directory: str) -> int:
    from launch.sweeping import grid, progress, sweep_file

    try:
        sweep_file.refuse_duplicate_keys(config_flags.get_config_filename(flags.FLAGS["sweep"]), "sweep file")
        cells = grid.expand(_SWEEP.value, directory, check=False)  # Read here, whether or not it runs here.
    except sweep_file.SweepError as error:
        return _fail(str(error))
    for line in progress.report(cells):
        print(line)
    return 0


def _sweep(cells, directory: str, lock=None) -> int:
    from launch.sweeping import checks, records

    todo = [c for c in cells if records.finished(c) is None]
    print(f"{len(cells)} cells in {directory}: {len(cells) - len(todo)} finished, {len(todo)} to run.", flush=True)
    for cell in list(todo):  # A partial cell in a precision this machine lacks waits for a machine that has it.
        if not checks.precision_had_here(cell):
            print(
                f"skipped {cell.name}: it began in {cell.config['precision']}, which this machine has no matmuls "
                "for; it resumes on one that has them (or delete its folder to rerun it in the sweep's precision).",
                flush=True,
            )
            todo.remove(cell)
    if not todo:
        return 0
    for note in checks.time_limit_notes(todo):
        print(note, flush=True)
    for cell in todo:
        # Ray reserves a count of CPUs a cell, so 0 (the cores free at a run's start) runs as 1.
        cell.config["threads"] = _THREADS.value or cell.config["threads"] or 1
    threads = max(c.config["threads"] for c in todo)
    try:
        session = _start_ray(threads)
        ray = session.__enter__()
    except (ConnectionError, RuntimeError, ValueError, TimeoutError) as error:
        return _fail(f"cannot reach Ray at {_ADDRESS.value or 'a local instance'}: {str(error).splitlines()[0]}")
    except Exception as error:  # noqa: BLE001 - Ray raises a bare Exception when its processes do not start.
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        return _fail(f"cannot start Ray: {reason} Nothing was run; rerun when the machine is less loaded.")
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _run(ray, todo, threads, len(cells) - len(todo), len(cells), lock)
    finally:
        session.__exit__(None, None, None)


SWEEP_LOCK = "sweep.lock"  # Held by the driver of <dir> while it runs.


def _interrupt(signum, frame) -> None:
    """SIGTERM stops the sweep as Ctrl-C does: every running cell with a checkpoint."""
    raise KeyboardInterrupt


def _start_ray(threads: int):
    """A context manager whose `__enter__` connects to the cluster or starts a local Ray, returning `ray`."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    # Workers import the project by name (the same checkout must sit at this path on every node),
    # and a user's own loggers or agents by the driver's PYTHONPATH.
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)
    env = {k: v for k, v in {"PYTHONPATH": path, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "")}.items() if v}
    if _ADDRESS.value:
        _probe(_ADDRESS.value)
        return _Cluster(_ADDRESS.value, {"runtime_env": {"env_vars": env}, "log_to_driver": False})
    from launch.sweeping.local_ray import LocalRay

    cpus = os.cpu_count() or 1
    concurrent = _CONCURRENT.value or max(1, cpus // threads)
    return LocalRay(concurrent * threads, env, include_dashboard=False, log_to_driver=False)


class _Cluster:
    """An existing Ray cluster, joined for the sweep and left after it."""

    def __init__(self, address: str, kwargs: dict):
        self._address, self._kwargs = address, kwargs

    def __enter__(self):
        import ray

        from launch.sweeping.local_ray import in_project_root

        with in_project_root():  # Ray hands the driver's working directory to every worker's import path.
            ray.init(address=self._address, **self._kwargs)
        return ray

    def __exit__(self, *exc) -> None:
        import ray

        ray.shutdown()


def _probe(address: str, timeout: float = 5.0) -> None:
    """Fails fast on a host:port that does not answer (ray.init would retry for minutes)."""
    import socket

    if address == "auto":
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"expected 'auto', 'host:port' or 'ray://host:port', got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as error:
        raise ConnectionError(f"{host}:{port} does not answer ({error.strerror or error})") from None


LOCK_EVERY = 10.0  # Seconds between the driver's looks at its sweep.lock while it waits for cells.


def _run(ray, todo, threads: int, done: int, total: int, lock=None) -> int:
    from launch.loggers.terminal import significant
    from launch.sweeping.cell import run_cell
    from launch.training.signals import STOP_FILE  # Not from train, which imports torch: only cells train.
    from launch.training.workdir_lock import WorkdirLocked

    task = ray.remote(run_cell).options(
        num_cpus=threads, num_gpus=_GPUS.value, max_retries=_RETRIES.value, retry_exceptions=True
    )
    # Locally, submit only the cells that can start now, so that every submitted cell is running and a stop
    # reaches it; a cluster gets them all, so that an autoscaler sees the demand.
    capacity = max(1, int(ray.cluster_resources().get("CPU", threads)) // threads)
    limit = _CONCURRENT.value or (len(todo) if _ADDRESS.value else capacity)
    start, pending, running, failed = time.time(), list(todo), {}, []
    try:
        while pending or running:
            while pending and len(running) < limit:
                cell = pending.pop(0)
                running[task.remote(cell.config, os.getcwd(), min(limit, len(todo)))] = cell
            ready, _ = ray.wait(list(running), num_returns=1, timeout=LOCK_EVERY)
            if not ready:
                if lock is not None:
                    lock.check(
                        "drove the sweep"
                    )  # Unlinked: a second driver could start every cell again beside these.
                continue
            cell = running.pop(ready[0])
            done += 1
            elapsed = time.time() - start
            left = elapsed / (done - (total - len(todo))) * (total - done)
            where = f"[{done}/{total}, elapsed {_clock(elapsed)}, left ~{_clock(left)}]"
            try:
                record = ray.get(ready[0])
            except Exception as error:  # noqa: BLE001 - a cell's own error never takes the sweep down.
                cause = getattr(error, "cause", None) or error
                reason = (str(cause).strip().splitlines() or [type(cause).__name__])[-1]
                failed.append(cell)
                print(
                    f"failed {cell.name} after {_RETRIES.value} retries: {reason}; log: {cell.log} {where}", flush=True
                )
                continue
            if record.get("error"):  # A user error (a bad task, a vanished workdir): retrying cannot help.
                failed.append(cell)
                print(f"failed {cell.name}: {record['error']}; log: {cell.log} {where}", flush=True)
                continue
            shown = ", ".join(significant(row["eval_return_mean"]) for row in record["last_eval"]) or "-"
            print(f"done {cell.name}: eval return {shown}, {record['seconds']:.0f} s {where}", flush=True)
    except WorkdirLocked as error:
        print(f"error: {error} Stopping {len(running)} running cell(s) with a checkpoint.", flush=True)
        _stop(ray, running, STOP_FILE)
        return 2
    except KeyboardInterrupt:
        print(f"Stopping {len(running)} running cell(s) with a checkpoint...", flush=True)
        try:
            _stop(ray, running, STOP_FILE)
        except KeyboardInterrupt:
            pass
        print("Stopped; rerun the same command to resume.", flush=True)
        return 130
    if failed:
        print(f"{len(failed)} cell(s) failed: {', '.join(c.name for c in failed)}.", flush=True)
        return 1
    return 0


def _stop(ray, running: dict, stop_file: str, timeout: float = 600.0, every: float = 2.0) -> None:
    """Asks every submitted cell to checkpoint and return, and waits until all have (or `timeout`).

    The stop file is written again every `every` seconds: a cell submitted a moment ago, not yet
    started, has no workdir yet, and at its start it removes a stop file as an earlier run's request.
    """
    deadline = time.time() + timeout
    while running and time.time() < deadline:
        for cell in running.values():
            os.makedirs(cell.workdir, exist_ok=True)
            open(os.path.join(cell.workdir, stop_file), "w").close()
        ready, _ = ray.wait(list(running), num_returns=len(running), timeout=every)
        for ref in ready:
            running.pop(ref)


if __name__ == "__main__":
    app.run(main, flags_parser=parser_for("sweep", "sweeps/dmc100k.py"))
