"""Code named by an import path, `package.module:attribute`: the one resolver for tasks, agents and loggers.

Tasks (`env`), agents (`agent.name`) and loggers (`loggers`) may each be named by such a path, so that
code of your own needs no change here; each caller wraps the one-line `ImportError` in its own error.
It lives outside `agents/`, `environments/` and `launch/` so that none of them depends on another for it.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any


def is_import_path(name: object) -> bool:
    """Whether `name` reads as `module:attribute`."""
    return isinstance(name, str) and ":" in name


def resolve(path: str, what: str) -> Any:
    """The object `module:attribute` names, imported now (`attribute` may be dotted).

    Args:
      path: `package.module:attribute`.
      what: the field that gave it (`env`, `agent.name`, `loggers`), to start the error's line.

    Raises:
      ImportError: one line naming the path, and the `PYTHONPATH` it was looked up on.
    """
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise ImportError(f"{what} {path!r} is not an import path 'package.module:attribute'.")
    where = os.environ.get("PYTHONPATH", "") or "(empty)"
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - the module's own code may raise anything: one line for all.
        raise ImportError(
            f"{what} {path!r}: module {module_name!r} cannot be imported ({type(error).__name__}: {error}); looked "
            f"up on PYTHONPATH={where} and sys.path ({', '.join(sys.path[:3])}, ...): add its folder to PYTHONPATH."
        ) from None
    found = module
    for part in attribute.split("."):
        found = getattr(found, part, None)
        if found is None:
            raise ImportError(f"{what} {path!r}: {module_name} has no {attribute!r} (found in {module.__file__}).")
    return found
