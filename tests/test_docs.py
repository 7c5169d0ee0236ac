"""The README and the docs pages say what the code does: ids registered, commands that
exist and run as written, the README short and its test command the one CI runs."""

import glob
import os
import re

import gymnasium as gym
import pytest

import mtg_envs  # noqa: F401

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGES = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))


def _text(path):
    with open(path) as f:
        return f.read()


def _verbs(capsys):
    from mtg_envs.cli import main

    with pytest.raises(SystemExit):
        main(["--help"])
    usage = capsys.readouterr().out
    return set(re.search(r"\{([a-z,-]+)\}", usage).group(1).split(","))


def test_the_readme_is_short_and_its_test_command_is_cis():
    readme = _text(os.path.join(ROOT, "README.md"))
    assert len(readme.splitlines()) <= 250
    ci = _text(os.path.join(ROOT, ".ci", "run"))
    command = re.search(r"```bash\n(python3 -m venv .venv .*\[dev\].*)\n```", readme).group(1)
    for part in command.split(" && "):
        assert part.replace("pip install ", "pip install -q ") in ci or part in ci, part


@pytest.mark.parametrize("path", PAGES, ids=os.path.basename)
def test_env_ids_in_the_docs_are_registered(path):
    for env_id in set(re.findall(r"mtg_envs/[A-Za-z]+-v\d+", _text(path))):
        if env_id.endswith("-v0"):
            continue  # the docs may say that -v0 is gone
        assert env_id in gym.registry, f"{os.path.basename(path)} names {env_id}"


@pytest.mark.parametrize("path", PAGES, ids=os.path.basename)
def test_commands_in_the_docs_exist_and_run_as_written(path, capsys):
    verbs = _verbs(capsys)
    text = _text(path)
    for verb in re.findall(r"mtg-envs ([a-z][a-z-]+)", text):
        assert verb in verbs, f"{os.path.basename(path)}: `mtg-envs {verb}` is no command"
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            assert not re.match(r"\s*mtg-envs ", line), (
                f"{os.path.basename(path)}: a bare `mtg-envs` line fails in a new shell "
                f"(write .venv/bin/mtg-envs): {line}")
