"""Test-wide setup: headless rendering, a single CPU thread for torch, and no network for W&B."""

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ["WANDB_MODE"] = "offline"  # A test never reaches W&B's servers (there are none to reach here).
os.environ.setdefault("WANDB_SILENT", "true")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
