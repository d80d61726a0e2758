"""Design files: validation with the field and line, and counterbalanced orders."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.errors import DesignFileError, TaskFileError
from micobot.study import assign, orders, parse_design, write_designs
from micobot.study.design import Design, load_design


def test_the_shipped_designs_are_valid(tmp_path: Path):
    written = write_designs(str(tmp_path))
    assert sorted(Path(p).name for p in written) == ["offline.yaml", "paper.yaml"]
    paper = load_design(tmp_path / "paper.yaml").design
    assert [c.method for c in paper.conditions] == ["micobot", "llm"]
    assert paper.tasks == ("pour_package", "assemble_car", "pack_gift_box")
    offline = load_design(tmp_path / "offline.yaml").design
    assert not any(c.needs_llm for c in offline.conditions)
    assert write_designs(str(tmp_path)) == []  # never overwrites


@pytest.mark.parametrize(
    ("text", "field", "line"),
    [
        (
            "name: x\ntasks: [pour_package]\nconditions:\n  - {name: a, method: nope}\n"
            "  - {name: b, method: micobot}\n",
            "conditions[0].method",
            4,
        ),
        (
            "name: x\ntasks: [pour_package]\nconditions:\n  - {name: a, method: micobot}\n",
            "conditions",
            3,
        ),
        (
            "name: x\ntasks: [pour_package]\nconditions:\n  - {name: a, method: micobot}\n"
            "  - {name: b, method: ask}\norder: zigzag\n",
            "order",
            6,
        ),
        (
            "name: x\ntasks: [pour_package]\nconditions:\n  - {name: a, method: micobot}\n"
            "  - {name: b, method: ask, engine: meta=llm}\n",
            "conditions[1].engine",
            5,
        ),
    ],
)
def test_a_bad_design_names_the_field_and_line(text: str, field: str, line: int):
    with pytest.raises(DesignFileError) as info:
        parse_design(text, "d.yaml")
    problem = info.value.problems[0]
    assert problem.field == field
    assert problem.line == line
    assert str(info.value).startswith(f"d.yaml:{line}:")


def test_an_unknown_task_and_a_preference_without_two_trials_are_refused():
    with pytest.raises(DesignFileError, match="unknown task 'pour_pakage'"):
        parse_design(
            "name: x\ntasks: [pour_pakage]\nconditions:\n  - {name: a, method: micobot}\n"
            "  - {name: b, method: ask}\n"
        )
    with pytest.raises(DesignFileError, match="exactly two trials"):
        parse_design(
            "name: x\ntasks: [pour_package]\nrepeats: 2\nconditions:\n"
            "  - {name: a, method: micobot}\n  - {name: b, method: ask}\n"
        )


def _design(n: int, scheme: str, ntasks: int) -> Design:
    conditions = "".join(f"  - {{name: c{i}, method: micobot}}\n" for i in range(n))
    tasks = ["pour_package", "assemble_car", "pack_gift_box"][:ntasks]
    preference = "" if n == 2 else "preference: null\n"
    return parse_design(
        f"name: x\ntasks: [{', '.join(tasks)}]\norder: {scheme}\n{preference}"
        f"conditions:\n{conditions}"
    ).design


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(2, 5),
    scheme=st.sampled_from(["latin_square", "balanced_random"]),
    ntasks=st.integers(1, 3),
    blocks=st.integers(1, 3),
)
def test_every_task_meets_every_order_equally_often(n: int, scheme: str, ntasks: int, blocks: int):
    design = _design(n, scheme, ntasks)
    rows = orders(design)
    count = ntasks * len(rows) * blocks
    seen = Counter((a.task, a.conditions) for a in (assign(design, i) for i in range(count)))
    assert set(seen.values()) == {blocks}
    assert len(seen) == ntasks * len(rows)
    # each condition is at each position equally often (the square's columns)
    for position in range(n):
        at = Counter(row[position] for row in rows)
        assert len(set(at.values())) == 1
        assert len(at) == n


def test_a_williams_square_balances_which_condition_follows_which():
    design = _design(4, "latin_square", 1)
    pairs = Counter((row[i], row[i + 1]) for row in orders(design) for i in range(3))
    assert len(pairs) == 12
    assert set(pairs.values()) == {1}


def test_a_task_path_is_not_a_task():
    with pytest.raises(
        DesignFileError, match=r"<string>:2: tasks: .*unknown task '/etc/passwd'.*docs/study.md"
    ):
        parse_design(
            "name: x\ntasks: [/etc/passwd]\nconditions:\n  - {name: a, method: micobot}\n"
            "  - {name: b, method: ask}\n"
        )


_GOOD = (
    "name: x\ntasks: [pour_package]\nconditions:\n  - {name: a, method: micobot}\n"
    "  - {name: b, method: ask}\n"
)


@settings(max_examples=150, deadline=None)
@given(
    st.text(max_size=200)
    | st.builds(lambda i, t: _GOOD[:i] + t, st.integers(0, 120), st.text(max_size=30))
)
def test_any_text_is_a_design_or_a_design_error(text: str):
    try:
        loaded = parse_design(text, "fuzz.yaml")
    except TaskFileError as exc:  # DesignFileError, or the YAML reader's; anything else fails
        problems, message = exc.problems, str(exc)
    else:
        assert len(loaded.design.conditions) >= 2
        return
    assert problems
    assert message.startswith("fuzz.yaml")
