"""The sandbox's worker loads only its own side: no numpy, pydantic or yaml, none of the parent."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def python(code: str) -> str:
    """What a fresh interpreter prints (its main module is ``-c``, which a worker never reruns)."""
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    return done.stdout


LOADED = """
import json, sys
import {module}
heavy = ("numpy", "pydantic", "yaml", "micobot.program.sandbox")
print(json.dumps(sorted(name for name in heavy if name in sys.modules)))
"""


@pytest.mark.parametrize(
    ("module", "loaded"),
    [
        ("micobot.program.worker", []),
        # The check can see them: a module that needs them loads them.
        ("micobot.taskfile", ["numpy", "pydantic", "yaml"]),
        ("micobot.program", []),
        ("micobot", []),
    ],
)
def test_the_worker_and_its_packages_load_no_numpy_pydantic_yaml_nor_the_parent(module, loaded):
    assert json.loads(python(LOADED.format(module=module))) == loaded


MAPPED = """
import json
from pathlib import Path
import micobot.taskfile  # the parent holds the heavy libraries; a spawned worker must not
from micobot.program import Sandbox

def libraries(pid):
    lines = Path(f"/proc/{pid}/maps").read_text().splitlines()
    parts = {part for line in lines if "/" in line for part in Path(line.split()[-1]).parts}
    return sorted(parts & {"numpy", "pydantic_core", "yaml"})

with Sandbox() as box:
    calls = box.run("assign(len(steps), 'robot')", {"steps": [1, 2]}, ["assign"])
    worker = libraries(box.worker_pid)
print(json.dumps({"calls": repr(calls), "parent": libraries("self"), "worker": worker}))
"""


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
def test_a_running_worker_maps_none_of_the_libraries_its_parent_holds():
    seen = json.loads(python(MAPPED))
    assert seen["calls"] == "[Call(name='assign', args=(2, 'robot'))]"
    assert {"numpy", "pydantic_core"} <= set(seen["parent"])
    assert seen["worker"] == []


CONSOLE_SCRIPT = """{first_line}
if __name__ == "__main__":
    import json
    from pathlib import Path
    from micobot.program import Sandbox

    with Sandbox() as box:
        box.run("assign(1, 'robot')", {{}}, ["assign"])
        lines = Path(f"/proc/{{box.worker_pid}}/maps").read_text().splitlines()
    parts = {{p for line in lines if "/" in line for p in Path(line.split()[-1]).parts}}
    print(json.dumps(sorted(parts & {{"numpy", "pydantic_core", "typer", "rich"}})))
"""


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize(
    ("first_line", "heavy"),
    [
        # What pip writes for the entry point micobot.__main__:main.
        ("from micobot.__main__ import main", []),
        # The entry point before (micobot.cli:app): a spawned worker reran it, and held
        # the whole command line. The check sees that.
        ("from micobot.cli import app", ["numpy", "pydantic_core"]),
    ],
)
def test_a_worker_under_the_console_script_reruns_only_its_light_first_line(
    tmp_path: Path, first_line: str, heavy: list[str]
):
    script = tmp_path / "micobot_script.py"
    script.write_text(CONSOLE_SCRIPT.format(first_line=first_line), encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, check=True
    )
    assert set(heavy) <= set(json.loads(done.stdout))
    if not heavy:
        assert json.loads(done.stdout) == []


def test_the_console_script_is_the_light_entry_point():
    from importlib.metadata import entry_points

    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "micobot"]
    assert script.value == "micobot.__main__:main"
