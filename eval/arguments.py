"""The command-line parser of the eval tools: a bad argument is one `error:` line, as every other refusal, not
argparse's usage block."""

from __future__ import annotations

import argparse
import sys


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` whose errors are one line on stderr, exit 2 (`--help` still prints the usage)."""

    def error(self, message: str):
        print(f"error: {message} (see --help)", file=sys.stderr)
        sys.exit(2)
