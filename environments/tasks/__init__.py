"""The project's own dm_control tasks, one module each, found automatically.

A module here defines `DOMAIN` (the name before the dash) and `SUITE`, a
`dm_control.utils.containers.TaggedTasks` whose entries are task factories with
the suite's signature `factory(time_limit=..., random=None, environment_kwargs=None)`.
Each task is then reachable as `dmc:<DOMAIN>-<task>` with no change anywhere else.
See WORKSPACE.md, "Adding a dm_control task".
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
from collections.abc import Callable


@functools.cache
def registered() -> dict[tuple[str, str], Callable]:
    """`(domain, task) -> factory(random=..., environment_kwargs=...)` for every module here."""
    table: dict[tuple[str, str], Callable] = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        domain = getattr(module, "DOMAIN", None)
        suite = getattr(module, "SUITE", None)
        if domain is None or suite is None:
            raise ValueError(
                f"environments/tasks/{info.name}.py must define DOMAIN (a string) and SUITE "
                "(a containers.TaggedTasks); see WORKSPACE.md, 'Adding a dm_control task'."
            )
        for task_name, factory in suite.items():
            if (domain, task_name) in table:
                raise ValueError(f"Two modules in environments/tasks/ register {domain}-{task_name}.")
            table[(domain, task_name)] = factory
    return table
