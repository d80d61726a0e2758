"""The skill library: each skill's parameters, symbolic preconditions, effects and route.

A skill is declared as data, in the manner of a STRIPS operator: the conditions it
requires, the effects it has, and the places an agent visits while performing it (its
*route*, used for travel time). Nothing here depends on who performs the skill: the robot
and the human change the world in the same way (the paper's forward model, Appendix C).

The forward model in :mod:`micobot.world` interprets these declarations; this module only
describes them. To add a skill, build a :class:`Skill` and pass
``DEFAULT_SKILLS.with_skill(skill)`` wherever a skill library is accepted.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol


class ParamKind(StrEnum):
    """What a skill parameter may name."""

    OBJECT = "object"
    """A movable task object (``bowl``)."""
    PLACE = "place"
    """Something to put things on or in: a furniture or an object (``coffee_table``, ``box``)."""
    ENTITY = "entity"
    """Any furniture or object (``oven``, ``box_flap``)."""


@dataclass(frozen=True)
class Param:
    name: str
    kind: ParamKind


class StateView(Protocol):
    """What conditions may ask of a symbolic state (implemented by the forward model)."""

    def site(self, entity: str) -> str:
        """The furniture that ``entity`` stands on, directly or through other objects."""
        ...

    def location(self, obj: str) -> str:
        """What ``obj`` rests on or in."""
        ...

    def flag(self, entity: str, name: str) -> bool:
        """The value of a boolean state (``open``); undeclared states are false."""
        ...

    def declares(self, entity: str, name: str) -> bool:
        """Whether the task file declares the boolean state ``name`` for ``entity``."""
        ...

    def rests_on(self, upper: str, lower: str) -> bool:
        """Whether ``upper`` rests on ``lower``, directly or through other objects."""
        ...


def _words(name: str) -> str:
    return name.replace("_", " ")


@dataclass(frozen=True)
class Colocated:
    """Two entities are at the same furniture (a tool must be where it is used)."""

    a: str
    b: str

    def unmet(self, args: Mapping[str, str], view: StateView) -> str | None:
        a, b = args[self.a], args[self.b]
        if view.site(a) == view.site(b):
            return None
        return (
            f"{_words(a)} must be at the same place as {_words(b)} "
            f"({_words(a)} is at {_words(view.site(a))}, {_words(b)} at {_words(view.site(b))})"
        )


@dataclass(frozen=True)
class Distinct:
    """Two parameters name different entities."""

    a: str
    b: str

    def unmet(self, args: Mapping[str, str], view: StateView) -> str | None:
        if args[self.a] != args[self.b]:
            return None
        return f"{self.a} and {self.b} must differ (both are {_words(args[self.a])})"


@dataclass(frozen=True)
class NotBeneath:
    """Placing ``obj`` on ``place`` must not make it rest on itself (``place`` on ``obj``)."""

    obj: str
    place: str

    def unmet(self, args: Mapping[str, str], view: StateView) -> str | None:
        obj, place = args[self.obj], args[self.place]
        if not view.rests_on(place, obj):
            return None
        return f"{_words(place)} rests on {_words(obj)}, so {_words(obj)} cannot go onto it"


@dataclass(frozen=True)
class FlagIs:
    """A boolean state has a value; ``declared`` demands the task file declare the state.

    ``flag`` may contain ``{param}`` placeholders, filled from the arguments.
    """

    param: str
    flag: str
    value: bool
    declared: bool = False

    def unmet(self, args: Mapping[str, str], view: StateView) -> str | None:
        entity, flag = args[self.param], self.flag.format(**args)
        if self.declared and not view.declares(entity, flag):
            return (
                f"{_words(entity)} has no state '{flag}' (declare `states: {{{flag}: "
                f"{str(self.value).lower()}}}` on it in the task file)"
            )
        if view.flag(entity, flag) == self.value:
            return None
        return f"{_words(entity)} must {'' if self.value else 'not '}be {_words(flag)}"


Condition = Colocated | Distinct | NotBeneath | FlagIs


@dataclass(frozen=True)
class Move:
    """``obj`` ends up on or in ``dest``."""

    obj: str
    dest: str


@dataclass(frozen=True)
class SetFlag:
    """A boolean state of ``param`` becomes ``value`` (``flag`` may use ``{param}``)."""

    param: str
    flag: str
    value: bool = True


Effect = Move | SetFlag


@dataclass(frozen=True)
class Skill:
    """A parameterised physical primitive.

    Attributes:
        name: The skill's name as written in task files (``pickplace``).
        params: The parameters, in the order they are written.
        requires: Conditions checked before the skill is applied.
        effects: What changes when it is applied.
        route: Parameters whose places the agent visits, in order; the agent ends at the
            last one. Travel time is the length of this route from where the agent stands.
        phrase: How to say the step in words, with ``{param}`` placeholders.
    """

    name: str
    params: tuple[Param, ...]
    requires: tuple[Condition, ...]
    effects: tuple[Effect, ...]
    route: tuple[str, ...]
    phrase: str

    def __post_init__(self) -> None:
        names = {p.name for p in self.params}
        used = set(self.route)
        for c in self.requires:
            used |= {v for k, v in vars(c).items() if k in ("a", "b", "obj", "place", "param")}
        for e in self.effects:
            used |= {v for k, v in vars(e).items() if k in ("obj", "dest", "param")}
        if not self.route:
            raise ValueError(f"skill {self.name}: the route must name at least one parameter")
        if unknown := used - names:
            raise ValueError(f"skill {self.name}: unknown parameters {sorted(unknown)}")

    def bind(self, args: tuple[str, ...]) -> dict[str, str]:
        """Map parameter names to arguments; the caller has checked the arity."""
        return {p.name: a for p, a in zip(self.params, args, strict=True)}

    def describe(self, args: tuple[str, ...]) -> str:
        """The step in words: ``pick up the bowl and put it on the coffee table``."""
        return self.phrase.format(**{k: _words(v) for k, v in self.bind(args).items()})

    @property
    def signature(self) -> str:
        return f"{self.name}({', '.join(p.name for p in self.params)})"


class SkillLibrary(Mapping[str, Skill]):
    """An immutable collection of skills, looked up by name."""

    def __init__(self, skills: tuple[Skill, ...]) -> None:
        self._skills = {s.name: s for s in skills}
        if len(self._skills) != len(skills):
            raise ValueError("two skills share a name")

    def __getitem__(self, name: str) -> Skill:
        return self._skills[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._skills)

    def __len__(self) -> int:
        return len(self._skills)

    def with_skill(self, skill: Skill) -> SkillLibrary:
        """A new library with ``skill`` added (or replacing the skill of the same name)."""
        return SkillLibrary((*(s for s in self._skills.values() if s.name != skill.name), skill))


_O, _P, _E = ParamKind.OBJECT, ParamKind.PLACE, ParamKind.ENTITY

DEFAULT_SKILLS = SkillLibrary(
    (
        Skill(
            "pickplace",
            (Param("obj", _O), Param("dest", _P)),
            requires=(Distinct("obj", "dest"), NotBeneath("obj", "dest")),
            effects=(Move("obj", "dest"),),
            route=("obj", "dest"),
            phrase="bring the {obj} to the {dest}",
        ),
        Skill(
            "pick_open_place",
            (Param("tool", _O), Param("target", _O), Param("dest", _P)),
            requires=(
                Distinct("tool", "target"),
                Colocated("tool", "target"),
                FlagIs("target", "open", value=False, declared=True),
                NotBeneath("tool", "dest"),
            ),
            effects=(SetFlag("target", "open"), Move("tool", "dest")),
            route=("target", "dest"),
            phrase="open the {target} with the {tool}",
        ),
        Skill(
            "pick_pour_place",
            (Param("obj", _O), Param("container", _P), Param("dest", _P)),
            requires=(
                Distinct("obj", "container"),
                Colocated("obj", "container"),
                FlagIs("obj", "empty", value=False),
                NotBeneath("obj", "dest"),
            ),
            effects=(SetFlag("obj", "empty"), SetFlag("container", "filled"), Move("obj", "dest")),
            route=("obj", "dest"),
            phrase="pour the {obj} into the {container}",
        ),
        Skill(
            "put_on",
            (Param("part", _O), Param("base", _O), Param("tool", _O)),
            requires=(
                Distinct("part", "base"),
                Colocated("part", "base"),
                Colocated("tool", "base"),
                FlagIs("part", "attached", value=False),
                NotBeneath("part", "base"),
            ),
            effects=(Move("part", "base"), SetFlag("part", "attached")),
            route=("base",),
            phrase="put the {part} on the {base} with the {tool}",
        ),
        Skill(
            "switch",
            (Param("part", _O), Param("tool", _O)),
            requires=(
                Distinct("part", "tool"),
                Colocated("part", "tool"),
                FlagIs("part", "mounted", value=False),
                NotBeneath("part", "tool"),
            ),
            effects=(Move("part", "tool"), SetFlag("part", "mounted")),
            route=("tool",),
            phrase="put the {part} on the {tool}",
        ),
        Skill(
            "fold",
            (Param("obj", _E),),
            requires=(FlagIs("obj", "folded", value=False, declared=True),),
            effects=(SetFlag("obj", "folded"),),
            route=("obj",),
            phrase="fold the {obj}",
        ),
        Skill(
            "cover",
            (Param("cover", _O), Param("target", _P)),
            requires=(
                Distinct("cover", "target"),
                FlagIs("target", "covered", value=False),
                NotBeneath("cover", "target"),
            ),
            effects=(Move("cover", "target"), SetFlag("target", "covered")),
            route=("cover", "target"),
            phrase="cover the {target} with the {cover}",
        ),
        Skill(
            "wrap",
            (Param("wrapper", _O), Param("obj", _O)),
            requires=(
                Distinct("wrapper", "obj"),
                Colocated("wrapper", "obj"),
                FlagIs("obj", "wrapped", value=False),
                NotBeneath("wrapper", "obj"),
            ),
            effects=(Move("wrapper", "obj"), SetFlag("obj", "wrapped")),
            route=("obj",),
            phrase="wrap the {wrapper} around the {obj}",
        ),
        Skill(
            "cut_put",
            (Param("material", _O), Param("tool", _O), Param("target", _P)),
            requires=(
                Distinct("material", "tool"),
                Colocated("material", "target"),
                Colocated("tool", "target"),
                FlagIs("target", "has_{material}", value=False),
            ),
            effects=(SetFlag("target", "has_{material}"),),
            route=("target",),
            phrase="cut some {material} with the {tool} and put it on the {target}",
        ),
        Skill(
            "wipe",
            (Param("tool", _O), Param("surface", _P)),
            requires=(
                Distinct("tool", "surface"),
                Colocated("tool", "surface"),
                FlagIs("surface", "clean", value=False),
            ),
            effects=(SetFlag("surface", "clean"),),
            route=("surface",),
            phrase="wipe the {surface} with the {tool}",
        ),
        Skill(
            "turn_on",
            (Param("appliance", _E),),
            requires=(FlagIs("appliance", "on", value=False, declared=True),),
            effects=(SetFlag("appliance", "on"),),
            route=("appliance",),
            phrase="turn on the {appliance}",
        ),
        Skill(
            "light",
            (Param("obj", _O), Param("lighter", _O)),
            requires=(
                Distinct("obj", "lighter"),
                Colocated("lighter", "obj"),
                FlagIs("obj", "lit", value=False, declared=True),
            ),
            effects=(SetFlag("obj", "lit"),),
            route=("obj",),
            phrase="light the {obj} with the {lighter}",
        ),
    )
)
