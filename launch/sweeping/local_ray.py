"""A Ray instance for one sweep on this machine, that leaves nothing behind it.

What a plain `ray.init()` leaves (Ray 2.60): `/tmp/ray/session_*` folders, world-writable and
never removed; `~/.ray/auth_token`, the token of its token authentication, written once and
kept; and, when the driver is killed (SIGKILL, the OOM killer), Ray's agents
(`ray::DashboardAgent`, `ray::RuntimeEnvAgent`) running on with nobody to stop them. Here:

- Ray's files go to `<private>/ray`, where `<private>` is a fresh folder of the sweep's own
  (`tempfile.mkdtemp`, mode 0700) in the system's temporary directory (`TMPDIR`; /tmp where its path
  is too long for Ray's sockets), removed when the sweep ends. Ray widens its own folders to 0777;
  the private parent keeps every other user out of them for the sweep's whole life.
- Ray captures the driver's working directory and puts it on every worker's import path: it is
  started from the project's root, so a module planted in the folder a sweep is started from is
  never imported by a cell (workers get the project, and the user's PYTHONPATH, only).
- The token is made for this sweep and handed to Ray's processes in their environment
  (`RAY_AUTH_TOKEN`), never written to disk; a token or mode of the user's own is kept.
- A watchdog process (`python -m launch.sweeping.ray_watchdog`), in its own session, notes the
  driver's descendants while it lives; when the driver ends, however it ends (its end of a pipe
  closes), the watchdog stops the ones still running and removes the folder.

- Cells run at the driver's priority: Ray starts its workers at niceness 15 by default, so a sweep's
  cells gave way to anything else on the machine (a test run, another job beside the sweep) and took
  several times longer; here its `worker_niceness` is 0, and `nice python launch/sweep.py ...` still
  lowers them all, as the driver's niceness is inherited.

Ray's servers still listen on every interface: Ray 2.60 has no setting to bind them to the
loopback address. Each of them checks the sweep's token.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# Ray's sockets live at <temp>/session_<date>_<time>_<pid>/sockets/plasma_store, about 62 characters
# below the folder, and a Unix socket's path is at most 107 bytes.
MAX_TEMP_DIR = 107 - 64


def _private_dir() -> str:
    """A new private folder (0700) in the system's temporary directory, or in /tmp where that one's path is too
    long for Ray's sockets below `<it>/ray`."""
    parent = tempfile.gettempdir()
    if len(os.path.join(parent, "sweep-ray-xxxxxxxx", "ray")) > MAX_TEMP_DIR and os.path.isdir("/tmp"):
        parent = "/tmp"
    return tempfile.mkdtemp(prefix="sweep-ray-", dir=parent)


@contextlib.contextmanager
def in_project_root():
    """The block runs with the project's root as the working directory, which Ray hands its workers' import path."""
    here = os.getcwd()
    os.chdir(ROOT)
    try:
        yield
    finally:
        os.chdir(here)


@contextlib.contextmanager
def _environment(env: dict[str, str]):
    """`env` set in this process's environment for the block (what the processes it starts inherit), then undone."""
    before = {name: os.environ.get(name) for name in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


class LocalRay:
    """`with LocalRay(num_cpus, env, **init_kwargs) as ray:` a local Ray, cleaned up after the block or the driver.

    `env` holds variables every process of this Ray inherits: its raylet starts with them, so the workers it
    starts at once serve the first cells. Given as a `runtime_env` instead, they make Ray start new workers
    for the first tasks, each importing Ray again, while the first ones sit idle.
    """

    def __init__(self, num_cpus: int, env: dict[str, str] | None = None, **init_kwargs):
        self._num_cpus = num_cpus
        self._env = dict(env or {})
        self._init_kwargs = init_kwargs
        self._watchdog: subprocess.Popen | None = None
        self.temp_dir: str | None = None  # Ray's, inside `private_dir`.
        self.private_dir: str | None = None
        self._made_token = False  # Whether RAY_AUTH_TOKEN is this sweep's own, to be taken back at its end.
        self._env_before: str | None = None

    def __enter__(self):
        import ray

        from launch.sweeping import leftovers

        self.private_dir = _private_dir()
        self.temp_dir = os.path.join(self.private_dir, "ray")
        # Every process Ray starts inherits it: how a later sweep finds them if driver and watchdog are killed.
        self._env_before = os.environ.get(leftovers.ENV_VAR)
        os.environ[leftovers.ENV_VAR] = self.private_dir
        with open(os.path.join(self.private_dir, leftovers.DRIVER_FILE), "w") as f:
            f.write(f"{os.getpid()}\n")  # How a later sweep tells a leftover (its driver gone) from a live one.
        self._watchdog = subprocess.Popen(
            [sys.executable, "-m", "launch.sweeping.ray_watchdog", str(os.getpid()), self.private_dir],
            stdin=subprocess.PIPE,
            cwd=ROOT,
            start_new_session=True,  # Not stopped with the driver by a Ctrl-C or a kill of its group.
        )
        if os.environ.get("RAY_AUTH_MODE", "token") != "disabled" and not (
            os.environ.get("RAY_AUTH_TOKEN") or os.environ.get("RAY_AUTH_TOKEN_PATH")
        ):
            os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)  # This sweep's, in its processes' environment.
            self._made_token = True
        try:
            # ERROR: Ray's start-up notes (the token authentication it turned on, "Started a local Ray
            # instance") are not the sweep's output.
            with in_project_root(), _environment(self._env):
                kwargs = dict(self._init_kwargs)
                kwargs["_system_config"] = {"worker_niceness": 0, **kwargs.get("_system_config", {})}
                ray.init(num_cpus=self._num_cpus, _temp_dir=self.temp_dir, logging_level=logging.ERROR, **kwargs)
        except BaseException:
            self.close()
            raise
        return ray

    def __exit__(self, *exc) -> None:
        import ray

        try:
            ray.shutdown()
        finally:
            self.close()

    def close(self) -> None:
        """Tells the watchdog the driver is done: it stops what is left of Ray and removes its folder."""
        from launch.sweeping import leftovers

        if self._watchdog is not None:
            self._watchdog.stdin.close()
            try:
                self._watchdog.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass  # It finishes on its own; the sweep need not wait.
            self._watchdog = None
        if os.environ.get(leftovers.ENV_VAR) == self.private_dir:  # Not handed to an in-process caller's next Ray.
            if self._env_before is None:
                os.environ.pop(leftovers.ENV_VAR, None)
            else:
                os.environ[leftovers.ENV_VAR] = self._env_before
        if self._made_token:  # An in-process caller's next Ray (another sweep, a cluster) is not handed it.
            os.environ.pop("RAY_AUTH_TOKEN", None)
            self._made_token = False
