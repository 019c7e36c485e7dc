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
