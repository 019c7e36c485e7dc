"""Code named by an import path, `package.module:attribute`: the one resolver for tasks, agents and loggers.

Tasks (`env`), agents (`agent.name`) and loggers (`loggers`) may each be named by such a path, so that
code of your own needs no change here; each caller wraps the one-line `ImportError` in its own error.
It lives outside `agents/`, `environments/` and `launch/` so that none of them depends on another for it.

A saved config is data from wherever its folder came from, so a path is imported only where it names code
the user could already run (`check_trusted`, before anything is imported): the project's own packages, an
installed package, or a folder of the user's `PYTHONPATH`; never a module inside a run's workdir, a sweep's
folder or a results folder (any folder holding their files, wherever it is), nor under the checkout's output
folders (`runs/` and the like sit in the checkout, which every entry point puts on `sys.path`).
"""

from __future__ import annotations

import difflib
import importlib
import importlib.machinery
import os
import sys
from typing import Any

ROOT = os.path.dirname(os.path.realpath(__file__))
# The checkout's folders of runs, sweeps and committed logs: importable (the checkout is on `sys.path`), never run.
OUTPUT_FOLDERS = ("runs", "sweeps-out", os.path.join("benchmarks", "results"))
# A folder holding all of one of these is a run's, a cell's or a sweep's: what is read, never what is run.
_RUN_MARKERS = (("config.json", "metrics"), ("config.json", "checkpoints"), ("cell.json",), ("sweep.json",))


class UntrustedPathError(ImportError):
    """An import path that resolves into a folder whose code is not the user's to run."""


def _origin(module_name: str) -> str | None:
    """The file (or package folder) `module_name` would load from, found without executing any code."""
    if module_name in sys.modules:
        found = sys.modules[module_name]
        return getattr(found, "__file__", None) or next(iter(getattr(found, "__path__", []) or []), None)
    parts = module_name.split(".")
    search: list[str] | None = None
    spec = None
    for depth in range(len(parts)):
        name = ".".join(parts[: depth + 1])
        if name in sys.modules:  # An imported parent: its __path__ is where its submodules are looked up.
            search = list(getattr(sys.modules[name], "__path__", None) or [])
            spec = None
            continue
        spec = importlib.machinery.PathFinder.find_spec(name, search)  # Looks at files; imports nothing.
        if spec is None:
            return None
        search = list(spec.submodule_search_locations or [])
    if spec is None:
        return None
    if spec.origin not in (None, "namespace") and os.path.exists(spec.origin):
        return spec.origin
    return next(iter(spec.submodule_search_locations or []), None)


def _run_folder(path: str) -> str | None:
    """The nearest folder at or above `path` that holds a run's, cell's or sweep's files, if any."""
    folder = path if os.path.isdir(path) else os.path.dirname(path)
    while True:
        if any(all(os.path.exists(os.path.join(folder, m)) for m in marker) for marker in _RUN_MARKERS):
            return folder
        parent = os.path.dirname(folder)
        if parent == folder:
            return None
        folder = parent


def _on_pythonpath(path: str) -> bool:
    entries = [os.path.realpath(e) for e in os.environ.get("PYTHONPATH", "").split(os.pathsep) if e]
    return any(path == e or path.startswith(e + os.sep) for e in entries)


def check_trusted(path: str, what: str) -> None:
    """Refuses, before any import, a path whose module lies where no code is the user's to run.

    Raises:
      UntrustedPathError: one line naming the path, the file it would run and how to allow it.
    """
    module_name = path.partition(":")[0]
    origin = _origin(module_name)
    if origin is None:
        return  # Nothing to run: importing reports the missing module in its own line.
    real = os.path.realpath(origin)
    allow = (
        "code is never imported from a folder being read; if you trust it, move its package out and put that "
        "folder on PYTHONPATH yourself"
    )
    run_folder = _run_folder(real)
    if run_folder is not None:
        raise UntrustedPathError(
            f"{what} {path!r} would run {real}, inside a run's or sweep's folder ({run_folder}): {allow}."
        )
    for folder in OUTPUT_FOLDERS:
        outputs = os.path.join(ROOT, folder)
        if real.startswith(outputs + os.sep) and not _on_pythonpath(real):
            raise UntrustedPathError(
                f"{what} {path!r} would run {real}, inside the checkout's output folder {outputs}: {allow}."
            )


def is_import_path(name: object) -> bool:
    """Whether `name` reads as `module:attribute`."""
    return isinstance(name, str) and ":" in name


def _why_not_imported(module_name: str, error: Exception, where: str) -> str:
    """Why `module_name` failed to import, and the fix: a module missing from a package that imports is misspelt
    (its folder is on the path already); one that raised is its own code's fault; else its folder is not on it."""
    said = f"module {module_name!r} cannot be imported ({type(error).__name__}: {error})"
    missing = getattr(error, "name", None) if isinstance(error, ModuleNotFoundError) else None
    if missing != module_name and missing is not None and not module_name.startswith(missing + "."):
        return f"{said}: it imports {missing!r}, which is not installed here; install it, or fix that import."
    if missing is None:
        return f"{said}: the module's own code raised it; fix the module."
    parent, _, leaf = module_name.rpartition(".")
    if parent:
        try:
            package = importlib.import_module(parent)
        except Exception:  # noqa: BLE001 - the parent's own failure: the plain message below.
            package = None
        if package is not None:
            folders = list(getattr(package, "__path__", []) or [])
            here = sorted(
                n[:-3] if n.endswith(".py") else n
                for f in folders
                for n in (os.listdir(f) if os.path.isdir(f) else [])
                if not n.startswith("__") and (n.endswith(".py") or os.path.isdir(os.path.join(f, n)))
            )
            close = difflib.get_close_matches(leaf, here, n=1)
            hint = f" (did you mean {parent}.{close[0]}?)" if close else ""
            return f"{said}: package {parent!r} ({', '.join(folders) or 'found'}) has no module {leaf!r}{hint}."
    return (
        f"{said}; looked up on PYTHONPATH={where} and sys.path ({', '.join(sys.path[:3])}, ...): add its folder to "
        "PYTHONPATH."
    )


def resolve(path: str, what: str) -> Any:
    """The object `module:attribute` names, imported now (`attribute` may be dotted).

    Args:
      path: `package.module:attribute`.
      what: the field that gave it (`env`, `agent.name`, `loggers`), to start the error's line.

    Raises:
      UntrustedPathError: where the module lies inside a run's or sweep's folder (`check_trusted`).
      ImportError: one line naming the path, and the `PYTHONPATH` it was looked up on.
    """
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise ImportError(f"{what} {path!r} is not an import path 'package.module:attribute'.")
    where = os.environ.get("PYTHONPATH", "") or "(empty)"
    check_trusted(path, what)
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - the module's own code may raise anything: one line for all.
        raise ImportError(f"{what} {path!r}: {_why_not_imported(module_name, error, where)}") from None
    found = module
    for part in attribute.split("."):
        found = getattr(found, part, None)
        if found is None:
            raise ImportError(f"{what} {path!r}: {module_name} has no {attribute!r} (found in {module.__file__}).")
    return found
