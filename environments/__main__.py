"""Lists the task names `environments.make` accepts: `python -m environments --list`."""

import argparse
import sys

from environments.registry import list_names


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m environments", description=__doc__)
    parser.add_argument("--list", action="store_true", help="print every task name")
    parser.add_argument("--family", choices=("dmc", "gym"), help="only this family")
    args = parser.parse_args(argv)
    if not args.list:
        parser.print_help()
        return 0
    for name in list_names(args.family):
        print(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
