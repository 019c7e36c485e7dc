"""Writes tests/slow.txt, the quick tier's complement, from a full run's durations.

    python -m pytest -q --durations=0 > /tmp/durations.txt; python tests/slow_tier.py /tmp/durations.txt

A test is slow when its setup, call and teardown took more than `SLOW_SECONDS` together.
"""

import collections
import os
import re
import sys

SLOW_SECONDS = 3.0
_ROW = re.compile(r"^\s*([\d.]+)s (setup|call|teardown)\s+(\S+)")


def main(path: str) -> None:
    totals: dict[str, float] = collections.defaultdict(float)
    with open(path) as f:
        for line in f:
            if found := _ROW.match(line):
                totals[found.group(3)] += float(found.group(1))
    slow = sorted(n for n, t in totals.items() if t > SLOW_SECONDS)
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "slow.txt")
    with open(out, "w") as f:
        f.write(
            f"# Over {SLOW_SECONDS:g} s in a full run here (python tests/slow_tier.py); -m 'not slow' skips them.\n"
        )
        f.write("".join(f"{n}\n" for n in slow))
    print(f"{len(slow)} slow tests of {len(totals)} timed; wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1])
