"""Chooses the off-screen OpenGL backend (`MUJOCO_GL`) before MuJoCo is imported.

The user's `MUJOCO_GL` always wins. Otherwise the first of `egl`, `osmesa` that
works here is used. `select_backend()` is cheap (it looks for the libraries);
`probe_backend()` really creates a context in a child process, for the tools that
render and want to say which backend they use.
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys

BACKENDS = ("egl", "osmesa")
USER_CHOICE = os.environ.get("MUJOCO_GL")  # Read at import, before select_backend sets a default.
_UNSET = object()
_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
INSTALL_HINT = (
    "Install a headless OpenGL: `apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6` "
    "(Debian/Ubuntu), or set MUJOCO_GL to a backend that works here."
)


def select_backend() -> str | None:
    """Sets `MUJOCO_GL` (unless the user set it) to the first backend whose library exists."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    for backend in BACKENDS:
        if ctypes.util.find_library(_LIBRARIES[backend]):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


def _works(backend: str) -> bool:
    code = "import mujoco; c = mujoco.GLContext(8, 8); c.make_current(); c.free()"
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, timeout=60)
    except subprocess.TimeoutExpired:
        return False
    return done.returncode == 0


def probe_backend(chosen=_UNSET) -> str:
    """Returns the backend to render with, setting `MUJOCO_GL`; checks it really works.

    Args:
      chosen: the backend to check; None tries `egl`, then `osmesa`. By default, the
        user's `MUJOCO_GL` as it was before this package set one (`USER_CHOICE`).

    Raises:
      RuntimeError: no backend works, with the packages to install.
    """
    if chosen is _UNSET:
        chosen = USER_CHOICE
    candidates = (chosen,) if chosen else BACKENDS
    for backend in candidates:
        if _works(backend):
            os.environ["MUJOCO_GL"] = backend
            # PyOpenGL must agree with MuJoCo, whatever an earlier import set.
            os.environ["PYOPENGL_PLATFORM"] = backend
            return backend
    if chosen:
        raise RuntimeError(f"MUJOCO_GL={chosen} cannot create an off-screen OpenGL context here. {INSTALL_HINT}")
    raise RuntimeError(f"Neither EGL nor OSMesa can create an off-screen OpenGL context here. {INSTALL_HINT}")
