"""absl flag parsing for the entry points, with a bad config file or override reported in one line."""

from __future__ import annotations

import difflib
import os
import re
import sys
from collections.abc import Callable
from typing import NoReturn

from absl import flags

# Names a newcomer reaches for that are not fields here, and the fields they mean.
SYNONYMS = {
    "learning_rate": ("actor_lr", "critic_lr"),
    "lr": ("actor_lr", "critic_lr"),
    "steps": ("num_steps",),
    "total_timesteps": ("num_steps",),
    "seeds_count": ("num_seeds",),
}


def fail(message: str) -> NoReturn:
    """Prints `error: message` to stderr and exits 2, the usage-error status."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


def _register_agents(argv: list[str], flag: str) -> None:
    """Imports an agent named by import path (`--config.agent.name=my_pkg.droq:DroQConfig`) before the config file
    is read, so that its own fields (`--config.agent.dropout`) are fields of the config; a path that cannot be
    imported is one line."""
    from agents import registry
    from agents.config import AgentConfigError

    for arg in argv[1:]:
        key, _, value = arg.partition("=")
        if key == f"--{flag}.agent.name" and registry.is_path(value):
            try:
                registry.config_class(value)
            except AgentConfigError as error:
                fail(str(error))


_UNSET: dict[str, dict[str, None]] = {}


def unset_overrides(flag: str) -> dict[str, None]:
    """The `--<flag>.<field>=None` overrides given, as dotted fields (absl's own override values leave them out)."""
    return dict(_UNSET.get(flag, {}))


def _set_none(config, field: str, flag: str) -> None:
    """Sets the dotted `field` of `config` to None, or fails in one line naming the field."""
    *parents, leaf = field.split(".")
    node = config
    for part in parents:
        node = getattr(node, part, None)
        if node is None:
            fail(f"bad {flag} (--{flag}.{field}): no such {flag} field: {field}")
    if leaf not in list(node.keys()):
        close = difflib.get_close_matches(leaf, list(node.keys()), n=1)
        hint = f" (did you mean {flag}.{'.'.join([*parents, close[0]])}?)" if close else ""
        fail(f"bad {flag} (--{flag}.{field}): no such {flag} field: {field}{hint}")
    setattr(node, leaf, None)


def parser_for(flag: str, example: str) -> Callable[[list[str]], list[str]]:
    """A `flags_parser` for `app.run` whose config-file flag is `--<flag>` (e.g. `config`, `sweep`).

    A missing file, a syntax error in it, or a bad `--<flag>.x=y` override becomes one line
    that names it, instead of absl's traceback.
    """

    def parse(argv: list[str]) -> list[str]:
        file_arg = next((a.split("=", 1)[1] for a in argv[1:] if a.startswith(f"--{flag}=")), None)
        if file_arg is not None:
            name = file_arg.split(":", 1)[0]
            if not os.path.exists(name):
                fail(f"{flag} file {name} does not exist (e.g. --{flag}={example})")
            if not os.path.isfile(name):
                fail(f"{flag} file {name} is not a regular file (a folder or a device?): e.g. --{flag}={example}")
        for arg in argv[1:]:  # `--confg.num_steps`: a misspelt flag, not a field of the config file.
            key = arg[2:].split("=", 1)[0] if arg.startswith("--") else ""
            prefix, _, rest = key.partition(".")
            if rest and prefix not in flags.FLAGS:
                close = difflib.get_close_matches(prefix, list(flags.FLAGS), n=1)
                hint = f" (did you mean --{close[0]}.{rest}?)" if close else ""
                fail(f"unknown flag --{prefix} in --{key}{hint}")
        _register_agents(argv, flag)
        # `--config.time_limit=None`: absl parses an override by its field's type, so None cannot be given as one;
        # those are set after the file's config is built, and named by `unset_overrides` (`--show` says "flag").
        unset = [a for a in argv[1:] if a.startswith(f"--{flag}.") and a.partition("=")[2] == "None"]
        argv = [a for a in argv if a not in unset]
        in_file = False  # The config file itself failed (not an override): the message names the file.
        given, sys.argv = sys.argv, [a for a in sys.argv if a not in unset]  # config_flags reads sys.argv too.
        try:
            rest = flags.FLAGS(argv)
            for arg in unset:
                _set_none(flags.FLAGS[flag].value, arg[len(flag) + 3 :].partition("=")[0], flag)
            _UNSET[flag] = {arg[len(flag) + 3 :].partition("=")[0]: None for arg in unset}
            return rest
        except flags.Error as error:
            message = str(error)
            if "Traceback (most recent call last)" in message:  # The config file's get_config raised:
                in_file = True
                message = message.strip().splitlines()[-1]  # its exception's own line, `ValueError: ...`.
                message = message.split(": ", 1)[-1] if message.split(":")[0].isidentifier() else message
        except SyntaxError as error:
            message = f"{flag} file {error.filename} has a syntax error at line {error.lineno}: {error.msg}"
        except (AttributeError, KeyError, TypeError, ValueError, NameError, ImportError) as error:
            message = str(error.args[0] if error.args else error)
            if isinstance(error, (AttributeError, KeyError)):
                name = message.strip("\"'")  # Without the repr's quotes.
                message = f"no such {flag} field: {name}"
                named = [a.split("=")[0][len(flag) + 3 :] for a in argv[1:] if a.startswith(f"--{flag}.")]
                for field in named:
                    meant = SYNONYMS.get(field.rsplit(".", 1)[-1])
                    if meant and field.rsplit(".", 1)[-1] in name:
                        where = field.rsplit(".", 1)[0] + "." if "." in field else ""
                        message += f" (did you mean {' or '.join(f'{flag}.{where}{m}' for m in meant)}?)"
        except Exception as error:  # noqa: BLE001 - the file's own code raised anything else: its one line.
            in_file = True
            message = f"{type(error).__name__}: {error}"
        finally:
            sys.argv = given
        message = " ".join(message.replace("\\n", " ").replace("\\'", "'").replace("\n", " ").split())
        overrides = [a.split("=")[0] for a in argv[1:] if a.startswith(f"--{flag}.")]
        # The overrides the message names (a misspelt field); all of them where it names none.
        named = [
            o
            for o in overrides
            if f"{o}=" in message or re.search(rf"(?<![\w.]){re.escape(o.rsplit('.', 1)[-1])}(?!\w)", message)
        ]
        where = file_arg if in_file else ", ".join(named or overrides) or file_arg or flag
        fail(f"bad {flag} ({where}): {message}")

    return parse
