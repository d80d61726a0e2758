"""The symbolic world state (an immutable value) and the forward model over it.

The state holds what rests where, the boolean states of entities (``open``, ``folded``)
and the site each agent stands at. The forward model applies a primitive to a state and
returns the next state; objects change the same way whichever agent performs the
primitive, only the performer's position differs (paper, Appendix C).

Sites are the places agents stand and travel between: every furniture, plus a start
point for an agent that starts away from furniture (``robot_start``, ``human_start``).
Distances are straight lines between site positions, as in the paper's Q_H.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from micobot.agent import Agent
from micobot.errors import PreconditionError
from micobot.skills import DEFAULT_SKILLS, Move, SetFlag, Skill, SkillLibrary
from micobot.task import Furniture, Point, Primitive, Step, Task, TaskObject
from micobot.taskcache import BoundedCache, task_key


@dataclass(frozen=True)
class WorldState:
    """The symbolic state ``s``.

    Attributes:
        locations: For each object, the furniture or object it rests on or in.
        flags: The ``(entity, state)`` pairs that are true.
        robot: The site the robot stands at.
        human: The site the human stands at.
    """

    locations: Mapping[str, str]
    flags: frozenset[tuple[str, str]]
    robot: str
    human: str
    _key: tuple[object, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # A private copy, never mutated; hash and compare through a canonical key.
        locations = dict(self.locations)
        key = (tuple(sorted(locations.items())), self.flags, self.robot, self.human)
        object.__setattr__(self, "locations", locations)
        object.__setattr__(self, "_key", key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, WorldState) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    @property
    def objects(self) -> tuple[tuple[tuple[str, str], ...], frozenset[tuple[str, str]]]:
        """The objects' state, canonically: the sorted locations and the flags (the agents
        left out: what the planner's Q tables are kept by)."""
        return self._key[0], self._key[1]  # type: ignore[return-value]

    def at(self, agent: Agent) -> str:
        """The site where ``agent`` stands."""
        return self.robot if agent is Agent.ROBOT else self.human

    def with_agent(self, agent: Agent, site: str) -> WorldState:
        """The same state with ``agent`` standing at ``site``."""
        if agent is Agent.ROBOT:
            return WorldState(self.locations, self.flags, site, self.human)
        return WorldState(self.locations, self.flags, self.robot, site)

    def flag(self, entity: str, name: str) -> bool:
        return (entity, name) in self.flags


class _View:
    """A :class:`micobot.skills.StateView` of one state in one world."""

    def __init__(self, world: World, state: WorldState) -> None:
        self._world, self._state = world, state

    def site(self, entity: str) -> str:
        return self._world.site_of(self._state, entity)

    def location(self, obj: str) -> str:
        return self._state.locations[obj]

    def flag(self, entity: str, name: str) -> bool:
        return self._state.flag(entity, name)

    def declares(self, entity: str, name: str) -> bool:
        return name in self._world.declared_states.get(entity, ())

    def rests_on(self, upper: str, lower: str) -> bool:
        locations, seen = self._state.locations, set()
        while upper in locations and upper not in seen:
            seen.add(upper)
            upper = locations[upper]
            if upper == lower:
                return True
        return False


