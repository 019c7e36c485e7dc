"""Checkpoints: their format and safe loading, checksums, reproducible bytes, `latest` and the folder a run owns, and
a full disk that leaves the last good one intact."""

import json
import os
import pickle
import subprocess
import zipfile

import pytest
import torch

from launch.training import checkpoints
from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.cli import RENDER, RUN, SMOKE, cli, one_line_error, render_cli
from tests.fakes import checkpointed_run, save_edited_checkpoint, small_tmpfs, smoke_config


class _Payload:
    def __reduce__(self):
        return (os.system, ("touch /tmp/sspg-pwned",))


def _tensors(value, prefix=""):
    if isinstance(value, torch.Tensor):
        yield prefix, value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _tensors(v, f"{prefix}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _tensors(v, f"{prefix}[{i}]")


def _flip_a_bit_in_a_tensor(path: str) -> None:
    """Flips one bit in the middle of the largest tensor's bytes inside a checkpoint's zip (no CRC is updated)."""
    with zipfile.ZipFile(path) as zf:
        info = max((i for i in zf.infolist() if "/data/" in i.filename), key=lambda i: i.file_size)
    with open(path, "r+b") as f:
        f.seek(info.header_offset + 26)
        name_len, extra_len = (int.from_bytes(f.read(2), "little") for _ in range(2))
        where = info.header_offset + 30 + name_len + extra_len + info.file_size // 2
        f.seek(where)
        byte = f.read(1)[0]
        f.seek(where)
        f.write(bytes([byte ^ 0x10]))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("tool", ["render", "resume"])
@pytest.mark.parametrize("written_by", ["before the seed axis", "a newer version"])
def test_a_checkpoint_of_another_format_is_refused_in_one_line(smoke_ckpt, tmp_path, tool, written_by):
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    assert state["format"] == checkpoints.FORMAT
    if written_by == "before the seed axis":  # No format field; one evaluation environment's state, counters only.
        del state["format"]
        state["eval_env_rng"] = state["eval_env_rng"][0]
        state["loop"] = {"total_steps": 100, "total_episodes": 1}
    else:
        state["format"] = checkpoints.FORMAT + 1
    workdir = tmp_path / "run"
    (workdir / "checkpoints").mkdir(parents=True)
    save_edited_checkpoint(state, workdir / "checkpoints" / "ckpt-100.pt")
    if tool == "render":
        done = render_cli("--ckpt", str(workdir), "--out", str(tmp_path / "v.mp4"))
    else:
        done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}")
    version = 1 if written_by == "before the seed axis" else checkpoints.FORMAT + 1
    one_line_error(done, f"has format {version} and this code reads format {checkpoints.FORMAT}")
    assert not (tmp_path / "v.mp4").exists()


def test_a_checkpoint_of_format_2_from_before_the_field_still_loads(smoke_ckpt):
    state = torch.load(os.path.join(smoke_ckpt, "checkpoints", "latest"), weights_only=True)
    del state["format"], state[checkpoints.CHECKSUMS]  # Written before the format field existed: told by its layout.
    state[checkpoints.CHECKSUMS] = checkpoints.checksums(state)  # (One without checksums is refused: round 4.)
    path = os.path.join(os.path.dirname(smoke_ckpt), "unversioned.pt")
    torch.save(state, path)
    assert checkpoints.load(path)["seed_index"] == 0


@pytest.mark.parametrize("tool", ["render", "resume"])
def test_a_pickle_with_code_is_refused_without_running_it_or_suggesting_the_unsafe_load(tmp_path, tool):
    if os.path.exists("/tmp/sspg-pwned"):
        os.remove("/tmp/sspg-pwned")
    workdir = tmp_path / "run"
    (workdir / "checkpoints").mkdir(parents=True)
    with open(workdir / "checkpoints" / "ckpt-100.pt", "wb") as f:
        torch.save({"config": "{}", "agent": _Payload()}, f, pickle_module=pickle)
    if tool == "render":
        done = render_cli("--ckpt", str(workdir))
    else:
        done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}")
    one_line_error(done, "holds objects other than tensors and plain values")
    assert "weights_only=False" not in done.stderr and not os.path.exists("/tmp/sspg-pwned")


