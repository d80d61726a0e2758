"""Alembic's environment for the study database: run on the connection micobot hands over."""

from __future__ import annotations

from alembic import context

from micobot.study.store import Base

connection = context.config.attributes.get("connection")
if connection is None:
    raise RuntimeError(
        "run the study migrations through micobot (micobot.study.store.migrate), "
        "which hands Alembic the connection"
    )
context.configure(connection=connection, target_metadata=Base.metadata)
with context.begin_transaction():
    context.run_migrations()