class World:
    """The forward model of one task: pure functions of (state, primitive).

    Args:
        task: The task (already validated; see :func:`micobot.taskfile.load_task`).
        skills: The skill library the task's primitives refer to.
    """

    def __init__(self, task: Task, skills: SkillLibrary = DEFAULT_SKILLS) -> None:
        self.task = task
        self.skills = skills
        coords: dict[str, Point] = {f.name: f.position for f in task.furniture}
        self._starts: dict[Agent, str] = {}
        for agent, spec in ((Agent.ROBOT, task.robot), (Agent.HUMAN, task.human)):
            if isinstance(spec.start, str):
                self._starts[agent] = spec.start
            else:
                site = f"{'robot' if agent is Agent.ROBOT else 'human'}_start"
                coords[site] = spec.start
                self._starts[agent] = site
        self.sites: tuple[str, ...] = tuple(coords)
        self.coordinates: Mapping[str, Point] = coords
        self._site_index = {s: i for i, s in enumerate(self.sites)}
        xy = np.array([coords[s] for s in self.sites], dtype=float)
        self._distances = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=-1))
        self._distance_rows: list[list[float]] = self._distances.tolist()
        self._bindings: dict[Primitive, tuple[Skill, dict[str, str]]] = {}
        self.furniture = frozenset(f.name for f in task.furniture)
        self.objects = frozenset(o.name for o in task.objects)
        entities: list[Furniture | TaskObject] = [*task.furniture, *task.objects]
        self.declared_states: Mapping[str, frozenset[str]] = {
            e.name: frozenset(e.states) for e in entities
        }
        self._initial_flags = frozenset(
            (e.name, name) for e in entities for name, value in e.states.items() if value
        )

    # -- states -------------------------------------------------------------------------

    def initial_state(self) -> WorldState:
        """The state the task file describes."""
        return WorldState(
            {o.name: o.on for o in self.task.objects},
            self._initial_flags,
            self._starts[Agent.ROBOT],
            self._starts[Agent.HUMAN],
        )

    def site_of(self, state: WorldState, entity: str) -> str:
        """The furniture ``entity`` stands on (itself for furniture and start sites)."""
        seen = 0
        while entity in state.locations:
            entity = state.locations[entity]
            seen += 1
            if seen > len(state.locations):
                raise AssertionError(f"objects rest on each other in a cycle at {entity}")
        return entity

    # -- primitives ---------------------------------------------------------------------

    def skill(self, primitive: Primitive) -> Skill:
        return self.skills[primitive.skill]

    def _bound(self, primitive: Primitive) -> tuple[Skill, dict[str, str]]:
        # Primitives are immutable; binding each once keeps the planner's inner loop lean.
        found = self._bindings.get(primitive)
        if found is None:
            skill = self.skills[primitive.skill]
            found = self._bindings[primitive] = (skill, skill.bind(primitive.args))
        return found

    def unmet(self, state: WorldState, primitive: Primitive) -> list[str]:
        """The preconditions of ``primitive`` that ``state`` does not satisfy, in words."""
        skill, args = self._bound(primitive)
        view = _View(self, state)
        return [msg for c in skill.requires if (msg := c.unmet(args, view)) is not None]

    def apply(
        self,
        state: WorldState,
        primitive: Primitive,
        agent: Agent | None = None,
        *,
        step: Step | None = None,
    ) -> WorldState:
        """The state after ``primitive`` succeeds; ``agent``, if given, ends at its route's end.

        Raises:
            PreconditionError: naming the step and each unmet condition.
        """
        unmet = self.unmet(state, primitive)
        if unmet:
            raise PreconditionError(str(primitive), unmet, step.number if step else None)
        skill, args = self._bound(primitive)
        locations = dict(state.locations)
        flags = set(state.flags)
        for effect in skill.effects:
            if isinstance(effect, Move):
                locations[args[effect.obj]] = args[effect.dest]
            elif isinstance(effect, SetFlag):
                item = (args[effect.param], effect.flag.format(**args))
                if effect.value:
                    flags.add(item)
                else:
                    flags.discard(item)
        new = WorldState(locations, frozenset(flags), state.robot, state.human)
        if agent is not None:
            new = new.with_agent(agent, self.end_site(state, primitive))
        return new

    def achieved(self, state: WorldState, primitive: Primitive) -> bool:
        """Whether every effect of ``primitive`` holds in ``state`` (the step's goal)."""
        skill, args = self._bound(primitive)
        for effect in skill.effects:
            if isinstance(effect, Move):
                if state.locations.get(args[effect.obj]) != args[effect.dest]:
                    return False
            elif state.flag(args[effect.param], effect.flag.format(**args)) != effect.value:
                return False
        return True

    def rollout(self, state: WorldState, steps: Iterable[Step]) -> list[WorldState]:
        """The state before each of ``steps``, applied in order (agents do not move).

        Raises:
            PreconditionError: when a step cannot be applied where it stands in the plan.
        """
        before = []
        for step in steps:
            before.append(state)
            state = self.apply(state, step.primitive, step=step)
        return before

    # -- geometry -----------------------------------------------------------------------

    def route(self, state: WorldState, primitive: Primitive) -> tuple[str, ...]:
        """The sites an agent visits to perform ``primitive`` in ``state``, in order."""
        skill, args = self._bound(primitive)
        return tuple(self.site_of(state, args[p]) for p in skill.route)

    def end_site(self, state: WorldState, primitive: Primitive) -> str:
        """Where the performer stands after ``primitive``."""
        return self.route(state, primitive)[-1]

    def distance(self, a: str, b: str) -> float:
        """Straight-line metres between two sites."""
        return float(self._distances[self._site_index[a], self._site_index[b]])

    def travel(self, state: WorldState, primitive: Primitive, sites: Sequence[str]) -> np.ndarray:
        """Metres walked to perform ``primitive`` from each of ``sites``."""
        route = [self._site_index[s] for s in self.route(state, primitive)]
        rows = self._distance_rows
        along = sum(rows[a][b] for a, b in itertools.pairwise(route))
        first = rows[route[0]]
        return np.array([first[self._site_index[s]] + along for s in sites])

    def start(self, agent: Agent) -> str:
        """The site ``agent`` starts at."""
        return self._starts[agent]


_SHARED: BoundedCache[World] = BoundedCache(64)


def shared_world(task: Task) -> World:
    """The forward model of ``task`` over the default skills, one per task content in a
    process (:func:`~micobot.taskcache.task_key`): every episode built three (the robot's,
    its Q_R's and the simulation's; issue 19). A :class:`World` changes after it is made
    only in its memo of bound primitives, each a pure function of its primitive, so
    sharing it changes no value; its ``task`` is the first of equal content asked for."""
    return _SHARED.get(task_key(task), lambda: World(task))
