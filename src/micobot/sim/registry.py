"""The Gymnasium ids of the built-in tasks' environments, and their registration.

Registering needs Gymnasium, and the environments need Minigrid's rendering: about 130 ms
of imports that an episode run from the command line, the web server or a sweep never uses
(issue 19). So :mod:`micobot.sim` registers the ids only when Gymnasium is already
imported (``import gymnasium`` before ``import micobot.sim``, as scripts do), and
:mod:`micobot.sim.env` and :mod:`micobot.sim.rlenv` register them when they are imported.
Gymnasium's own ``module:id`` form works in any order:
``gym.make("micobot.sim.env:micobot/PourPackage-v1")``.
"""

from __future__ import annotations

from micobot.taskfile import builtin_tasks


def env_id(task_name: str, kind: str = "", version: int = 0) -> str:
    """The registered id of a built-in task's environment: ``pack_gift_box`` becomes
    ``micobot/PackGiftBox-v0`` (``kind="Allocator"``: ``micobot/PackGiftBoxAllocator-v0``)."""
    camel = "".join(word.capitalize() for word in task_name.split("_"))
    return f"micobot/{camel}{kind}-v{version}"


ENV_IDS = {name: env_id(name, version=1) for name in builtin_tasks()}
"""The collaboration environment's id for every built-in task (version 1: the action
space gained ``confirm`` and ``answer``)."""
ALLOCATOR_ENV_IDS = {name: env_id(name, "Allocator") for name in builtin_tasks()}
"""The RL baseline's training environment's id for every built-in task."""


def register_envs() -> None:
    """Register a versioned environment id for every built-in task (idempotent)."""
    _register(ENV_IDS, "micobot.sim.env:CollabEnv")


def register_allocator_envs() -> None:
    """Register the RL baseline's environment id for every built-in task (idempotent)."""
    _register(ALLOCATOR_ENV_IDS, "micobot.sim.rlenv:AllocatorEnv")


def _register(ids: dict[str, str], entry_point: str) -> None:
    import gymnasium as gym

    for name, registered in ids.items():
        if registered not in gym.registry:
            gym.register(registered, entry_point=entry_point, kwargs={"task": name})
