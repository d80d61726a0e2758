"""The zoo: the families of simulated people a benchmark runs against, by name.

``legacy`` is the person v1 (:class:`~micobot.sim.humans.OfflineHuman`: it reads the
robot's structured act, speaks the parser's phrasings, has no memory), kept for
comparison with earlier results. Every other family is a person v2
(:class:`~micobot.people.person.Person`) with a profile file of its own; ``calibrated`` is
fitted to the paper (``micobot people calibrate``, docs/people.md) and the others change
one thing about it.
"""

from __future__ import annotations

from micobot.interaction import SimulatedHuman
from micobot.people.person import Person
from micobot.people.profile import load_profile
from micobot.sim.humans import HumanProfile, OfflineHuman, Phrasing

LEGACY = "legacy"
FAMILIES: tuple[str, ...] = ("calibrated", "no-negotiation", "stubborn", "impatient", LEGACY)
"""Every built-in family, the default first."""


def check_families(names: list[str] | tuple[str, ...]) -> None:
    """Raises ``ValueError`` naming the families, for a name that is none of them (a path
    to a profile file of one's own, ``*.yaml``, is a family too)."""
    for name in names:
        if name not in FAMILIES and not name.endswith((".yaml", ".yml")):
            raise ValueError(
                f"unknown people '{name}': use {', '.join(FAMILIES)}, or a profile file (.yaml)"
            )


def make_person(
    family: str, setting: HumanProfile, *, phrasing: Phrasing | None = None
) -> SimulatedHuman:
    """A person of ``family`` with the setting's helpfulness, mood and silence.

    Raises:
        ValueError: for an unknown family.
    """
    check_families([family])
    if family == LEGACY:
        return OfflineHuman(setting, phrasing=phrasing)
    return Person(setting, load_profile(family), phrasing=phrasing)


def family_label(family: str) -> str:
    """``name@version`` of a family, as every episode record carries it."""
    check_families([family])
    return "legacy@1" if family == LEGACY else load_profile(family).label


def family_sha256(family: str) -> str | None:
    """The hash of the family's profile file (``None`` for the legacy person)."""
    return None if family == LEGACY else load_profile(family).sha256
