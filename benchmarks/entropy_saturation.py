"""Where does SSPG's policy entropy go? The logged H(s') over a short run, per entropy estimator.

    python benchmarks/entropy_saturation.py [--steps 3000]

Trains the smoke config (dmc:cartpole-swingup, 50-step episodes, one action
dimension) with each `agent.entropy_estimator` and prints the entropy column of
`metrics/train.csv`. The closed-form Gaussian entropy is at most 0.5 log(2 pi e) + 2
= 3.419 per dimension (log-std clamped at 2).
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from configs import smoke  # noqa: E402
from launch.training.train import train  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    for estimator in ("gaussian", "sample"):
        with tempfile.TemporaryDirectory() as tmp:
            config = smoke.get_config()
            config.num_steps = args.steps
            config.eval_every = args.steps
            config.progress = False
            config.agent.entropy_estimator = estimator
            config.workdir = os.path.join(tmp, "run")
            summary = train(config)
            with open(os.path.join(summary["workdir"], "metrics", "train.csv"), newline="") as f:
                rows = list(csv.DictReader(f))
        picks = rows[:: max(1, len(rows) // 10)]
        line = " ".join(f"{r['step']}:{float(r['entropy']):.3f}" for r in picks)
        print(f"entropy_estimator={estimator}: step:H(s') {line}")


if __name__ == "__main__":
    main()
