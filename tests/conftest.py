"""Test-wide setup: headless rendering, a single CPU thread for torch, and no network for W&B."""

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")
# One torch thread per test process, and for the processes a test starts (set before torch is imported):
# two test workers with two threads each on two cores would slow each other many times over.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ["WANDB_MODE"] = "offline"  # A test never reaches W&B's servers (there are none to reach here).
os.environ.setdefault("WANDB_SILENT", "true")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pytest  # noqa: E402

# The slow tier: tests that took more than `SLOW_SECONDS` in the full suite here (tests/slow.txt, written from
# `python -m pytest -q --durations=0` by `python tests/slow_tier.py`) and every test that starts Ray.
SLOW_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "slow.txt")


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: more than a few seconds here (tests/slow.txt) or starts Ray")


def pytest_collection_modifyitems(config, items):
    with open(SLOW_FILE) if os.path.exists(SLOW_FILE) else open(os.devnull) as f:
        slow = {line.strip() for line in f if line.strip() and not line.startswith("#")}
    for item in items:
        group = item.get_closest_marker("xdist_group")
        if item.nodeid in slow or (group is not None and "ray" in group.args):
            item.add_marker(pytest.mark.slow)
