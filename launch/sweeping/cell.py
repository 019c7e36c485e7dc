"""One sweep cell, as a Ray task runs it: `launch.training.train.train` with its output in the cell's `log.txt`.

Imported by Ray's workers by name, so it holds no Ray code.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from typing import Any

from launch.sweeping.machine import code_commit, cpu, machine
from launch.sweeping.records import CELL_FILE
from launch.sweeping.sweep_file import ROOT


def run_cell(config: dict[str, Any], cwd: str | None = None, concurrent: int | None = None) -> dict[str, Any]:
    """Trains (or resumes) one cell; returns its summary. A finished cell writes `cell.json`.

    Args:
      config: the cell's run config.
      cwd: the sweep's working directory, which a relative workdir is relative to (a Ray
        worker starts in a folder of Ray's own).
      concurrent: how many cells the driver runs at once (its limit), recorded beside the seconds: a cell's
        cost depends on what shares the machine with it.

    Raises:
      whatever training raises but a user error (returned as `{"error": ...}`): Ray retries the
      cell, then the sweep reports it.
    """
    import torch

    from launch.training.train import USER_ERRORS, train

    workdir = config["workdir"]
    if cwd is not None and not os.path.isabs(workdir):
        # The sweep's folder is where its relative workdirs are, never where code is imported from.
        here = os.path.abspath(cwd)
        sys.path[:] = [p for p in sys.path if here == ROOT or os.path.abspath(p or os.curdir) != here]
        os.chdir(cwd)
    os.makedirs(workdir, exist_ok=True)
    start = time.time()
    commit = code_commit(ROOT)  # Each process's, in the log: a cell resumed across commits names each one.
    with open(os.path.join(workdir, "log.txt"), "a") as log, contextlib.redirect_stdout(log):
        with contextlib.redirect_stderr(log):
            stamp = time.strftime("%Y-%m-%d %H:%M:%S")
            # The CPU too: a cell resumed on another machine says where each part ran (cell.json names the last).
            print(f"--- cell started at {stamp} (pid {os.getpid()}, commit {commit}, on {cpu()})", flush=True)
            try:
                summary = train(config)
            except USER_ERRORS as error:  # Reported by the sweep in one line, not retried: a rerun cannot fix it.
                print(f"error: {error}", flush=True)
                return {"error": str(error)}
    record = {
        "steps": summary["steps"],
        "interrupted": summary["interrupted"],
        "last_eval": summary["last_eval"],
        "seconds": time.time() - start,  # This process's part: a resumed cell's earlier parts are not in it.
        # The cell's cost across its resumes: the run's clock, which each checkpoint carries (work lost after
        # a cell's last checkpoint, and each process's start-up, are not in it).
        "run_seconds": summary["wall_time"],
        # Seconds compare only across like machines: the CPU, torch and the threads it trained with.
        **machine(config.get("threads") or torch.get_num_threads(), torch.__version__),
        "commit": commit,
        **({"concurrent": concurrent} if concurrent is not None else {}),
    }
    if not summary["interrupted"] and summary["steps"] >= config["num_steps"]:
        with open(os.path.join(workdir, CELL_FILE + ".tmp"), "w") as f:
            json.dump(record, f, indent=2, sort_keys=True)
        os.replace(os.path.join(workdir, CELL_FILE + ".tmp"), os.path.join(workdir, CELL_FILE))
    return record
