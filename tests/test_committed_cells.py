"""Every committed study stays one study: each cell's recorded config is what its sweep file resolves to today, so
a changed default (the field's protocol) moves neither a page nor a resumed cell."""

import json
import os

import pytest

from launch.sweeping import grid, records, sweep_file
from launch.training.resolve import first_difference, resolve_config

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "benchmarks", "results")
STUDIES = sorted(
    name
    for name in os.listdir(RESULTS)
    if os.path.exists(os.path.join(RESULTS, name, records.SWEEP_FILE)) and os.path.exists(f"{ROOT}/sweeps/{name}.py")
)


@pytest.mark.parametrize("name", STUDIES)
def test_each_committed_cell_is_what_its_sweep_file_resolves_to_today(name):
    sweep = sweep_file.load_python_file(f"sweeps/{name}.py").get_config()
    with open(os.path.join(RESULTS, name, records.SWEEP_FILE)) as f:
        assert json.load(f) == records.identity(sweep), f"{name}: sweep.json is not the sweep file's identity"
    cells = grid.expand(sweep, os.path.join("benchmarks", "results", name), check=False)
    compared = 0
    for cell in cells:
        path = os.path.join(ROOT, cell.workdir, "config.json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            saved = json.load(f)
        # Precision is each cell's own (it keeps the one it began in), and bfloat16 resolves only where a CPU has
        # it: every other field is compared.
        today = resolve_config({**cell.config, "precision": "float32"})
        difference = first_difference({**saved, "precision": "float32"}, today)
        assert difference is None, f"{cell.name}: {difference}"
        compared += 1
    assert compared, f"{name} has no committed cell"


def test_the_old_protocol_is_pinned_and_the_new_default_waits_for_the_random_phase():
    from configs import base

    config = resolve_config(base.make(env="dmc:walker-walk", name="t", variant="sac"))
    assert config["agent"]["min_replay"] == config["start_steps"] == 10_000
    paper = resolve_config(base.make(env="dmc:walker-walk", name="t", variant="paper"))
    official = resolve_config(base.make(env="dmc:walker-walk", name="t", variant="official"))
    assert paper["agent"]["min_replay"] == official["agent"]["min_replay"] == 257  # Algorithm 1.
    gym100k = sweep_file.load_python_file("sweeps/gym100k.py").get_config()
    assert gym100k.overrides.agent.min_replay == 256


# Fields that name a cell rather than configure its training.
_NAMING = ("seed", "seeds", "workdir", "name", "variant", "threads")


def test_the_field_study_sac_is_the_parity_studys_no_warmup_arm_field_for_field_but_its_seeds():
    """The new study's `sac` replicates `sac-no-warmup-updates` on other seeds: every training field the same."""
    sweep = sweep_file.load_python_file("sweeps/gym100k_field.py").get_config()
    cells = grid.expand(sweep, os.path.join("benchmarks", "results", "gym100k_field"), check=False)
    for env in ("gym:Hopper-v5", "gym:Walker2d-v5"):
        ours = next(c for c in cells if c.env == env and c.agent == "sac")
        folder = os.path.join(RESULTS, "sac_parity", env.replace(":", "_"), "sac-no-warmup-updates", "seeds0-4")
        with open(os.path.join(folder, "config.json")) as f:
            theirs = json.load(f)
        today = resolve_config({**ours.config, "precision": "float32"})
        strip = lambda c: {k: v for k, v in c.items() if k not in _NAMING}
        assert first_difference(strip(theirs), strip(today)) is None
        assert today["agent"]["min_replay"] == 10_000 and set(today["seeds"]).isdisjoint(theirs["seeds"])
