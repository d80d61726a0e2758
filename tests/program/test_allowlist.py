"""The allow-list: what check_program accepts, what it rejects, and that it never crashes."""

from __future__ import annotations

import ast

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.program import ProgramRejected, check_program

API = ("assign", "ask")
INPUTS = ("steps", "budget")


def check(source: str) -> ast.Module:
    return check_program(source, API, inputs=INPUTS)


def test_a_typical_program_passes_and_its_tree_is_returned():
    tree = check(
        "picked = []\n"
        "for i, step in enumerate(steps):\n"
        "    if step['robot'] and step.get('cost', 0) < budget:\n"
        "        assign(i, 'robot')\n"
        "    elif i % 2 == 0:\n"
        "        picked.append(i)\n"
        "    else:\n"
        "        continue\n"
        "costs = {k: v for k, v in zip(range(3), [1, 2, 3]) if v > 1}\n"
        "total: int = sum(s['cost'] for s in steps)\n"
        "total += len(picked[1:]) if picked else 0\n"
        "first, rest = picked[0] if picked else None, picked[1:]\n"
        "ask(sorted(picked, reverse=True), f'{total!r:>5} seconds', -total, not rest)\n"
        "while total > 0:\n"
        "    total -= 1\n"
        "    if total < 3:\n"
        "        break\n"
        "pass\n"
    )
    assert isinstance(tree, ast.Module)
    assert len(tree.body) == 9


def test_the_empty_program_passes():
    assert check("").body == []


@pytest.mark.parametrize(
    ("source", "message"),
    [
        ("x = 1\nimport os", "line 2: imports are not allowed"),
        ("from os import system", "line 1: imports are not allowed"),
        ("def f():\n    pass", "function definitions are not allowed"),
        ("class A:\n    pass", "class definitions are not allowed"),
        ("f = lambda: 0", "lambda is not allowed"),
        ("try:\n    x = 1\nexcept Exception:\n    pass", "try statements are not allowed"),
        ("raise SystemExit", "raise is not allowed"),
        ("with steps:\n    pass", "with statements are not allowed"),
        ("global x", "global declarations are not allowed"),
        ("x = 1\ndel x", "del is not allowed"),
        ("assert steps", "assert is not allowed"),
        ("await steps", "async code is not allowed"),
        ("async def f():\n    pass", "function definitions are not allowed"),
        ("yield 1", "yield is not allowed"),
        ("return 1", "return is not allowed"),
        ("match steps:\n    case _:\n        pass", "match statements are not allowed"),
        ("assign(y := 1)", r"assignment expressions \(:=\) are not allowed"),
        ("a, *b = steps", r"starred expressions \(\*x\) are not allowed"),
        ("assign(*steps)", r"starred expressions"),
        ("assign(**budget)", r"\*\* arguments are not allowed"),
        ("x = {**budget}", r"\*\* in dict displays is not allowed"),
        ("x = 10 ** 10", r"the power operator \*\* is not allowed"),
        ("x = 1\nx **= 2", r"line 2: the power operator"),
        ("x = 1 << 40", "the left shift operator << is not allowed"),
        ("x = b'bytes'", "bytes constants are not allowed"),
        ("x = 1j", "complex constants are not allowed"),
        ("x = ...", "ellipsis constants are not allowed"),
        ("break", "break outside a loop"),
        ("x = steps.__class__", "attribute '__class__' is not allowed"),
        ("x = '{0}'.format(1)", "attribute 'format' is not allowed"),
        ("x = ', '.join(steps)", "attribute 'join' is not allowed"),
        ("steps.x = 1", "assigning to attributes is not allowed"),
        ("sorted.x = 1", "assigning to attributes is not allowed"),
        ("len = 5", "cannot assign to the builtin 'len'"),
        ("for len in steps:\n    pass", "cannot assign to the builtin 'len'"),
        ("x = [len for len in steps]", "cannot assign to the builtin 'len'"),
        ("assign = 1", "cannot assign to the API function 'assign'"),
        ("_x = 1", "names starting with '_' are not allowed"),
        ("x = __name__", "names starting with '_' are not allowed"),
        ("sorted(steps, _key=1)", "names starting with '_' are not allowed"),
        ("x = eval('1')", "name 'eval' is not defined"),
        ("assign(y)\ny = 1", "line 1: name 'y' is not defined"),
        ("x += 1", "name 'x' is not defined"),
        ("x = [i for i in steps]\nassign(i)", "line 2: name 'i' is not defined"),
        ("x = f'{budget:{budget}}'", "format specs with nested fields are not allowed"),
        ("x: _y = 1", "names starting with '_' are not allowed"),
    ],
)
def test_disallowed_constructs_are_rejected_with_line_and_construct(source, message):
    with pytest.raises(ProgramRejected, match=message):
        check(source)


def test_rejection_carries_the_line_and_the_reason():
    with pytest.raises(ProgramRejected) as info:
        check("x = 1\ny = 2\nimport os\n")
    assert info.value.line == 3
    assert info.value.reason == "imports are not allowed"
    assert str(info.value) == "line 3: imports are not allowed"


