"""A run's bad input: one `error:` line naming the problem and the fix (exit 2), no traceback, nothing written."""

import os

import pytest

import environments
from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.cli import ROOT, RUN, SMOKE, SWEEP, cli, one_line_error
from tests.fakes import small_tmpfs, smoke_config

BAD_TRAIN_INPUT = [
    (["--config.agent.n_step=0"], "agent.n_step must be >= 1"),
    (["--config.agent.updates_per_step=0"], "agent.updates_per_step"),
    (["--config.agent.alpha=inf"], "agent.alpha must be a finite number"),
    (["--config.agent.alpha=nan"], "agent.alpha must be a finite number"),
    (["--config.agent.tau=5"], "agent.tau must be in (0, 1]"),
    (["--config.agent.actor_lr=0"], "agent.actor_lr must be a finite number > 0"),
    (["--config.agent.critic_lr=-1"], "agent.critic_lr"),
    (["--config.agent.hidden=()"], "agent.hidden"),
    (["--config.video_every=-5"], "video_every must be an integer >= 0"),
    (["--config.threads=-3"], "threads must be an integer >= 0"),
    (["--config.keep_checkpoints=0"], "keep_checkpoints"),
    (["--config.agent.name=sac", "--config.agent.entropy_estimator=gaussian"], "a field of sspg"),
]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("overrides,fragment", BAD_TRAIN_INPUT)
def test_bad_training_input_is_one_line(tmp_path, overrides, fragment):
    workdir = tmp_path / "run"
    done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", *overrides)
    one_line_error(done, fragment)
    assert not workdir.exists()


def test_a_bad_field_is_named_before_torch_is_imported(tmp_path):
    """The config is checked before the seconds torch takes to import: a typo costs a fraction of a second."""
    probe = (
        "import atexit, runpy, sys; atexit.register(lambda: print('torch imported:', 'torch' in sys.modules)); "
        f"sys.argv = [{RUN!r}, '--config={SMOKE}', '--config.workdir={tmp_path / 'run'}', '--config.agent.tau=5']; "
        f"runpy.run_path({RUN!r}, run_name='__main__')"
    )
    done = cli("-c", probe)
    one_line_error(done, "agent.tau must be in (0, 1]")
    assert "torch imported: False" in done.stdout, done.stdout


@pytest.mark.parametrize("tool, flag", [(RUN, "config"), (SWEEP, "sweep")])
def test_missing_and_broken_config_files_are_one_line(tmp_path, tool, flag):
    extra = [f"--dir={tmp_path / 'out'}"] if tool == SWEEP else []
    one_line_error(
        cli(tool, f"--{flag}={tmp_path / 'nope.py'}", *extra), f"{flag} file {tmp_path / 'nope.py'} does not"
    )
    broken = tmp_path / "broken.py"
    broken.write_text("def get_config(:\n    pass\n")
    one_line_error(cli(tool, f"--{flag}={broken}", *extra), "syntax error at line 1")
    base = SMOKE if tool == RUN else os.path.join(ROOT, "sweeps", "smoke.py")
    one_line_error(cli(tool, f"--{flag}={base}", f"--{flag}.nonsense=1", *extra), f"bad {flag} (--{flag}.nonsense)")
    assert not (tmp_path / "out").exists()


def test_an_unknown_config_variant_is_its_own_message_without_the_traceback(tmp_path):
    done = cli(RUN, f"--config={SMOKE}:td3-fujimot", f"--config.workdir={tmp_path / 'run'}")
    one_line_error(done, f"bad config ({SMOKE}:td3-fujimot): Unknown config variant 'td3-fujimot': expected an agent")
    assert "Traceback" not in done.stderr and "td3-fujimoto" in done.stderr  # The presets are listed.


def test_a_workdir_that_is_a_file_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    one_line_error(cli(RUN, f"--config={SMOKE}", f"--config.workdir={blocker}"), "is a file")


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_read_only_workdir_is_refused_before_anything_is_built(tmp_path):
    with small_tmpfs(str(tmp_path / "ro"), "ro,size=1m") as ro:
        done = cli(RUN, f"--config={SMOKE}", f"--config.workdir={ro}/run")
        one_line_error(done, "read-only")