def test_an_empty_or_cut_config_json_is_rebuilt_from_the_checkpoint(tmp_path):
    train(smoke_config(tmp_path, num_steps=200))
    path = tmp_path / "run" / "config.json"
    full = path.read_text()
    for broken in ("", full[: len(full) // 2]):
        path.write_text(broken)
        assert train(smoke_config(tmp_path, num_steps=200))["steps"] == 200
        assert json.loads(path.read_text())["env"] == "dmc:cartpole-swingup"


def test_stale_temporary_checkpoints_are_removed_at_start(tmp_path):
    train(smoke_config(tmp_path, num_steps=200))
    stale = tmp_path / "run" / "checkpoints" / "ckpt-400.pt.tmp"
    stale.write_bytes(b"half a checkpoint")
    train(smoke_config(tmp_path, num_steps=400))
    assert not stale.exists()
    assert os.path.basename(os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")) == "ckpt-400.pt"


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_full_disk_is_named_leaves_no_tmp_and_resume_works_after(tmp_path):
    with small_tmpfs(str(tmp_path / "small"), "size=160k") as small:
        workdir = os.path.join(small, "run")
        done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=400")
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and lines[-1].startswith("error:"), done.stderr
        assert "no space left on device" in lines[-1] and "ckpt-" in lines[-1]
        assert "Traceback" not in done.stderr
        ckpts = os.path.join(workdir, "checkpoints")
        assert not [n for n in os.listdir(ckpts) if n.endswith(".tmp")]
        subprocess.run(["mount", "-o", "remount,size=8m", small], check=True)
        done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=400")
        assert done.returncode == 0, done.stderr


def test_two_runs_of_one_config_write_identical_checkpoint_tensors(tmp_path):
    """Replay's slots that hold only an episode's last observation are zeros, not uninitialised memory."""
    saved = []
    for name in ("a", "b"):
        config = smoke_config(tmp_path / name, num_steps=250, checkpoint_every=250, eval_every=250)
        train(config)
        saved.append(dict(_tensors(torch.load(tmp_path / name / "run" / "checkpoints" / "latest", weights_only=True))))
    assert saved[0].keys() == saved[1].keys() and any("replay" in k for k in saved[0])
    for key, value in saved[0].items():
        assert value.dtype == saved[1][key].dtype and value.shape == saved[1][key].shape, key
        assert value.numpy().tobytes() == saved[1][key].numpy().tobytes(), f"{key} differs between identical runs"


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_flipped_bit_in_a_stored_tensor_is_refused_naming_the_file_and_the_previous_one(tmp_path):
    cfg = smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200)
    train(cfg)
    run = tmp_path / "run"
    older, newest = checkpoints.list_checkpoints(str(run / "checkpoints"))
    _flip_a_bit_in_a_tensor(newest)
    with pytest.raises(checkpoints.CheckpointError) as caught:
        checkpoints.load(newest)
    message = str(caught.value)
    assert f"Checkpoint {newest} is damaged" in message and "checksum" in message, message
    assert f"The previous complete checkpoint is {older}: delete {newest} to resume from it." in message
    checkpoints.load(older)  # The one before it is whole.
    # Resuming and rendering read it through `load`: both are the same one line, nothing resumes.
    resumed = cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=600")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1 and "is damaged" in err[0], resumed.stderr
    rendered = cli(RENDER, "--ckpt", str(run), "--out", str(tmp_path / "v.mp4"), "--episodes", "1")
    err = [line for line in rendered.stderr.splitlines() if line.strip()]
    assert rendered.returncode != 0 and len(err) == 1 and "is damaged" in err[0], rendered.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_damaged_weight_with_its_checksums_key_renamed_is_refused(tmp_path):
    """The round's attack: one bit in a tensor, and `checksums` renamed `checksumr`, so that no check would run."""
    import torch

    from launch.training import checkpoints

    run = checkpointed_run(tmp_path)
    older, newest = checkpoints.list_checkpoints(str(run / "checkpoints"))
    state = torch.load(newest, weights_only=True)
    state["checksumr"] = state.pop(checkpoints.CHECKSUMS)
    weight = next(v for v in state["agent"]["learner"]["policy"].values() if isinstance(v, torch.Tensor))
    weight.view(-1).view(torch.int32)[0] ^= 1 << 3  # One flipped bit: still a finite weight.
    torch.save(state, newest)
    with pytest.raises(checkpoints.CheckpointError) as caught:
        checkpoints.load(newest)
    message = str(caught.value)
    assert "is damaged: its 'checksums' entry, which is missing or unreadable" in message, message
    assert f"The previous complete checkpoint is {older}" in message
    resumed = cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=600")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1 and "is damaged" in err[0], resumed.stderr


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """Two finished smoke runs, of 600 and 400 steps: (other, mine), which a test copies before changing."""
    root = tmp_path_factory.mktemp("two_runs")
    return checkpointed_run(root / "other", steps=600), checkpointed_run(root / "mine", steps=400)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("how", ["absolute", "relative"])
def test_latest_pointing_outside_the_runs_own_checkpoints_is_refused(tmp_path, how, two_runs):
    import shutil

    other = two_runs[0]
    run = shutil.copytree(two_runs[1], tmp_path / "mine", symlinks=True)
    foreign = checkpoints.list_checkpoints(str(other / "checkpoints"))[-1]
    target = foreign if how == "absolute" else os.path.relpath(foreign, run / "checkpoints")
    latest = run / "checkpoints" / checkpoints.LATEST
    latest.unlink()
    latest.symlink_to(target)
    resumed = cli(RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=800")
    err = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert resumed.returncode != 0 and len(err) == 1, resumed.stderr
    assert f"points at {target}, which is not a checkpoint of" in err[0] and "resumes only from its own" in err[0]
    assert "ckpt-400.pt" in err[0]  # The fix names the run's own newest.


def test_latest_as_a_folder_names_the_checkpoints_that_exist(tmp_path, two_runs):
    import shutil

    run = shutil.copytree(two_runs[1], tmp_path / "mine", symlinks=True)
    latest = run / "checkpoints" / checkpoints.LATEST
    latest.unlink()
    latest.mkdir()
    with pytest.raises(
        checkpoints.CheckpointError,
        match="is a folder, not a link to a checkpoint: remove .* to resume from the newest, .*ckpt-400.pt",
    ):
        checkpoints.load(str(run))


def test_a_checkpoints_path_that_is_a_file_is_refused_at_the_start(tmp_path):
    from launch.training.train import train
    from tests.fakes import smoke_config

    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "checkpoints").write_text("not a folder")
    with pytest.raises(ConfigError, match="checkpoints is a file, not a folder"):
        train(smoke_config(tmp_path, num_steps=400))
