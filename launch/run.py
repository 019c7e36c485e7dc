"""Trains an agent: `python launch/run.py --config=configs/walker.py [--config.seed=3 ...]`.

Only flag parsing and error reporting live here; the work is `launch.training.train.train(config)`.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from absl import app, flags  # noqa: E402
from ml_collections import config_flags  # noqa: E402

from launch.flag_errors import parser_for, unset_overrides  # noqa: E402

_CONFIG = config_flags.DEFINE_config_file("config", None, "Path to a config file, e.g. configs/walker.py[:sac].")
_SHOW = flags.DEFINE_bool("show", False, "Print the resolved config, each field's value and origin, and exit.")
flags.mark_flags_as_required(["config"])


def main(argv):
    if len(argv) > 1:
        raise app.UsageError(f"Unexpected arguments: {' '.join(argv[1:])}")
    from absl import logging

    logging.set_verbosity(logging.WARNING)  # dm_control's INFO lines are noise here.
    from launch.training.resolve import ConfigError, resolve_config

    if _SHOW.value:
        return _show()
    try:  # Training's own first check, made before torch is imported: a bad field is named in a fraction of a second.
        resolve_config(_CONFIG.value)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    from launch.loggers.terminal import significant
    from launch.training.train import USER_ERRORS, train

    try:
        summary = train(_CONFIG.value)
    except USER_ERRORS as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if summary["interrupted"]:  # It said where it stopped; a scheduler must not read this as finished.
        return {"SIGINT": 130, "SIGHUP": 129}.get(summary["stopped_by"], 143)  # 128 + the signal's number.
    returns = [significant(row["eval_return_mean"]) for row in summary["last_eval"]]
    if returns:
        print(f"Done: {summary['steps']} steps; last eval return {', '.join(returns)}; {summary['workdir']}")
    return 0


def _show() -> int:
    """Prints every field of the resolved config with its value and origin (`launch/training/show.py`)."""
    from launch.sweeping.sweep_file import load_python_file
    from launch.training.resolve import ConfigError
    from launch.training.show import describe

    path, _, parameter = config_flags.get_config_filename(flags.FLAGS["config"]).partition(":")
    module = load_python_file(path)
    file_config = module.get_config(parameter) if parameter else module.get_config()
    try:
        overrides = {**config_flags.get_override_values(flags.FLAGS["config"]), **unset_overrides("config")}
        print(describe(_CONFIG.value, file_config, overrides))
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    app.run(main, flags_parser=parser_for("config", "configs/walker.py"))
