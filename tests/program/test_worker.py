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
