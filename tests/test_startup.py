"""Start-up: what a command that neither renders nor trains imports, and what it still can."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def _python(code: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_an_episode_path_imports_no_gymnasium_minigrid_or_drawing():
    heavy = _python(
        """
        import sys
        import micobot.cli.episodes, micobot.methods, micobot.bench.sweep
        from micobot.sim import Collaboration, HumanProfile, layout_task, run_episode
        from micobot.taskfile import load_task
        layout_task(load_task("pour_package"))
        print(sorted(m for m in ("gymnasium", "minigrid", "networkx", "pygame", "PIL.Image",
                                 "micobot.sim.render", "micobot.sim.env") if m in sys.modules))
        """
    )
    assert heavy == "[]"


def test_the_environments_are_registered_whichever_is_imported_first():
    made = _python(
        """
        import gymnasium as gym
        import micobot.sim
        print(type(gym.make("micobot/PourPackage-v1").unwrapped).__name__,
              "micobot/PourPackageAllocator-v0" in gym.registry)
        """
    )
    assert made == "CollabEnv True"
    made = _python(
        """
        import micobot.sim
        import gymnasium as gym
        print(type(gym.make("micobot.sim.env:micobot/AssembleCar-v1").unwrapped).__name__)
        """
    )
    assert made == "CollabEnv"


def test_inflect_is_imported_without_typeguard_and_typeguard_is_left_as_it_was():
    assert (
        _python(
            """
        import sys
        from micobot.dialog.grammar import _inflect_plural
        print(_inflect_plural("toy blocks"), _inflect_plural("bowl"), "typeguard" in sys.modules)
        """
        )
        == "True False False"
    )
    assert (
        _python(
            """
        import sys, typeguard
        from micobot.dialog.grammar import _inflect_plural
        print(_inflect_plural("scissors"), sys.modules["typeguard"] is typeguard)
        """
        )
        == "True True"
    )


def test_the_command_line_is_imported_frozen_and_the_collector_is_on_after():
    # what the import made is never walked by a collection again, and once the command is
    # done, nothing is left for the shutdown's collection to walk; the collector stays on
    out = _python(
        """
        import gc, sys
        from micobot.__main__ import main
        frozen = gc.get_freeze_count()
        sys.argv = ["micobot", "--version"]
        try:
            main()
        except SystemExit:
            pass
        print(gc.isenabled(), gc.get_freeze_count() - frozen > 20_000, len(gc.get_objects()))
        """
    )
    assert out.splitlines()[-1] == "True True 0"
