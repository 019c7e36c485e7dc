"""Records tests/durations.txt, what each test took in a full run here, from pytest's `--durations=0 -vv` report:

    python -m pytest -q --durations=0 -vv > /tmp/durations.txt; python tests/slow_tier.py /tmp/durations.txt

A test is slow when its setup, call and teardown took more than `SLOW_SECONDS` together; it is marked so where it is
defined (`@pytest.mark.slow`), and `tests/test_slow_tier.py` fails for one over it that is not.
"""

from __future__ import annotations

import collections
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from launch.sweeping.machine import cpu  # noqa: E402

SLOW_SECONDS = 3.0
DURATIONS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "durations.txt")
_ROW = re.compile(r"^\s*([\d.]+)s (setup|call|teardown)\s+(\S.*?)\s*$")  # A test id may hold spaces.


def read(path: str = DURATIONS) -> dict[str, float]:
    """`{test id: seconds}` as recorded (tab-separated; `#` lines are comments)."""
    with open(path) as f:
        rows = [line.rstrip("\n").split("\t") for line in f if line.strip() and not line.startswith("#")]
    return {test: float(seconds) for seconds, test in rows}


def main(report: str) -> None:
    totals: dict[str, float] = collections.defaultdict(float)
    summary = ""
    with open(report) as f:
        for line in f:
            if found := _ROW.match(line):
                totals[found.group(3)] += float(found.group(1))
            elif " passed" in line and line.startswith("="):
                summary = line.strip("= \n")  # The run's own last line: its counts and wall time.
    with open(DURATIONS, "w") as f:
        f.write("# Seconds each test took (setup, call and teardown) in a full run here: python tests/slow_tier.py\n")
        f.write(f"# {cpu()}; {summary}\n")
        f.writelines(f"{seconds:.2f}\t{test}\n" for test, seconds in sorted(totals.items()))
    slow = sum(t > SLOW_SECONDS for t in totals.values())
    print(f"{len(totals)} tests timed, {slow} over {SLOW_SECONDS:g} s; wrote {DURATIONS}")


if __name__ == "__main__":
    main(sys.argv[1])