@pytest.mark.parametrize(
    "bad,where",
    [
        ("--config.num_step=3", "(--config.num_step): no such config field: 'num_step' Did you mean"),
        ("--config.agent.alpah=3", "(--config.agent.alpah): no such config field: 'alpah'"),
        ("--config.num_steps=abc", "(--config.num_steps): flag --config.num_steps=abc"),
    ],
)
def test_a_bad_override_is_named_alone_not_beside_the_good_ones(bad, where, tmp_path):
    done = cli("launch/run.py", f"--config={SMOKE}", bad, f"--config.workdir={tmp_path}", "--config.seed=1")
    one_line_error(done, f"bad config {where}")


def test_gymnasiums_retired_versions_get_one_line_pointing_at_v5(tmp_path):
    done = cli(RUN, "--config=configs/smoke.py", "--config.env=gym:Hopper-v3", f"--config.workdir={tmp_path}/run")
    one_line_error(done, "v2/v3 need mujoco-py", warnings=True)
    assert "use gym:Hopper-v5" in done.stderr
    with pytest.raises(ValueError) as info:
        environments.make("gym:Hoper-v3")
    assert "Hopper-v3" not in str(info.value) and "Hopper-v2" not in str(info.value)  # No retired id offered.


def test_start_steps_past_num_steps_is_warned_once(tmp_path, capsys):
    train(smoke_config(tmp_path, num_steps=100, start_steps=200, eval_every=100, checkpoint_every=100))
    out = capsys.readouterr().out
    assert out.count("warning: start_steps (200) >= num_steps (100)") == 1


def test_a_sac_workdir_resumed_as_sspg_names_the_agent_first(tmp_path):
    train(smoke_config(tmp_path, "sac", num_steps=100, eval_every=100, checkpoint_every=100))
    with pytest.raises(ConfigError) as info:
        train(smoke_config(tmp_path, "sspg", num_steps=200))
    assert "(agent.name: 'sac' there, 'sspg' now)" in str(info.value)


def test_a_config_or_sweep_file_whose_get_config_raises_is_one_line_naming_it(tmp_path):
    broken = tmp_path / "broken.py"
    broken.write_text("def get_config(variant=None):\n    raise RuntimeError('broken on purpose')\n")
    for entry, flag in (("run.py", "config"), ("sweep.py", "sweep")):
        args = [os.path.join(ROOT, "launch", entry), f"--{flag}={broken}"]
        done = cli(*args, *([f"--dir={tmp_path / 'out'}"] if flag == "sweep" else []))
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert lines[0] == f"error: bad {flag} ({broken}): RuntimeError: broken on purpose", lines[0]


def test_a_single_run_on_a_groups_seed_folder_is_refused(tmp_path):
    group = tmp_path / "run"
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200, seeds=(0, 1)))
    with pytest.raises(ConfigError, match=f"{group / 'seed0'} is a seed's folder of the group trained in {group}"):
        train(smoke_config(tmp_path, num_steps=400, workdir=str(group / "seed0")))
    assert not (group / "seed0" / "checkpoints").exists()


@pytest.mark.parametrize(
    "args, said",
    [
        (["--config=/dev/zero"], "config file /dev/zero is not a regular file (a folder or a device?)"),
        (["--config=configs"], "config file configs is not a regular file"),
        (
            ["--config=configs/smoke.py", "--confg.num_steps=5"],
            "unknown flag --confg in --confg.num_steps (did you mean --config.num_steps?)",
        ),
        (
            ["--config=configs/smoke.py", "--config.agent.learning_rate=0.1"],
            "(did you mean config.agent.actor_lr or config.agent.critic_lr?)",
        ),
    ],
)
def test_a_mistyped_flag_or_file_is_one_line_naming_the_fix(args, said):
    done = cli(RUN, *args)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and said in lines[0], done.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_an_unknown_task_leaves_no_workdir_behind(tmp_path):
    done = cli(RUN, "--config=configs/smoke.py", "--config.env=dmc:walker-wlak", f"--config.workdir={tmp_path / 'r'}")
    assert done.returncode == 2 and "Unknown task 'dmc:walker-wlak'" in done.stderr
    assert not (tmp_path / "r").exists()  # Not an empty folder holding a .lock.
