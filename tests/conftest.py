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

# The slow tier is marked where each test is defined (`@pytest.mark.slow`, or a file's `pytestmark`): every test
# that starts a local Ray, and every test over `tests/slow_tier.py`'s SLOW_SECONDS in a full run here, which
# `tests/test_slow_tier.py` checks against the durations recorded in `tests/durations.txt`.


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: over SLOW_SECONDS in a full run here (tests/durations.txt), or starts Ray"
    )


@pytest.fixture(scope="module")
def smoke_ckpt(tmp_path_factory):
    """A finished 100-step smoke run with its checkpoint: its workdir (one a test module)."""
    from configs import smoke
    from launch.training.train import train

    config = smoke.get_config()
    config.num_steps = 100
    config.eval_every = 100
    config.checkpoint_every = 100
    config.progress = False
    config.workdir = str(tmp_path_factory.mktemp("ckpt") / "run")
    return train(config)["workdir"]
