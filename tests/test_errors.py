"""One error hierarchy: every error micobot raises on purpose is defined in micobot.errors."""

from __future__ import annotations

import importlib
import pkgutil

import micobot
from micobot import errors


def _subclasses(cls: type) -> set[type]:
    found: set[type] = set(cls.__subclasses__())
    for sub in list(found):
        found |= _subclasses(sub)
    return found


def test_every_micobot_error_is_defined_in_the_errors_module():
    for info in pkgutil.walk_packages(micobot.__path__, "micobot."):
        if info.name == "micobot.__main__":
            continue
        importlib.import_module(info.name)  # the test extra installs every optional part
    defined = {cls.__module__ + "." + cls.__qualname__ for cls in _subclasses(errors.MicobotError)}
    assert len(defined) >= 20  # every module was imported, and the hierarchy is there
    assert {name for name in defined if not name.startswith("micobot.errors.")} == set()


def test_program_rejections_and_faults_share_one_base():
    assert issubclass(errors.ProgramRejected, errors.ProgramError)
    assert issubclass(errors.ProgramFault, errors.ProgramError)
    assert issubclass(errors.AnswerError, errors.LanguageModelError)
    assert not issubclass(errors.AnswerError, ValueError)
