"""The project's entry points as the tests run them: each in a fresh Python, from the project's root."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN = os.path.join(ROOT, "launch", "run.py")
SWEEP = os.path.join(ROOT, "launch", "sweep.py")
TABLE = os.path.join(ROOT, "eval", "table.py")
PLOT = os.path.join(ROOT, "eval", "plot.py")
RENDER = os.path.join(ROOT, "eval", "render.py")
SMOKE = os.path.join(ROOT, "configs", "smoke.py")


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """`python *args` from the project's root, its output captured."""
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def one_line_error(done: subprocess.CompletedProcess, fragment: str, code: int = 2, warnings: bool = False) -> None:
    """Asserts that `done` failed with `code` and one `error:` line holding `fragment` (`warnings`: `warning:` lines
    beside it are allowed)."""
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    if warnings:
        lines = [line for line in lines if not line.startswith("warning:")]
    assert done.returncode == code, done.stdout + done.stderr
    assert len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert fragment in lines[0], lines[0]


def render_cli(*args: str) -> subprocess.CompletedProcess:
    """`eval/render.py *args`."""
    return cli(RENDER, *args, timeout=300)


def wait_or_kill(proc: subprocess.Popen, timeout: float) -> tuple[str, str]:
    """`proc.communicate(timeout)`, the process killed if it runs past it (a failed test leaves nothing running)."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise


def started_until(args: list[str], cwd: str, until, timeout: float = 180, env=None) -> subprocess.Popen:
    """`args` started in `cwd`, returned once `until()` holds, the process ends, or `timeout` seconds pass."""
    import time

    proc = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + timeout
    while not until() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
    return proc
