"""``scripts/corpus_scores.py``: the figures docs/dialog.md quotes, for any corpus."""

from __future__ import annotations

import pytest
import typer
from typer.testing import CliRunner

from micobot.dialog.scoring import corpus_lines
from tests.dialog import fitting

SCORES = fitting.script("corpus_scores")


def _run(*args: str) -> str:
    app = typer.Typer()
    app.command()(SCORES.main)
    result = CliRunner().invoke(app, list(args), terminal_width=200)
    assert result.exit_code == 0, result.output
    return result.output


def test_a_corpus_scored_whole_counts_every_line_once():
    """An unmerged corpus, measured on arrival: all its lines, whatever their split."""
    path = SCORES.ROOT / "tests" / "dialog" / "unmerged" / "corpus-aq.yaml"
    out = _run("--whole", "--corpus", "unmerged/corpus-aq.yaml")
    row = next(line for line in out.splitlines() if "corpus-aq" in line)
    assert "whole" in row
    assert f" {len(corpus_lines(path))} " in row
    assert "dev" not in out


def test_a_pattern_that_matches_no_corpus_is_an_error():
    with pytest.raises(typer.BadParameter, match="no corpus"):
        SCORES.main(split=None, rules=False, verify=True, corpus=["nothing-*.yaml"], whole=True)
