"""What a process makes once and reuses in every episode: bounded caches keyed by content.

Bench workers, the web server and ``micobot chat`` play many episodes of the same few
tasks. What depends only on a task's content (the planner's Q tables of a state, the
parser's compiled patterns, the names the robot's words may use, a model read from disk)
is made once per process and handed to every episode that asks for it (issue 19). Three
rules keep an episode from seeing another's:

- A key is content: a task's SHA-256 (:func:`task_key`), a file's resolved path with its
  size and modification time, a Q-function's ``cache_key`` (everything its values depend
  on, the robot's experience in this episode included). Never ``id()``, which Python hands
  out again once an object is gone.
- A value is immutable (read-only arrays, tuples, frozen dataclasses, a parser that keeps
  nothing between calls) or handed out as a copy.
- The size is bounded: past ``size`` entries, the least recently used goes.

STYLE.md asks for no module-level singletons: these are caches of pure functions of their
keys, not configuration, and a process that never plays two episodes never fills them.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Generic, TypeVar

if TYPE_CHECKING:
    from micobot.task import Task
    from micobot.world import World

V = TypeVar("V")
_MISSING = object()


class BoundedCache(Generic[V]):
    """A least-recently-used map of at most ``size`` entries, safe across threads (the web
    server's sessions run in a thread pool).

    Args:
        size: The most entries kept.
    """

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"a cache holds at least one entry, got size {size}")
        self.size = size
        self._entries: OrderedDict[Hashable, V] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def __reduce__(self) -> tuple[type[BoundedCache[V]], tuple[int]]:
        """A pickled (or deep-copied) cache is an empty one of the same size: what it held
        can be made again, and its lock cannot travel."""
        return type(self), (self.size,)

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, key: Hashable, make: Callable[[], V]) -> V:
        """The value of ``key``, made by ``make()`` the first time (and again after it was
        dropped). ``make`` runs outside the lock: two threads may both make a value, and
        the first one stored is the one kept and returned to both."""
        with self._lock:
            found = self._entries.get(key, _MISSING)  # one lookup fewer than `in` and `[]`:
            if found is not _MISSING:  # a key of a state hashes its every object again
                self._entries.move_to_end(key)
                self.hits += 1
                return found  # type: ignore[return-value]
            self.misses += 1
        value = make()
        with self._lock:
            if key in self._entries:
                return self._entries[key]
            self._entries[key] = value
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)
        return value

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0


def task_key(task: Task) -> str:
    """A task's content key: its SHA-256 (:func:`micobot.taskfile.task_sha256`), so that an
    edited task, even one that keeps its name, never meets the old one's values.

    Hashing a task takes 20 to 70 µs and an episode asks about seven times, so the key is
    kept per task object (a frozen model): the entry holds the object, so its ``id`` cannot
    be handed to another while the entry lives.
    """
    from micobot.taskfile import task_sha256

    return _held(_KEYS, task, task_sha256)


def world_sha256_of(task: Task) -> str:
    """:func:`micobot.taskfile.world_sha256` (what a trained model learned from), kept per
    task object as :func:`task_key` is: every episode's robot checks its model against it."""
    from micobot.taskfile import world_sha256

    return _held(_WORLD_KEYS, task, world_sha256)


def _held(cache: BoundedCache[tuple[Task, str]], task: Task, digest: Callable[[Task], str]) -> str:
    held = cache.get(id(task), lambda: (task, digest(task)))
    if held[0] is not task:  # cannot happen while the entry holds it; kept as a guard
        return digest(task)
    return held[1]


_KEYS: BoundedCache[tuple[Task, str]] = BoundedCache(256)
_WORLD_KEYS: BoundedCache[tuple[Task, str]] = BoundedCache(256)


def world_key(world: World) -> str | None:
    """The content key of a forward model, or ``None`` when it uses a skill library of its
    own (whose content is not hashed, so nothing made from it is shared)."""
    from micobot.skills import DEFAULT_SKILLS

    return task_key(world.task) if world.skills is DEFAULT_SKILLS else None
