"""The signals that stop a run with a checkpoint: SIGINT (Ctrl-C), SIGTERM (a scheduler, a sweep) and SIGHUP (a
closed terminal or ssh session), each asking the loop to stop at its next step; and the STOP file, which does the
same from outside the process (a sweep's driver writes it into each running cell's workdir)."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading

STOPPING = ("SIGINT", "SIGTERM", "SIGHUP")
STOP_FILE = "STOP"  # `touch <workdir>/STOP` stops a run with a checkpoint, as SIGTERM does (sweeps use it).


@contextlib.contextmanager
def stop_on_signals(on_signal):
    """Calls `on_signal(name)` on each of `STOPPING` while the block runs (main thread only; where a signal
    does not exist, as SIGHUP on Windows, it is left out)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = lambda signum, _frame: on_signal(signal.Signals(signum).name)
    found = [getattr(signal, name) for name in STOPPING if hasattr(signal, name)]
    if sys.platform == "win32":
        found = [s for s in found if s != getattr(signal, "SIGHUP", None)]
    previous = {s: signal.signal(s, handler) for s in found}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
