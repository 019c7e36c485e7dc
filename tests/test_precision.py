"""The precision a run trains in is the one its config records: chosen at the door, kept on resume.

bfloat16 where a machine has no bfloat16 matmuls used to run float32 under the bfloat16 label
(a results table would then mix the two unseen); it is refused before anything trains.
"""

import json
import os

import pytest
import torch

from agents import precision
from launch.training.resolve import ConfigError, kept_from_saved, resolve_config
from launch.training.train import train
from tests.fakes import smoke_config

CHOICES = [
    # requested, the device has bfloat16 matmuls, what the run trains in (None: refused)
    ("float32", True, "float32"),
    ("float32", False, "float32"),
    ("bfloat16", True, "bfloat16"),
    ("bfloat16", False, None),
    ("auto", True, "bfloat16"),
    ("auto", False, "float32"),
]


@pytest.mark.parametrize("requested,supported,expected", CHOICES)
def test_choose_takes_auto_where_supported_and_refuses_bfloat16_where_not(requested, supported, expected):
    if expected is None:
        with pytest.raises(precision.PrecisionError, match=r"--config\.precision=float32") as error:
            precision.choose(requested, supported)
        assert "\n" not in str(error.value)
    else:
        assert precision.choose(requested, supported) == expected


def test_an_unknown_precision_is_a_config_error_naming_the_choices(tmp_path):
    with pytest.raises(ConfigError, match=r"precision must be one of \('float32', 'bfloat16', 'auto'\)"):
        resolve_config(smoke_config(tmp_path, precision="fp16"))


def _supported(monkeypatch, value: bool):
    monkeypatch.setattr(precision, "bfloat16_supported", lambda device: value)


def test_bfloat16_without_bfloat16_matmuls_is_refused_before_anything_trains(tmp_path, monkeypatch):
    _supported(monkeypatch, False)
    with pytest.raises(ConfigError, match="has no bfloat16 matmuls"):
        train(smoke_config(tmp_path, precision="bfloat16"))
    assert not os.path.exists(tmp_path / "run" / "checkpoints")
    with pytest.raises(precision.PrecisionError, match="has no bfloat16 matmuls"):
        precision.autocast(torch.device("cpu"), "bfloat16")  # A learner built directly is refused too.


def test_auto_is_decided_once_and_saved_as_what_it_decided(tmp_path, monkeypatch):
    _supported(monkeypatch, False)
    summary = train(smoke_config(tmp_path, precision="auto", num_steps=100))
    with open(os.path.join(summary["workdir"], "config.json")) as f:
        assert json.load(f)["precision"] == "float32"
    assert train(smoke_config(tmp_path, num_steps=200))["steps"] == 200  # Unset on resume: the saved one.


@pytest.mark.parametrize(
    "saved,expected", [(None, precision.DEFAULT), ("float32", "float32"), ("bfloat16", "bfloat16")]
)
def test_an_unset_precision_is_the_default_on_a_new_run_and_the_saved_one_on_a_resumed_run(
    tmp_path, monkeypatch, saved, expected
):
    """So a changed default never strands a workdir: it resumes in the precision it started in."""
    _supported(monkeypatch, True)
    config = smoke_config(tmp_path)
    previous = None if saved is None else {**resolve_config(config), "precision": saved}
    cfg = resolve_config(config, saved=previous)
    assert cfg["precision"] == expected
    kept = kept_from_saved(config, cfg)
    assert (f"precision={expected!r}" in kept) == (expected != precision.DEFAULT)


def test_a_set_precision_must_match_the_resumed_run(tmp_path, monkeypatch):
    train(smoke_config(tmp_path, num_steps=100))
    _supported(monkeypatch, True)
    with pytest.raises(ConfigError, match="precision: 'float32' there, 'bfloat16' now"):
        train(smoke_config(tmp_path, num_steps=200, precision="bfloat16"))


def test_a_sweep_asking_for_bfloat16_where_there_is_none_is_refused_at_the_door(tmp_path, monkeypatch):
    """A protocol that pins bfloat16 (`sweeps/dmc100k.py`) cannot be run here, and says so before any cell."""
    from launch.sweeping import grid, sweep_file

    _supported(monkeypatch, False)
    sweep = {
        "base": "configs/smoke.py",
        "envs": ["dmc:cartpole-swingup"],
        "agents": ["sspg"],
        "seeds": [0],
        "overrides": {"precision": "bfloat16"},
    }
    with pytest.raises(
        sweep_file.SweepError, match="cell dmc:cartpole-swingup sspg: precision='bfloat16' but this cpu"
    ):
        grid.expand(sweep, str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()


def test_a_bfloat16_run_resumed_where_there_is_none_says_where_it_can_go_on(tmp_path, monkeypatch):
    _supported(monkeypatch, False)
    config = smoke_config(tmp_path)
    saved = {**resolve_config(config), "precision": "bfloat16"}
    with pytest.raises(ConfigError, match="this run trained in bfloat16 .* resume it on one that has them"):
        resolve_config(config, saved=saved)