def test_the_source_length_is_bounded():
    check("x = 1\n" * 600)  # 3600 characters
    with pytest.raises(ProgramRejected, match="4200 characters long; the limit is 4000"):
        check("x = 1\n" * 700)
    with pytest.raises(ProgramRejected, match="limit is 10"):
        check_program("x = 1\n" * 2, API, max_chars=10)


def test_nesting_counts_blocks_and_expressions_but_not_flat_chains():
    three_loops = (
        "out = []\n"
        "for a in steps:\n"
        "    for b in steps:\n"
        "        if a:\n"
        "            out.append(assign(a['cost'] + b['cost'], [a, b]))\n"
    )
    check(three_loops)
    elifs = "x = budget\nif x == 0:\n    pass\n" + "".join(
        f"elif x == {i}:\n    assign({i})\n" for i in range(1, 30)
    )
    check(elifs)
    check("x = " + " + ".join(["budget"] * 60))
    check("x = " + " if budget else ".join(["1"] * 30))
    nested_loops = "".join("    " * i + f"for v{i} in steps:\n" for i in range(11)) + "    " * 11
    with pytest.raises(ProgramRejected, match="nested more than 10 levels deep"):
        check(nested_loops + "pass\n")
    with pytest.raises(ProgramRejected, match="nested more than 3 levels deep"):
        check_program("x = - - - - 1", API, max_depth=3)


def test_redundant_brackets_count_but_brackets_in_strings_and_comments_do_not():
    check("x = ((((((((((1))))))))))")  # 10
    check('x = \'(((((((((((((((((\'  # [[[[[[[[[[[[[[[[[[[[[\ny = """{{{{{{{{{{{{{{{"""')
    with pytest.raises(ProgramRejected, match="brackets nested more than 10 deep"):
        check("x = (((((((((((1)))))))))))")


@pytest.mark.parametrize(
    "source",
    [
        "(" * 200 + "1" + ")" * 200,
        "(" * 1999 + ")" * 1999,
        "[" * 1999 + "]" * 1999,
        "-" * 3999 + "1",
        "not " * 999 + "1",
        "x = 1\nx = x" + " + x" * 990,
        "steps" + ".copy" * 790,
        "steps" + "[0]" * 1300,
        "assign" + "()" * 1990,
        "x = 1 if 1 else " * 240 + "1",
    ],
    ids=lambda s: f"{s[:12]}...({len(s)} chars)",
)
def test_parser_and_nesting_bombs_are_rejected_without_crashing(source):
    with pytest.raises(ProgramRejected):
        check(source)


def test_bad_text_is_rejected():
    with pytest.raises(ProgramRejected, match="line 2: nul characters are not allowed"):
        check("x = 1\ny = 2\x00")
    surrogates = b'x = "\xff\xfe"'.decode("utf-8", "surrogateescape")
    with pytest.raises(ProgramRejected, match="not valid Unicode"):
        check(surrogates)
    with pytest.raises(ProgramRejected, match="must be text"):
        check(b"x = 1")  # type: ignore[arg-type]
    with pytest.raises(ProgramRejected, match="syntax error"):
        check("x = = 1")


def test_unicode_identifiers_are_judged_after_nfkc_normalisation():
    # Fullwidth low lines are not identifier characters at all.
    with pytest.raises(ProgramRejected, match="syntax error"):
        check("\uff3fimport\uff3f('os')")
    # Mathematical and fullwidth letters normalise to the builtins they imitate.
    with pytest.raises(ProgramRejected, match="name 'eval' is not defined"):
        check("\uff45val('1')")
    with pytest.raises(ProgramRejected, match="name 'eval' is not defined"):
        check("\u212fval('1')")
    with pytest.raises(ProgramRejected, match="attribute 'format' is not allowed"):
        check("x = '{}'.\uff46ormat(1)")
    # U+FE33 normalises to "_" inside a name: what ast reports is what is checked.
    with pytest.raises(ProgramRejected, match="'a__class__' is not allowed"):
        check("x = steps.a\ufe33\ufe33class\ufe33\ufe33")


def test_names_given_to_the_check_must_be_plain_identifiers():
    with pytest.raises(ValueError, match="not an identifier"):
        check_program("", ["os.system"])
    with pytest.raises(ValueError, match="starts with '_' or is an allowed builtin"):
        check_program("", ["len"])
    with pytest.raises(ValueError, match="starts with '_'"):
        check_program("", API, inputs=["_secret"])
    with pytest.raises(ValueError, match="both inputs and API functions"):
        check_program("", API, inputs=["assign"])
    with pytest.raises(TypeError, match="not one string"):
        check_program("", "assign")


PYTHONISH = st.lists(
    st.sampled_from(
        [
            *"()[]{}:;.,=+-*/%<>!~&|^@'\"#\\\n\t _xyaf019",
            *["for ", "in ", "if ", "else", "while ", "lambda", "import ", "def ", "assign"],
            *["__class__", ".format", "**", "<<", "\x00", "\udcff", "\uff3f", "f'", "{x:{y}}"],
        ]
    ),
    max_size=80,
).map("".join)


@settings(max_examples=100, deadline=None)
@given(st.one_of(st.text(max_size=300), PYTHONISH))
def test_arbitrary_text_is_accepted_or_rejected_never_anything_else(source):
    try:
        tree = check(source)
    except ProgramRejected:
        return  # the one error allowed
    assert isinstance(tree, ast.Module)
