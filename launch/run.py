"""Trains an agent: `python launch/run.py --config=configs/walker.py [--config.seed=3 ...]`.

Only flag parsing and error reporting live here; the work is `launch.train.train(config)`.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from absl import app, flags  # noqa: E402
from ml_collections import config_flags  # noqa: E402

_CONFIG = config_flags.DEFINE_config_file("config", None, "Path to a config file, e.g. configs/walker.py[:sac].")
flags.mark_flags_as_required(["config"])


def main(argv):
    if len(argv) > 1:
        raise app.UsageError(f"Unexpected arguments: {' '.join(argv[1:])}")
    from absl import logging

    logging.set_verbosity(logging.WARNING)  # dm_control's INFO lines are noise here.
    from launch.train import USER_ERRORS, train

    try:
        summary = train(_CONFIG.value)
    except USER_ERRORS as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    returns = [f"{row['eval_return_mean']:.1f}" for row in summary["last_eval"]]
    if returns:
        print(f"Done: {summary['steps']} steps; last eval return {', '.join(returns)}; {summary['workdir']}")
    return 0


def _parse_flags(argv):
    """absl's parser, with a bad override or config file reported in one line instead of a traceback."""
    config_arg = next((a.split("=", 1)[1] for a in argv[1:] if a.startswith("--config=")), None)
    if config_arg is not None:
        path = config_arg.split(":", 1)[0]
        if not os.path.isfile(path):
            _fail(f"config file {path} does not exist (e.g. --config=configs/walker.py)")
    try:
        return flags.FLAGS(argv)
    except flags.Error as error:
        message = str(error)
    except SyntaxError as error:
        message = f"config file {error.filename} has a syntax error at line {error.lineno}: {error.msg}"
    except (AttributeError, KeyError, TypeError, ValueError, NameError, ImportError) as error:
        message = str(error.args[0] if error.args else error)
        if isinstance(error, (AttributeError, KeyError)):
            message = f"no such config field: {message}"
    message = " ".join(message.replace("\\n", " ").replace("\\'", "'").replace("\n", " ").split())
    overrides = [a.split("=")[0] for a in argv[1:] if a.startswith("--config.")]
    _fail(f"bad config ({', '.join(overrides) or config_arg or 'config'}): {message}")


def _fail(message: str):
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


if __name__ == "__main__":
    app.run(main, flags_parser=_parse_flags)
