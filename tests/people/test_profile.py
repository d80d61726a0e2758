"""Profile files: versioned, validated, with errors that name the file and the field."""

from __future__ import annotations

from pathlib import Path

import pytest

from micobot.errors import MicobotError
from micobot.people.profile import load_profile
from micobot.people.zoo import FAMILIES, family_label, make_person
from micobot.sim.humans import HumanProfile, OfflineHuman


def test_a_users_profile_file_is_a_family(tmp_path: Path):
    path = tmp_path / "mine.yaml"
    path.write_text(
        "name: mine\nversion: 3\ndescription: mine\nbased_on: calibrated\n"
        "parameters: {annoyance: 0.5}\n"
    )
    profile = load_profile(str(path))
    assert profile.label == "mine@3"
    assert profile.parameters.annoyance == 0.5
    assert profile.parameters.refusal_memory == load_profile("calibrated").parameters.refusal_memory
    assert len(profile.sha256) == 64
    assert family_label(str(path)) == "mine@3"


def test_a_malformed_profile_names_the_file_the_field_and_the_fix(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nversion: 1\ndescription: x\nparameters: {annoyance: 2.0}\n")
    with pytest.raises(MicobotError, match=r"bad\.yaml.*parameters\.annoyance.*Fix"):
        load_profile(str(path))
    with pytest.raises(MicobotError, match="no person profile 'nobody'"):
        load_profile("nobody")


def test_every_family_makes_a_person_and_legacy_is_the_v1():
    for family in FAMILIES:
        assert make_person(family, HumanProfile()) is not None
        assert "@" in family_label(family)
    assert isinstance(make_person("legacy", HumanProfile()), OfflineHuman)
    with pytest.raises(ValueError, match="unknown people"):
        make_person("aliens", HumanProfile())
