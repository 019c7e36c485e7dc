"""How many torch threads a run takes: its `threads`, or at 0 the cores that are free when it starts.

Why not torch's default (every core): beside one CPU-bound process on 2 cores, torch's 2 threads trained at
35 steps a second and one thread at 69; alone, 2 threads made 101 and one 71 (medians of 4 paired rounds,
`benchmarks/results/busy_threads.txt`). A thread that waits for a core another process holds stalls the
others at every matmul, so a busy core is worse than no core. The cores free are read once, before training:
load that comes later is not followed (pass `--config.threads=N` to fix the count).
"""

from __future__ import annotations

import os
import time

SAMPLE_SECONDS = 0.25  # Long enough to see a neighbour that holds a core, short beside any run's start-up.


def usable_cpus() -> set[int]:
    """The CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return set(os.sched_getaffinity(0))
    return set(range(os.cpu_count() or 1))


def cpu_times(cpus: set[int]) -> tuple[float, float] | None:
    """(busy, total) jiffies of `cpus` from /proc/stat's per-CPU lines, or None where there is none."""
    busy = total = 0.0
    try:
        with open("/proc/stat") as f:
            for line in f:
                name, *values = line.split()
                if not name.startswith("cpu") or name == "cpu" or int(name[3:]) not in cpus:
                    continue
                fields = [float(x) for x in values]
                idle = fields[3] + (fields[4] if len(fields) > 4 else 0.0)  # idle + iowait: no process holds it.
                busy, total = busy + sum(fields) - idle, total + sum(fields)
    except (OSError, ValueError, IndexError):
        return None
    return (busy, total) if total > 0 else None


def busy_cores(cpus: set[int], times=cpu_times, wait: float = SAMPLE_SECONDS) -> float | None:
    """Cores' worth of `cpus` held by other processes over `wait` seconds (this one sleeps), or None."""
    first = times(cpus)
    time.sleep(wait)
    second = times(cpus)
    if first is None or second is None or second[1] <= first[1]:
        return None
    return len(cpus) * (second[0] - first[0]) / (second[1] - first[1])


def free_threads(busy: float | None, usable: int, default: int) -> int:
    """Threads for the cores not busy: a core counts busy when at least half of it is held; at least 1.

    Args:
      busy: cores' worth held by other processes (`busy_cores`); None where unknown keeps `default`.
      usable: the cores this process may run on.
      default: torch's own count, never exceeded (it honours OMP_NUM_THREADS).
    """
    if busy is None:
        return default
    return max(1, min(default, usable - int(busy + 0.5)))


def choose(threads: int, default: int) -> int:
    """`threads` where set (> 0); else one thread for each core, of those this process may use, free now."""
    if threads > 0:
        return threads
    cpus = usable_cpus()
    return free_threads(busy_cores(cpus), len(cpus), default)
