"""Whether a process runs, by its pid: the one check a sweep's leftovers and a render's stale temporary files use."""

from __future__ import annotations

import os


def running(pid: int) -> bool:
    """True where `pid` names a live process (one of another user's counts: it runs, we may not signal it)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
