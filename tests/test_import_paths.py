"""One resolver for every field that takes an import path: tasks, agents and loggers say the same line."""

import pytest

import import_paths


@pytest.mark.parametrize(
    "path, said",
    [
        ("no_such_pkg.mod:Thing", "module 'no_such_pkg.mod' cannot be imported (ModuleNotFoundError"),
        ("import_paths:nope", "import_paths has no 'nope'"),
        ("import_paths:resolve.nope", "import_paths has no 'resolve.nope'"),
        ("import_paths:", "is not an import path 'package.module:attribute'"),
        (":resolve", "is not an import path 'package.module:attribute'"),
    ],
)
def test_a_path_that_names_nothing_is_one_line_naming_the_field_and_the_path(path, said):
    with pytest.raises(ImportError) as caught:
        import_paths.resolve(path, "field")
    message = str(caught.value)
    assert message.startswith(f"field {path!r}") and said in message and "\n" not in message


def test_a_dotted_attribute_is_followed():
    assert import_paths.resolve("import_paths:resolve.__name__", "field") == "resolve"


def test_tasks_agents_and_loggers_all_resolve_through_it():
    from agents.config import AgentConfigError
    from agents.registry import config_class
    from environments.registry import make
    from launch.loggers.run_loggers import LoggerError, logger_class

    path = "no_such_pkg.mod:Thing"
    for call, error, field in [
        (lambda: make(path, 0), ValueError, "env"),
        (lambda: config_class(path), AgentConfigError, "agent.name"),
        (lambda: logger_class(path), LoggerError, "loggers"),
    ]:
        with pytest.raises(error) as caught:
            call()
        assert str(caught.value).startswith(f"{field} {path!r}: module 'no_such_pkg.mod' cannot be imported")
