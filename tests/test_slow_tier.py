"""The slow marker lives with the tests: every test that took over `SLOW_SECONDS` in the recorded full run carries it.

Times nothing itself: it reads `tests/durations.txt` (re-record it with `tests/slow_tier.py`) and the quick tier as
pytest collects it (`-m "not slow"`). A test not in the file yet (new since the recording) is checked once recorded.
"""

import os
import subprocess
import sys

import pytest

from tests.slow_tier import DURATIONS, SLOW_SECONDS, read

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.slow  # One collection of the whole suite, in a process of its own.
def test_every_test_over_the_threshold_in_the_recorded_run_is_marked_slow():
    collected = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0", "-m", "not slow", "tests"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        # Its own options only: an inherited PYTEST_ADDOPTS (-v, say) would change what it prints.
        env={k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"},
        timeout=300,
    )
    quick = [line.strip() for line in collected.stdout.splitlines() if "::" in line]
    assert len(quick) > 100, collected.stdout[-2000:] + collected.stderr[-2000:]
    durations = read()
    unmarked = [f"{test} ({durations[test]:.1f} s)" for test in quick if durations.get(test, 0.0) > SLOW_SECONDS]
    assert not unmarked, f"over {SLOW_SECONDS:g} s in {DURATIONS} but not marked @pytest.mark.slow: {unmarked}"


def test_the_recording_names_files_that_exist():
    """A recording of other tests' files (a rename, a split) checks nothing: re-record it after one."""
    files = {test.split("::")[0] for test in read()}
    missing = sorted(f for f in files if not os.path.exists(os.path.join(ROOT, f)))
    assert not missing, f"{DURATIONS} names files that are gone: {missing}; re-record it (tests/slow_tier.py)"
