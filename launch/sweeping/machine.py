"""What a cell ran on, recorded in its `cell.json`: the CPU, the torch version, the thread count, its niceness and
the commit of the code it ran (a page checks that against the commit that declared the study's reading).

Seconds compare only across like machines, and a result table names the machine where cells differ.
"""

from __future__ import annotations

import contextlib
import os
import subprocess

NOT_RECORDED = "not recorded"  # What a table says of a cell written before its field was recorded.


def cpu(cpuinfo: str = "/proc/cpuinfo") -> str:
    """This machine's CPU as `/proc/cpuinfo` names it, with its family and model numbers, its core count, and which
    of AMX, AVX-512 and AVX2 it has.

    The numbers tell apart what a virtual machine's name may not: "AMD EPYC" names every generation from Zen 1
    (family 23, model 1) on, and seconds compare only across like machines.
    """
    name, numbers, flags = "unknown CPU", {}, set()
    with contextlib.suppress(OSError):
        with open(cpuinfo) as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and name == "unknown CPU":
                    name = value.strip()
                elif key in ("cpu family", "model") and key not in numbers:
                    numbers[key] = value.strip()
                elif key == "flags":
                    flags = set(value.split())
                    break
    if numbers:
        name += " (" + ", ".join(f"{key.split()[-1]} {value}" for key, value in numbers.items()) + ")"
    units = [unit for unit, flag in (("AMX", "amx_bf16"), ("AVX-512", "avx512f"), ("AVX2", "avx2")) if flag in flags]
    return f"{name}, {os.cpu_count()} cores" + (f", {'/'.join(units)}" if units else "")


def machine(threads: int, torch_version: str) -> dict[str, object]:
    """A cell's machine fields: `cpu`, `torch`, `threads` (the torch threads it trained with) and `niceness`
    (its process's, 0 unless lowered: a niced cell gives way to whatever else runs, and its seconds say so)."""
    return {"cpu": cpu(), "torch": torch_version, "threads": int(threads), "niceness": os.nice(0)}


def code_commit(root: str) -> str:
    """The git commit of the checkout at `root`, with `+changes` where its tracked files differ from it, or
    `NOT_RECORDED` outside a git checkout: which code a cell ran."""
    try:
        head = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True, text=True, timeout=30)
        dirty = subprocess.run(
            ["git", "-C", root, "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=30,
        )
    except (OSError, subprocess.SubprocessError):
        return NOT_RECORDED
    if head.returncode != 0:
        return NOT_RECORDED
    return head.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")
