"""The one YAML loader: the same data as PyYAML's pure-Python safe loader, faster."""

from __future__ import annotations

from importlib import resources
from importlib.resources.abc import Traversable

import pytest
import yaml

from micobot.yamldata import LOADER, load_yaml, package_yaml


def _shipped(folder: Traversable) -> list[Traversable]:
    found = []
    for entry in folder.iterdir():
        if entry.is_dir():
            found += _shipped(entry)
        elif entry.name.endswith((".yaml", ".yml")):
            found.append(entry)
    return found


ROOT = resources.files("micobot")
SHIPPED = sorted(_shipped(ROOT), key=str)


def _name(path: Traversable) -> str:
    """The file's path below the package (whatever folder the checkout is in)."""
    return str(path)[len(str(ROOT)) + 1 :]


def test_the_loader_is_libyamls_where_pyyaml_has_it():
    # otherwise the comparisons below compare the pure-Python loader with itself
    if not yaml.__with_libyaml__:
        pytest.skip("this PyYAML was built without libyaml")
    assert LOADER is yaml.CSafeLoader


def test_every_shipped_yaml_file_is_found():
    names = {_name(path) for path in SHIPPED}
    assert {"people/phrases.yaml", "program/offline.yaml", "dialog/templates/robot.yaml"} <= names
    assert {"llm/prompts/understand.yaml", "people/profiles/calibrated.yaml"} <= names
    assert len(SHIPPED) >= 20


@pytest.mark.parametrize("path", SHIPPED, ids=_name)
def test_every_shipped_file_loads_to_the_same_data_as_safe_load(path: Traversable):
    text = path.read_text(encoding="utf-8")
    expected = yaml.load(text, Loader=yaml.SafeLoader)
    got = load_yaml(text)
    assert got == expected
    assert repr(got) == repr(expected)  # the same types and order too: 1 is not 1.0 or True


def test_package_yaml_reads_a_file_below_a_package():
    text = (resources.files("micobot.dialog") / "templates" / "robot.yaml").read_text("utf-8")
    assert package_yaml("micobot.dialog", "templates", "robot.yaml") == yaml.safe_load(text)


@pytest.mark.parametrize(
    "text", ["a: [unclosed\n", "key: value\n  bad indent: 1\n", "- a\nb: c\n", "{a: 1, a"]
)
def test_text_that_is_not_yaml_raises_a_yaml_error_with_its_place(text: str):
    # profiles and LLM configs are people's files: their errors name a line (libyaml's may
    # be the next line where the text ends early, so only the mark is compared)
    with pytest.raises(yaml.MarkedYAMLError):
        yaml.load(text, Loader=yaml.SafeLoader)
    with pytest.raises(yaml.MarkedYAMLError) as ours:
        load_yaml(text)
    mark = ours.value.problem_mark
    assert mark is not None
    assert 0 <= mark.line <= text.count("\n") + 1  # libyaml: past the last line at its end
    assert f"line {mark.line + 1}" in str(ours.value)


def test_a_document_of_tricky_scalars_loads_as_safe_load_has_it():
    text = (
        "yes_: yes\nno_: No\non_: on\nnull_: ~\noctal: 0o17\nold_octal: 017\nhex: 0x1F\n"
        "sexagesimal: 1:30\nfloat: 1e3\ninf: .inf\ndate: 2026-12-25\n"
        "stamp: 2026-12-25 01:02:03\nbinary: !!binary aGk=\nquoted: '01'\n"
        "multi: |\n  two\n  lines\nfolded: >\n  one\n  line\nanchor: &x [1, 2]\nalias: *x\n"
        'merge:\n  <<: {a: 1}\n  b: 2\nunicode: "caf\\u00e9 \\U0001F600"\n'
    )
    expected = yaml.load(text, Loader=yaml.SafeLoader)
    assert repr(load_yaml(text)) == repr(expected)
