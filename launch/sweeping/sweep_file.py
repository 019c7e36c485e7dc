"""A sweep (or config) file loaded as a module, its dict literals checked for a key given twice; `SweepError`, the one
error of a sweep that cannot run (its message names what to fix)."""

from __future__ import annotations

import importlib.util
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # launch/sweeping/ -> the project.


class SweepError(ValueError):
    """A sweep that cannot run; the message names what to fix."""


def load_python_file(path: str, what: str = "config file", example: str = "configs/walker.py"):
    """A config or sweep file (a path, or one relative to the project root) as a module.

    Raises:
      SweepError: naming the file as `what`, with `example`, when there is no such file.
    """
    name = path if os.path.isabs(path) else os.path.join(ROOT, path)
    if not os.path.isfile(name):
        raise SweepError(f"{path} is not a {what} (e.g. {example}).")
    refuse_duplicate_keys(name, what, shown=path)
    spec = importlib.util.spec_from_file_location(f"_loaded_{abs(hash(name))}", name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def refuse_duplicate_keys(name: str, what: str, shown: str | None = None) -> None:
    """A dict literal that names a key twice (two arms of one name) keeps the last silently: refused.

    Raises:
      SweepError: naming the file, the key and both lines.
    """
    import ast

    try:
        with open(name) as f:
            tree = ast.parse(f.read(), filename=name)
    except (OSError, SyntaxError, ValueError):
        return  # Importing it reports that, in its own words.
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            first: dict[object, int] = {}
            for key in node.keys:
                if isinstance(key, ast.Constant) and isinstance(key.value, str | int):
                    if key.value in first:
                        raise SweepError(
                            f"{what} {shown or name}: {key.value!r} is a key twice in one dict (lines "
                            f"{first[key.value]} and {key.lineno}); only the last would count: give each its own name."
                        )
                    first[key.value] = key.lineno
