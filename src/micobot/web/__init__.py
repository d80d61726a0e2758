"""The browser demo (`micobot serve`): a person types or speaks to the robot in a web page."""

from __future__ import annotations

from micobot.web.app import create_app
from micobot.web.sessions import Phase, Session, SessionSettings, SessionStore

__all__ = ["Phase", "Session", "SessionSettings", "SessionStore", "create_app"]
