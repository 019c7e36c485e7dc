"""What a cell ran on, recorded in its `cell.json`: the CPU, the torch version, the thread count and its niceness.

Seconds compare only across like machines, and a result table names the machine where cells differ.
"""

from __future__ import annotations

import contextlib
import os

NOT_RECORDED = "not recorded"  # What a table says of a cell written before its field was recorded.


def cpu() -> str:
    """This machine's CPU as `/proc/cpuinfo` names it, its core count, and which of AMX, AVX-512 and AVX2 it has."""
    name, flags = "unknown CPU", set()
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and name == "unknown CPU":
                    name = value.strip()
                elif key.strip() == "flags":
                    flags = set(value.split())
                    break
    units = [unit for unit, flag in (("AMX", "amx_bf16"), ("AVX-512", "avx512f"), ("AVX2", "avx2")) if flag in flags]
    return f"{name}, {os.cpu_count()} cores" + (f", {'/'.join(units)}" if units else "")


def machine(threads: int, torch_version: str) -> dict[str, object]:
    """A cell's machine fields: `cpu`, `torch`, `threads` (the torch threads it trained with) and `niceness`
    (its process's, 0 unless lowered: a niced cell gives way to whatever else runs, and its seconds say so)."""
    return {"cpu": cpu(), "torch": torch_version, "threads": int(threads), "niceness": os.nice(0)}
