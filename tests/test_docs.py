"""Docs that cannot drift: the examples in README.md and docs/*.md are run and compared.

An example is a ``console`` block right after the line ``<!-- example -->``. Each line
that starts with ``$ `` is a command, run with bash in a fresh folder (``micobot`` and
``python`` are this interpreter's, ``COLUMNS=100``); the lines under it, up to the next
command, are what it must print (stdout and stderr together, each line's trailing spaces
ignored). A line ``...`` stands for any number of lines, and ``[...]`` within a line for
any text on it (a figure a refit of a model moves, such as a confidence). Change a
command's output, or the docs' copy of it, and the test fails until the two agree again.
"""

from __future__ import annotations

import os
import re
import stat
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MARK = "<!-- example -->"
BLOCK = re.compile(re.escape(MARK) + r"\n```console\n(.*?)```", re.DOTALL)


@dataclass(frozen=True)
class Example:
    """One command of a docs example and the output the docs show for it."""

    doc: str
    line: int
    command: str
    expected: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.doc}:{self.line}: $ {self.command}"


def examples_in(text: str, doc: str) -> list[Example]:
    """The commands of every marked block of ``text``, in order."""
    out = []
    for block in BLOCK.finditer(text):
        first_line = text.count("\n", 0, block.start(1)) + 1
        command: str | None = None
        expected: list[str] = []
        start = first_line
        for i, line in enumerate(block.group(1).splitlines()):
            if line.startswith("$ "):
                if command is not None:
                    out.append(Example(doc, start, command, tuple(expected)))
                command, expected, start = line[2:], [], first_line + i
            elif command is not None:
                expected.append(line)
        if command is not None:
            out.append(Example(doc, start, command, tuple(expected)))
    return out


def all_examples() -> list[Example]:
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    found = []
    for path in docs:
        found += examples_in(path.read_text(encoding="utf-8"), str(path.relative_to(ROOT)))
    return found


def matches(expected: tuple[str, ...], actual: list[str]) -> bool:
    """Whether ``actual`` is ``expected`` line for line, ``...`` matching any lines."""
    want = [line.rstrip() for line in expected]
    got = [line.rstrip() for line in actual]
    while want and not want[-1]:
        want.pop()
    while got and not got[-1]:
        got.pop()

    def match(i: int, j: int) -> bool:
        if i == len(want):
            return j == len(got)
        if want[i] == "...":
            return any(match(i + 1, k) for k in range(j, len(got) + 1))
        return j < len(got) and same_line(want[i], got[j]) and match(i + 1, j + 1)

    return match(0, 0)


def same_line(want: str, got: str) -> bool:
    """Whether ``got`` is the line ``want`` shows, ``[...]`` in it matching any text."""
    if ELIDED not in want:
        return want == got
    pattern = ".*".join(re.escape(piece) for piece in want.split(ELIDED))
    return re.fullmatch(pattern, got) is not None


ELIDED = "[...]"


def run(example: Example, folder: Path) -> list[str]:
    bin_dir = folder / ".bin"
    bin_dir.mkdir(exist_ok=True)
    for name, target in (("micobot", f'"{sys.executable}" -m micobot'), ("python", sys.executable)):
        script = bin_dir / name
        script.write_text(f'#!/bin/sh\nexec {target} "$@"\n', encoding="utf-8")
        script.chmod(script.stat().st_mode | stat.S_IXUSR)
    # This repository's code, whatever is installed (and PYTHONPATH=src means nothing here).
    paths = [str(ROOT / "src"), *os.environ.get("PYTHONPATH", "").split(os.pathsep)]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(str(Path(p).resolve()) for p in paths if p),
        "PATH": f"{bin_dir}:{os.environ.get('PATH', '/usr/bin:/bin')}",
        "COLUMNS": "100",
        "NO_COLOR": "1",
        "TERM": "dumb",
    }
    done = subprocess.run(
        ["bash", "-c", example.command],
        cwd=folder,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=120,
        check=False,
    )
    return done.stdout.splitlines()


EXAMPLES = all_examples()


@pytest.mark.parametrize("example", EXAMPLES, ids=[str(e) for e in EXAMPLES])
def test_a_docs_example_prints_what_the_docs_show(example: Example, tmp_path: Path):
    actual = run(example, tmp_path)
    assert matches(example.expected, actual), (
        f"{example} prints, in full:\n"
        + "\n".join(actual)
        + "\n\nbut the docs show:\n"
        + "\n".join(example.expected)
    )


def test_the_docs_have_examples_across_the_readme_and_docs():
    docs = {e.doc for e in EXAMPLES}
    assert "README.md" in docs
    assert {"docs/chat.md", "docs/simulation.md"} <= docs
    assert len(EXAMPLES) >= 6


def test_a_changed_output_line_in_the_docs_fails_the_comparison(tmp_path: Path):
    """The check can fail: the docs' own chat example, with one shown line changed."""
    example = next(e for e in EXAMPLES if e.doc == "docs/chat.md")
    actual = run(example, tmp_path)
    assert matches(example.expected, actual)
    lines = list(example.expected)
    changed = next(i for i, line in enumerate(lines) if line.startswith("success"))
    lines[changed] = lines[changed].replace("8 turns", "4 turns")
    assert lines != list(example.expected)
    assert not matches(tuple(lines), actual)
    assert not matches((*example.expected, "one more line"), actual)
    assert not matches(example.expected[1:], actual)


def test_the_example_reader_and_the_wildcard():
    text = f"intro\n{MARK}\n```console\n$ echo a\na\n$ echo b; echo c\nb\n...\n```\n"
    found = examples_in(text, "x.md")
    assert [(e.command, e.expected, e.line) for e in found] == [
        ("echo a", ("a",), 4),
        ("echo b; echo c", ("b", "..."), 6),
    ]
    assert examples_in("```console\n$ echo unmarked\n```\n", "y.md") == []
    assert matches(("a", "...", "d"), ["a", "b", "c", "d"])
    assert matches(("a", "..."), ["a"])
    assert not matches(("a", "...", "d"), ["a", "b"])
    assert matches(('{"confidence":[...]}',), ['{"confidence":0.964}'])
    assert not matches(('{"confidence":[...]}',), ['{"sentiment":0.964}'])
    assert not matches(("[...] turns",), ["8 turns, 3 steps"])  # the rest must match too
