"""RESULTS.md's generated DMC-100k learner table, from small hand-written logs."""

import json
import math
import os

from benchmarks.make_results import _dmc100k_learners

TRAIN = "step,episode,episode_return,alpha,entropy,q\n"


def _run(root, agent, seed, rows):
    run = root / agent / f"seed{seed}"
    os.makedirs(run / "metrics")
    config = {"env": "dmc:cartpole-swingup", "agent": {"name": agent}, "variant": "", "seed": seed}
    (run / "config.json").write_text(json.dumps(config))
    (run / "metrics" / "eval.csv").write_text("step,eval_return_mean\n100000,1.0\n")
    (run / "metrics" / "train.csv").write_text(TRAIN + "".join(f"{','.join(map(str, r))}\n" for r in rows))


def test_the_learner_table_reads_the_last_episode_before_the_budget_and_names_near_uniform_policies(tmp_path):
    uniform = math.log(2)  # cartpole has one action dimension.
    # sspg: the row at 100000 counts, the one past the budget does not; entropy 0.68, 0.013 nats below uniform.
    _run(tmp_path, "sspg", 0, [(99000, 99, 1, 0.2, 0.1, 5.0), (100000, 100, 1, 0.2, 0.68, 27.0)])
    _run(tmp_path, "sspg", 1, [(100000, 100, 1, 0.2, 0.68, 29.0), (101000, 101, 1, 0.2, -3.0, 99.0)])
    # sac: a seed short of the budget (its last episode ends at 50000) is left out.
    _run(tmp_path, "sac", 0, [(100000, 100, 1, 0.01, -1.0, 60.0)])
    _run(tmp_path, "sac", 1, [(50000, 50, 1, 0.05, 0.0, 30.0)])
    text = _dmc100k_learners([str(tmp_path)])
    assert f"| dmc:cartpole-swingup | sspg | 2 | 0.2 | 0.68 | {uniform:.2f} | {uniform - 0.68:.2f} | 28.0 |" in text
    assert f"| dmc:cartpole-swingup | sac | 1 | 0.01 | -1.00 | {uniform:.2f} | {uniform + 1:.2f} | 60.0 |" in text
    assert text.rstrip().endswith(f"in training: sspg on cartpole-swingup ({uniform - 0.68:.2f} nats below).")
