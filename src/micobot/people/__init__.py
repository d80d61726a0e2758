"""Simulated people: the person v2 who hears the robot's words, its profiles, the zoo of
families, and their calibration against the paper (docs/people.md)."""

from __future__ import annotations

from micobot.people.hearing import Heard, Listener
from micobot.people.person import Person
from micobot.people.profile import PersonParameters, PersonProfile, load_profile
from micobot.people.zoo import FAMILIES, LEGACY, family_label, make_person

__all__ = [
    "FAMILIES",
    "LEGACY",
    "Heard",
    "Listener",
    "Person",
    "PersonParameters",
    "PersonProfile",
    "family_label",
    "load_profile",
    "make_person",
]
