"""The command line's conventions: -h, --version, choices in --help, and one error style.

Every bad invocation below, whoever wrote the command, must fail the same way: exit code 2,
nothing on stdout, no traceback or rich panel, and a first line ``error: WHERE: WHAT``
naming the flag (or argument) at fault.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from micobot import __version__
from micobot.cli import app
from micobot.cli.common import error_message
from tests.clirun import micobot

runner = CliRunner()
STYLE = re.compile(r"^error: (?P<where>--[a-z][a-z0-9-]*|[A-Z][A-Z_]*|'[^']+'): (?P<what>\S.*)$")

# (arguments, the flag or argument named, a fragment of what is said)
BAD = [
    (["run", "--mood", "happy"], "--mood", "'happy' is not one of positive, negative"),
    (["run", "--initiative", "sideways"], "--initiative", "is not one of mixed, robot, human"),
    (["run", "--engine", "gpt"], "--engine", "'gpt' is not one of offline, llm"),
    (["run", "--meta-planner", "gpt"], "--meta-planner", "'gpt' is not one of offline, llm"),
    (["run", "--seed", "x"], "--seed", "integer"),
    (["run", "--seed", "-1"], "--seed", "greater than or equal to 0"),
    (["run", "--seed"], "--seed", "requires an argument"),
    (["run", "--sed", "3"], "--sed", "no such option (did you mean"),
    (["run", "--person-p-help", "2"], "--person-p-help", "must be in [0, 1]"),
    (["run", "--method", "nope"], "--method", "'nope' is not one of micobot, ask"),
    (["run", "--task", "no_such_task"], "--task", "unknown task 'no_such_task'"),
    (["run", "--render", "/dev/null/x.gif"], "--render", "no folder /dev/null"),
    (["run", "--log", "/dev/null/x.jsonl"], "--log", "no folder /dev/null"),
    (["runn"], "'runn'", "no such command (did you mean run?)"),
    (["parse"], "--utterance", "missing"),
    (["tasks", "show"], "NAME", "missing"),
    (["tasks", "show", "no_such_task"], "NAME", "unknown task 'no_such_task'"),
    (["tasks", "shw"], "'shw'", "no such command (did you mean show?)"),
    (["plan", "--solver", "magic"], "--solver", "'magic' is not one of dp, brute"),
    (["plan", "--robot-p-help", "0"], "--robot-p-help", "must be in (0, 1]"),
    (["plan", "--robot-p-help", "0.5", "--p-help", "0.5"], "--p-help", "give --robot-p-help only"),
    (["plan", "-c", "robot does it"], "--constraint", "cannot read the constraint"),
    (["bench", "--backend", "slurm"], "--backend", "'slurm' is not one of local, ray"),
    (["bench", "--seeds", "train"], "--seeds", "'train' is not one of dev, test"),
    (["serve", "--port", "0"], "--port", "greater than or equal to 1"),
]


@pytest.mark.parametrize(("args", "where", "what"), BAD, ids=[" ".join(b[0]) for b in BAD])
def test_every_bad_invocation_has_the_one_error_style(args: list[str], where: str, what: str):
    result = runner.invoke(app, args)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    found = STYLE.match(lines[0])
    assert found, lines
    assert found["where"] == where
    assert what in found["what"], found["what"]
    assert not found["what"].endswith(".")
    for wrong in ("Traceback", "Usage:", "╭", "Invalid value", "value error"):
        assert wrong not in result.stderr


def test_the_table_has_at_least_twenty_invocations_over_several_commands():
    assert len(BAD) >= 20
    assert len({args[0] for args, _, _ in BAD}) >= 6


def test_the_error_line_from_a_hint_and_from_typers_choice_message():
    from typer._click.exceptions import BadParameter

    raw = BadParameter("Value error, 'happy' is not one of 'positive', 'negative'.")
    raw.param_hint = "--mood"
    assert error_message(raw) == "error: --mood: 'happy' is not one of positive, negative"
    assert error_message(BadParameter("Something broke.")) == "error: something broke"


def test_version_and_short_help():
    version = runner.invoke(app, ["--version"])
    assert version.exit_code == 0
    assert version.stdout.strip() == f"micobot {__version__}"
    for args in (["-h"], ["run", "-h"], ["tasks", "show", "-h"]):
        result = runner.invoke(app, args)
        assert result.exit_code == 0, args
        assert "Usage:" in result.stdout


def test_run_help_lists_the_choices_of_closed_sets():
    text = micobot("run", "--help").stdout
    assert "positive|negative" in text  # --mood
    assert "mixed|robot|human" in text  # --initiative
    assert "offline|llm" in text  # --engine and each part
    assert "--person-p-help" in text
    assert "--p-help " not in text  # the old name works, hidden (see below)


def test_shell_completion_is_offered():
    text = runner.invoke(app, ["--help"]).stdout
    assert "--install-completion" in text
    assert "--show-completion" in text


def test_the_old_p_help_name_still_works_with_a_warning():
    old = runner.invoke(app, ["plan", "--p-help", "0.5", "--json"])
    new = runner.invoke(app, ["plan", "--robot-p-help", "0.5", "--json"])
    assert old.exit_code == new.exit_code == 0
    assert old.stdout == new.stdout
    assert '"p_help": 0.5' in new.stdout
    assert "warning: --p-help is deprecated here: use --robot-p-help" in old.stderr
    assert new.stderr == ""


def test_a_frames_folder_is_created_only_under_an_existing_folder_and_said(tmp_path: Path):
    target = tmp_path / "frames"
    made = runner.invoke(app, ["run", "--seed", "1", "--render", str(target), "--json"])
    assert made.exit_code == 0, made.stderr
    assert f"created folder {target}" in " ".join(made.stderr.split())
    turns = json.loads(made.stdout)["turns"]
    assert len(sorted(target.glob("frame_*.png"))) == turns + 1  # the start, then one a turn
    deep = tmp_path / "no" / "such" / "frames"
    refused = runner.invoke(app, ["run", "--seed", "1", "--render", str(deep)])
    assert refused.exit_code == 2
    assert not (tmp_path / "no").exists()


def test_piped_output_is_not_hard_wrapped():
    out = micobot("run", "--seed", "2", env={"COLUMNS": "40"})
    assert out.returncode == 0, out.stderr
    long_lines = [line for line in out.stdout.splitlines() if len(line) > 40]
    assert long_lines  # the robot's sentences stay whole lines
    assert any(line.startswith("robot (") and "?" in line for line in long_lines)


def test_a_piped_tree_is_neither_wrapped_nor_cropped_at_80_columns():
    out = micobot("tasks", "show", "pour_package", env={"COLUMNS": ""})
    assert out.returncode == 0, out.stderr
    line = next(x for x in out.stdout.splitlines() if "2. pickplace(package" in x)
    assert len(line) > 80
    assert line.endswith("(human 3 s; robot p=0.9)")


@given(
    st.text(st.characters(blacklist_categories=("Cc", "Cs")), min_size=1, max_size=80),
    st.from_regex(r"--[a-z]{1,10}(-[a-z]{1,6})?", fullmatch=True),
)
def test_any_bad_parameter_becomes_one_line_naming_its_flag(message: str, flag: str):
    from typer._click.exceptions import BadParameter

    line = error_message(BadParameter(message, param_hint=flag))
    assert line.startswith(f"error: {flag}: ")
    assert "\n" not in line or "\n" in message
    assert not line.endswith(".")
