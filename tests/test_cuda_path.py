"""The CUDA path, checked on a CPU: device strings, bfloat16 on old GPUs, RNG states across devices, the guard.

No GPU is needed: where the code asks torch about CUDA, torch's answers are faked with monkeypatch.
"""

from __future__ import annotations

import os
import subprocess
import sys
import types

import numpy as np
import pytest
import torch

from agents import precision
from agents.replay import ReplayBuffer
from benchmarks import timing
from launch.sweeping import checks, grid, sweep_file
from launch.training import checkpoints
from launch.training.guard import FinitenessGuard, NonFiniteError
from launch.training.resolve import ConfigError, resolve_config
from launch.training.train import train
from tests.fakes import save_edited_checkpoint, smoke_config, sweep_in_process

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _fake_gpus(monkeypatch, count: int = 1, major: int = 8) -> None:
    """A CUDA build of torch that sees `count` GPUs of compute capability `major`.x."""
    monkeypatch.setattr(torch.version, "cuda", "12.4")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: count)
    monkeypatch.setattr(torch.cuda, "current_device", lambda: 0)
    monkeypatch.setattr(torch.cuda, "get_device_properties", lambda index: types.SimpleNamespace(major=major))


@pytest.mark.parametrize(
    "device,gpus,fragment",
    [
        ("cudafoo", None, "device must be 'cpu', 'cuda' or 'cuda:N'"),
        ("gpu", None, "device must be 'cpu', 'cuda' or 'cuda:N'"),
        ("cuda", None, "is a CPU build: install a CUDA build of torch"),
        ("cuda:3", 1, "this machine has 1 CUDA device(s), cuda:0 to cuda:0"),
    ],
)
def test_a_device_this_machine_lacks_is_one_line_before_anything_is_built(
    tmp_path, monkeypatch, device, gpus, fragment
):
    if gpus is not None:
        _fake_gpus(monkeypatch, gpus)
    elif device == "cuda" and torch.version.cuda is not None:
        pytest.skip("this torch is a CUDA build")
    with pytest.raises(ConfigError) as caught:
        resolve_config(smoke_config(tmp_path, device=device))
    assert fragment in str(caught.value) and "\n" not in str(caught.value), caught.value


def test_bfloat16_is_refused_on_a_gpu_that_would_emulate_it_and_asked_of_the_runs_own_gpu(monkeypatch):
    _fake_gpus(monkeypatch, count=2, major=7)  # Volta/Turing: bfloat16 emulated.
    assert not precision.bfloat16_supported(torch.device("cuda:1"))
    with pytest.raises(precision.PrecisionError, match="older than Ampere"):
        precision.choose("bfloat16", False, "cuda")
    asked = []
    monkeypatch.setattr(
        torch.cuda, "get_device_properties", lambda i: asked.append(i) or types.SimpleNamespace(major=9)
    )
    assert precision.bfloat16_supported(torch.device("cuda:1")) and asked == [1]


def test_the_guard_takes_numbers_and_tensors_alike():
    guard = FinitenessGuard(list, print, (0,))
    guard.check_metrics({"loss": torch.tensor([0.5]), "count": 3, "lr": 1e-3}, step=1)
    with pytest.raises(NonFiniteError, match="q became nan at step 2"):
        guard.check_metrics({"loss": torch.tensor([0.5]), "q": float("nan")}, step=2)
    with pytest.raises(NonFiniteError, match="actor_loss became nan at step 3"):
        guard.check_metrics({"loss": 0.5, "actor_loss": torch.tensor(float("nan"))}, step=3)


def test_a_cpu_run_saves_no_gpu_rng_state(tmp_path):
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200))
    state = checkpoints.load(str(tmp_path / "run"))
    assert set(state["rng"]) == {"torch"}


def test_a_run_saved_on_another_device_resumes_with_its_noise_reseeded_and_says_so(tmp_path, capsys):
    """A GPU's generator state is 16 bytes, a CPU's 5056: loading one into the other re-seeds from it."""
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200))
    (path,) = checkpoints.list_checkpoints(str(tmp_path / "run" / "checkpoints"))
    state = torch.load(path, weights_only=True)
    noise = state["agent"]["learner"]["noise"]
    state["agent"]["learner"]["noise"] = [torch.arange(16, dtype=torch.uint8) + k for k in range(len(noise))]
    save_edited_checkpoint(state, path)
    capsys.readouterr()
    summary = train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200))
    assert summary["steps"] == 400
    out = capsys.readouterr().out
    assert "a run saved on another device: its noise generators were re-seeded" in out, out


def _cell(device: str) -> grid.Cell:
    return grid.Cell("dmc:cartpole-swingup", "sac", (0,), "unused", {"device": device})


@pytest.mark.parametrize(
    "device,gpus,fragment",
    [
        ("cuda", 0.0, "but --gpus_per_cell is 0, so Ray would start every cell on GPU 0 at once"),
        ("cuda:0", 0.0, "but --gpus_per_cell is 0"),
        ("cuda:1", 1.0, "Ray gives each cell its GPU as cuda:0"),
        ("cpu", 0.5, "--gpus_per_cell=0.5 would hold a GPU idle"),
        ("cuda", 1.0, None),
        ("cuda", 0.5, None),
        ("cpu", 0.0, None),
    ],
)
def test_a_sweeps_device_and_its_gpu_request_must_agree(device, gpus, fragment):
    if fragment is None:
        checks.check_devices([_cell(device)], gpus)
        return
    with pytest.raises(sweep_file.SweepError) as caught:
        checks.check_devices([_cell("cuda" if gpus else "cpu"), _cell(device)], gpus)  # The second cell is refused.
    assert fragment in str(caught.value) and "\n" not in str(caught.value)


