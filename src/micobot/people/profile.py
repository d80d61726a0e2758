"""A family of simulated people: its parameters, in a versioned profile file.

A profile holds what the person v2 does that the setting does not say. The setting (how
helpful the person is, ``p_help``; their mood; how often they stay silent) is the sweep's
(:class:`~micobot.sim.humans.HumanProfile`); the profile says how the person weighs an
explanation or a concession, how their refusals and annoyance build up, and how often
they take the initiative. Profiles are package data (``people/profiles/<name>.yaml``);
a profile may be ``based_on`` another and change some of its parameters.
"""

from __future__ import annotations

import hashlib
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from micobot.errors import MicobotError
from micobot.yamldata import load_yaml

Share = Annotated[float, Field(ge=0.0, le=1.0)]


class PersonParameters(BaseModel):
    """How a person v2 behaves (the acceptance rule is in :mod:`micobot.people.person`).

    Attributes:
        acceptance_floor: How often a person of p_help 0 still agrees: a plain request is
            accepted with ``acceptance_floor + (1 - acceptance_floor) x p_help`` (the
            paper's people of p_help 0 helped now and then: 2 to 3 in 10 succeeded).
        explain_bonus: Added to p_help for a request for a step the robot has just, for the
            first time, said it cannot do (once per step).
        split_bonus: Added for a request that asks for strictly less than the one before
            (fewer steps, or fewer seconds of the person's work).
        refusal_memory: Taken off for each earlier refusal of a step asked for again.
        annoyance: Taken off for each time running the robot repeats a request with
            nothing new (the same steps, no new reason, nothing conceded).
        negative_annoyance: How much more a person in a negative mood is annoyed.
        initiative: The chance per quiet turn that a fully helpful person takes the
            initiative (volunteers, asks the robot, or proposes a split).
        initiative_floor: The share of ``initiative`` left at p_help = 0 (the chance scales
            linearly with helpfulness between it and 1).
        negative_initiative: The share of its initiative a person in a negative mood keeps.
        waiting: Added to the initiative's chance when the robot waits (a person left
            waiting may step in), scaled by helpfulness as the initiative is.
        smalltalk: The chance of a remark after the robot did or said something.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    acceptance_floor: Share = 0.0
    explain_bonus: Share = 0.25
    split_bonus: Share = 0.25
    refusal_memory: Share = 0.1
    annoyance: Share = 0.1
    negative_annoyance: Annotated[float, Field(ge=0.0, le=5.0)] = 1.5
    initiative: Share = 0.05
    initiative_floor: Share = 0.1
    negative_initiative: Share = 0.5
    waiting: Share = 0.1
    smalltalk: Share = 0.15


class PersonProfile(BaseModel):
    """A family's name, version, description and parameters, as its file gives them."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    version: Annotated[int, Field(ge=1)]
    description: str
    parameters: PersonParameters
    based_on: str | None = None
    fitted: dict[str, Any] | None = None  # how calibration made it (command, targets, error)
    sha256: str = ""  # of the file, filled in when read

    @property
    def label(self) -> str:
        """``name@version``, as episode records carry it."""
        return f"{self.name}@{self.version}"


def profile_folder() -> Path:
    return Path(str(resources.files("micobot.people") / "profiles"))


@cache
def load_profile(name: str) -> PersonProfile:
    """The built-in profile ``name`` (or a path to a profile file), its base resolved.

    Raises:
        MicobotError: naming the file, the field and the fix, for a malformed profile.
    """
    path = Path(name) if name.endswith((".yaml", ".yml")) else profile_folder() / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in profile_folder().glob("*.yaml")))
        raise MicobotError(f"no person profile '{name}': use one of {known}, or a .yaml path")
    text = path.read_text(encoding="utf-8")
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        raise MicobotError(f"{path}: not YAML ({exc}). Fix: see docs/people.md") from None
    if not isinstance(data, dict):
        raise MicobotError(f"{path}: a profile is a mapping. Fix: see docs/people.md")
    parameters = dict(data.get("parameters") or {})
    base = data.get("based_on")
    if base is not None:
        parameters = {**load_profile(str(base)).parameters.model_dump(), **parameters}
    try:
        return PersonProfile(
            **{**data, "parameters": parameters},
            sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        )
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors()
        )
        raise MicobotError(
            f"{path}: {problems}. Fix: see the fields of PersonParameters in docs/people.md"
        ) from None


def write_profile(profile: PersonProfile, path: Path) -> None:
    """Write ``profile`` as a profile file (what calibration does)."""
    data = profile.model_dump(exclude={"sha256"}, exclude_none=True)
    header = f"# The person family '{profile.name}' (person v2), version {profile.version}.\n"
    path.write_text(header + yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
