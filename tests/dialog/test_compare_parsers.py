"""scripts/compare_parsers.py: two versions of the parser, line by line, counts only."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "compare_parsers.py"


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": "400"}  # the error box must not wrap a long path
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300, env=env
    )


def test_a_version_against_itself_gains_and_loses_nothing_and_prints_no_line():
    done = _run("--against", str(ROOT / "src"), "--corpus", "corpus.yaml")
    assert done.returncode == 0, done.stderr
    assert "204 test lines of 1 corpora" in done.stdout
    assert "(0 gained, 0 lost, p —)" in done.stdout
    assert "(0 avoided, 0 new, p —)" in done.stdout
    assert '"' not in done.stdout  # counts only: no corpus line is quoted


def test_a_checkout_without_the_package_is_a_clear_error():
    done = _run("--against", str(ROOT / "docs"), "--corpus", "corpus.yaml")
    assert done.returncode == 2
    assert "holds no micobot package" in done.stderr


def test_a_pattern_that_names_no_corpus_is_a_clear_error():
    done = _run("--against", str(ROOT / "src"), "--corpus", "nothing-*.yaml")
    assert done.returncode == 2
    assert "no corpus" in done.stderr