def test_a_gpu_sweep_without_gpus_per_cell_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    _fake_gpus(monkeypatch)
    path = tmp_path / "sweep.py"
    path.write_text(
        "from ml_collections import config_dict\n\n\ndef get_config():\n    return config_dict.ConfigDict("
        "{'base': 'configs/smoke.py', 'envs': ['dmc:cartpole-swingup'], 'agents': ['sac'], 'seeds': [0], "
        "'overrides': {'device': 'cuda'}})\n"
    )
    code = sweep_in_process(f"--sweep={path}", f"--dir={tmp_path / 'out'}")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--gpus_per_cell is 0" in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_gpu_replay_copies_its_batches_from_pinned_memory(monkeypatch):
    """`non_blocking` overlaps a copy to the GPU only from pinned memory; a CPU replay pins nothing."""
    assert ReplayBuffer(8, 3, 1, device="cuda").pins and not ReplayBuffer(8, 3, 1, device="cpu").pins
    replay = ReplayBuffer(8, 3, 1, seeds=(0, 1), device="cpu")
    for lane in range(2):
        first = replay.add_observation(np.ones(3, np.float32), lane)
        replay.add_transition(first, np.zeros(1), 1.0, 0.99, replay.add_observation(np.ones(3, np.float32), lane), lane)
    pinned = []
    monkeypatch.setattr(torch.Tensor, "pin_memory", lambda t: pinned.append(t.shape) or t)
    replay.sample(4)
    assert pinned == []
    replay.pins = True  # As on a GPU, whose copy this CPU build of torch cannot make.
    batch = replay.sample(4)
    assert pinned == [field.shape for field in batch] and len(pinned) == 5


def test_a_timing_waits_for_the_gpu_before_and_after(monkeypatch):
    waited = []
    monkeypatch.setattr(torch.cuda, "synchronize", lambda device=None: waited.append(str(device)))
    seconds, value = timing.elapsed("cuda:0", lambda x: waited.append("run") or x, 7)
    assert waited == ["cuda:0", "run", "cuda:0"] and value == 7 and seconds >= 0
    waited.clear()
    timing.elapsed("cpu", lambda: waited.append("run"))
    assert waited == ["run"]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_gpu_checks_cpu_half_trains_resumes_renders_and_times(tmp_path):
    """`benchmarks/gpu_check.sh`, what a session lent a GPU runs, passes here on the CPU."""
    log = tmp_path / "gpu_check.txt"
    env = {**os.environ, "GPU_CHECK_LOG": str(log), "PYTHON": sys.executable}
    done = subprocess.run(
        ["bash", "benchmarks/gpu_check.sh", "--cpu"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    text = log.read_text()
    assert done.returncode == 0, text[-3000:]
    for line in ("## train: exit 0", "Resumed", "## render: exit 0", "## update_speed: exit 0", "every step passed"):
        assert line in text, text[-3000:]


def _count_reads(monkeypatch) -> list[str]:
    """Every read of a tensor's value by the host (`.item()`, `.tolist()`, `bool()`, ...): each a wait on a GPU."""
    reads = []
    for name in ("item", "tolist", "__bool__", "__int__", "__float__"):
        original = getattr(torch.Tensor, name)
        monkeypatch.setattr(torch.Tensor, name, lambda t, *a, _f=original, _n=name: reads.append(_n) or _f(t, *a))
    return reads


def _metrics(q: float, loss: float = 0.5) -> dict[str, torch.Tensor]:
    return {"loss": torch.tensor([loss, loss]), "q": torch.tensor([1.0, q])}


@pytest.mark.parametrize(
    "qs,raised_at,error",
    [
        ([1.0] * 8, 8, None),
        ([1.0, float("nan"), 1.0, float("inf")], 4, "q of seed 1 became nan at step 2"),  # The first, at its step.
        ([1.0, 1.0, float("inf"), 1.0], 4, "q of seed 1 became inf at step 3"),
        ([1e12, 1.0, float("nan"), 1.0], 4, "q of seed 1 became nan at step 3"),  # Diverging, then non-finite.
    ],
)
def test_a_gpu_runs_guard_reads_every_few_updates_and_names_the_step_it_went_bad(qs, raised_at, error, monkeypatch):
    warned = []
    guard = FinitenessGuard(list, warned.append, (0, 1), read_every=4)
    reads = _count_reads(monkeypatch)
    for step, q in enumerate(qs, start=1):
        if step < raised_at or error is None:
            guard.check_metrics(_metrics(q), step)
            assert len(reads) == step // 4, reads  # One read per 4 updates, none between.
        else:
            with pytest.raises(NonFiniteError, match=error):
                guard.check_metrics(_metrics(q), step)
    if qs[0] > 1e10:
        assert warned == ["warning: q of seed 1 is 1e+12 at step 1: the run is diverging."]


def test_a_gpu_runs_guard_reads_at_once_before_a_row_or_a_checkpoint():
    guard = FinitenessGuard(list, print, (0,), read_every=100)
    guard.check_metrics({"q": torch.tensor([float("nan")])}, 5)  # Held on the device.
    with pytest.raises(NonFiniteError, match="q became nan at step 5"):
        guard.check_tensors(6)
    guard.check_metrics({"q": torch.tensor([float("nan")])}, 7)
    with pytest.raises(NonFiniteError, match="q became nan at step 7"):
        guard.check_metrics({"q": torch.tensor([float("nan")])}, 7, now=True)
    guard.check_metrics({"q": torch.tensor([1.0])}, 8)
    with pytest.raises(NonFiniteError, match="loss became nan at step 9"):  # Other metrics: those held read first.
        guard.check_metrics({"loss": torch.tensor([float("nan")])}, 9, now=True)
