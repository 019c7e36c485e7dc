"""Sets each committed sweep cell's saved `name` to its task and arm, and changes nothing else.

    python benchmarks/rename_cells.py benchmarks/results/dmc100k [more sweep dirs]

Cells made before `launch.sweeping.grid.cell_name` kept their base config's name
(`walker-sac` in a cheetah-run cell); a rerun of the sweep would then find another
config in the cell's folder. Each `config.json` of a cell (the group's and each
seed's) gets `name = cell_name(env, arm)`, the arm being the cell's folder
(`<dir>/<env>/<arm>/<seeds>/`); every other byte of the file's content is kept
(the same keys, order and indentation).
"""

from __future__ import annotations

import glob
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from launch.sweeping.grid import cell_name  # noqa: E402


def rename(sweep_dir: str) -> int:
    """Renames every cell config under `sweep_dir`; returns how many files changed."""
    changed = 0
    for path in sorted(glob.glob(os.path.join(sweep_dir, "*", "*", "*", "config.json"))) + sorted(
        glob.glob(os.path.join(sweep_dir, "*", "*", "*", "seed*", "config.json"))
    ):
        parts = os.path.relpath(path, sweep_dir).split(os.sep)
        arm = parts[1]
        with open(path) as f:
            text = f.read()
        config = json.loads(text)
        name = cell_name(config["env"], arm)
        if config.get("name") == name:
            continue
        config["name"] = name
        with open(path, "w") as f:
            f.write(json.dumps(config, indent=2) + ("\n" if text.endswith("\n") else ""))
        changed += 1
    return changed


if __name__ == "__main__":
    for directory in sys.argv[1:]:
        print(f"{directory}: {rename(directory)} config files renamed")
