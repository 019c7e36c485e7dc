"""The docs read in short sections, and every command they show still names files and fields that exist.

A command is checked without running it (a process a command would cost minutes): its script exists; a
`launch/run.py` command's config file builds with its parameter and each `--config.<field>` is a field of it;
a sweep's file exists and each flag is one `launch/sweep.py` defines; an eval or benchmark script's flags are
ones it takes. Placeholders (`<run>`, `my_sweep.py`, `...`) are left alone.
"""

import os
import re
import shlex

import pytest

from tests.cli import ROOT

DOCS = ["README.md", "WORKSPACE.md", "docs/usage.md", "docs/learner.md"]
MAX_WORDS = 120


def _paragraphs(text: str) -> list[str]:
    """Paragraphs and list items outside code blocks and tables (a list item is its own paragraph)."""
    out, current, fence = [], [], False
    for line in text.splitlines():
        if line.strip().startswith("```"):
            fence = not fence
            out, current = out + [" ".join(current)] * bool(current), []
            continue
        if fence:
            continue
        if not line.strip() or line.startswith("#") or line.lstrip().startswith("|"):
            out, current = out + [" ".join(current)] * bool(current), []
            continue
        if re.match(r"^\s*([-*]|\d+\.)\s", line) and current:
            out, current = out + [" ".join(current)], []
        current.append(line.strip())
    return out + [" ".join(current)] * bool(current)


@pytest.mark.parametrize("doc", DOCS)
def test_no_paragraph_runs_past_about_120_words(doc):
    with open(os.path.join(ROOT, doc)) as f:
        long = [p[:80] for p in _paragraphs(f.read()) if len(p.split()) > MAX_WORDS]
    assert not long, long


def _commands(text: str) -> list[str]:
    """Every `python <script>.py ...` shown: in code blocks (continuation lines joined) and in inline code."""
    found = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip()
            if re.match(r"^(\w+=\S+ )*python [\w/]+\.py", line):
                found.append(line)
    for span in re.findall(r"`([^`\n]*python [\w/]+\.py[^`\n]*)`", text):
        found.append(span.strip())
    return found


def _run_fields():
    from agents import registry
    from configs import base
    from launch.training.resolve import flatten

    fields = set(flatten(base.make("dmc:walker-walk", "x").to_dict()))
    return fields | {f"agent.{name}" for name in registry.all_fields()}


def _flags_of(script: str) -> set[str]:
    with open(os.path.join(ROOT, script)) as f:
        source = f.read()
    return set(re.findall(r"add_argument\(\s*\"--([\w-]+)\"", source)) | set(
        re.findall(r"DEFINE_\w+\(\s*\"(\w+)\"", source)
    )


def _check(command: str, run_fields: set[str]) -> list[str]:
    words = shlex.split(command.split(" # ")[0].replace("python -m", "python"))
    words = words[[w.startswith("python") for w in words].index(True) + 1 :]
    script, args = words[0], words[1:]
    wrong = []
    if not os.path.exists(os.path.join(ROOT, script)):
        return [f"{script} does not exist"]
    flags = {a[2:].split("=", 1)[0]: a.partition("=")[2] for a in args if a.startswith("--")}
    if script == "launch/run.py":
        from launch.sweeping.sweep_file import load_python_file

        file, _, parameter = flags.get("config", "").partition(":")
        module = load_python_file(file) if file else None
        if module is not None:
            module.get_config(parameter) if parameter else module.get_config()
        for flag in flags:
            if flag.startswith("config.") and flag[len("config.") :] not in run_fields:
                wrong.append(f"--{flag} is no field")
            elif not flag.startswith("config") and flag not in _flags_of("launch/run.py"):
                wrong.append(f"--{flag} is no flag of launch/run.py")
    elif script == "launch/sweep.py":
        from launch.sweeping import grid

        sweep = flags.get("sweep", "")
        if sweep.startswith("sweeps/") and not os.path.exists(os.path.join(ROOT, sweep)):
            wrong.append(f"{sweep} does not exist")
        for flag in flags:
            if flag.startswith("sweep.") and flag[len("sweep.") :] not in grid.FIELDS:
                wrong.append(f"--{flag} is no sweep field")
            elif not flag.startswith("sweep") and flag not in _flags_of("launch/sweep.py"):
                wrong.append(f"--{flag} is no flag of launch/sweep.py")
    else:
        known = _flags_of(script)
        wrong += [f"--{flag} is no flag of {script}" for flag in flags if flag not in known]
    return wrong


def test_every_command_the_docs_show_names_files_fields_and_flags_that_exist():
    run_fields = _run_fields()
    problems, checked = [], 0
    for doc in DOCS:
        with open(os.path.join(ROOT, doc)) as f:
            for command in _commands(f.read()):
                if re.search(r"<|\.\.\.|my_\w+\.py|\*", command):
                    continue  # A placeholder, not a command to run as shown.
                checked += 1
                problems += [f"{doc}: {command}: {why}" for why in _check(command, run_fields)]
    assert checked >= 25, checked
    assert not problems, problems
