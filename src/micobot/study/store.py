"""The study's database: SQLAlchemy 2 models, migrations (Alembic), and one transaction per write.

SQLite by default (a path), PostgreSQL (or any SQLAlchemy URL) by a URL. The schema is
made and upgraded by the Alembic migrations shipped in ``micobot/study/migrations``; the
models below are what the code reads and writes. Every write (a participant's line, a gate
decision, an event of the episode, an answer) is its own committed transaction, made when
it happens, so a server killed at any moment keeps everything written before the kill.
"""

from __future__ import annotations

import json
import secrets
import subprocess
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from enum import StrEnum
from importlib import resources
from pathlib import Path
from typing import Any

from sqlalchemy import (
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    String,
    Text,
    UniqueConstraint,
    create_engine,
    event,
    func,
    select,
    update,
)
from sqlalchemy.engine import Engine, make_url
from sqlalchemy.exc import IntegrityError, SQLAlchemyError
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column, sessionmaker

from micobot.errors import StoreError, UnknownParticipant

SCHEMA_REVISION = "0001"
"""The newest migration: a database is upgraded to it when opened."""


class Stage(StrEnum):
    """Where a participant is on their path (a trial's stages carry its position)."""

    CONSENT = "consent"
    INSTRUCTIONS = "instructions"
    TRIAL = "trial"
    QUESTIONNAIRE = "questionnaire"
    PREFERENCE = "preference"
    DONE = "done"


class Status(StrEnum):
    """A participant's or a trial's status."""

    ACTIVE = "active"  # under way (a participant who left stays active: "incomplete")
    COMPLETE = "complete"
    DECLINED = "declined"  # did not consent


def now() -> datetime:
    return datetime.now(UTC)


class Base(DeclarativeBase):
    pass


class DesignRow(Base):
    """The design the database's data was collected under (one per database)."""

    __tablename__ = "design"
    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64))
    version: Mapped[int] = mapped_column(Integer)
    sha256: Mapped[str] = mapped_column(String(64))
    text: Mapped[str] = mapped_column(Text)
    code_version: Mapped[str] = mapped_column(String(80))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class ParticipantRow(Base):
    """A participant: their secret code, assignment and where they are."""

    __tablename__ = "participant"
    id: Mapped[int] = mapped_column(primary_key=True)
    code: Mapped[str] = mapped_column(String(64), unique=True)
    number: Mapped[int] = mapped_column(Integer, unique=True)
    task: Mapped[str] = mapped_column(String(64))
    conditions: Mapped[str] = mapped_column(Text)  # JSON list, in trial order
    stage: Mapped[str] = mapped_column(String(32))
    position: Mapped[int] = mapped_column(Integer)  # the trial the stage belongs to (1-based)
    status: Mapped[str] = mapped_column(String(16))
    simulated: Mapped[bool] = mapped_column(Boolean)
    completion_code: Mapped[str | None] = mapped_column(String(32), nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))

    @property
    def order(self) -> list[str]:
        loaded = json.loads(self.conditions)
        assert isinstance(loaded, list)
        return [str(c) for c in loaded]


class TrialRow(Base):
    """One trial: the condition, its episode's seed, and its outcome once it ends."""

    __tablename__ = "trial"
    __table_args__ = (UniqueConstraint("participant_id", "position"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    participant_id: Mapped[int] = mapped_column(ForeignKey("participant.id"))
    position: Mapped[int] = mapped_column(Integer)
    condition: Mapped[str] = mapped_column(String(64))
    method: Mapped[str] = mapped_column(String(64))
    engine: Mapped[str] = mapped_column(String(120))
    task: Mapped[str] = mapped_column(String(64))
    seed: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(16))
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    success: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    steps_completed: Mapped[int | None] = mapped_column(Integer, nullable=True)
    steps_total: Mapped[int | None] = mapped_column(Integer, nullable=True)
    human_share: Mapped[float | None] = mapped_column(Float, nullable=True)
    termination: Mapped[str | None] = mapped_column(String(64), nullable=True)
    summary: Mapped[str | None] = mapped_column(Text, nullable=True)  # JSON
    error: Mapped[str | None] = mapped_column(Text, nullable=True)


class InputRow(Base):
    """What came into a trial from outside: a participant's line or a gate decision.

    Replaying a trial's inputs in order, with its seed, reproduces the trial (offline
    engines): that is how a trial resumes after a restart.
    """

    __tablename__ = "trial_input"
    __table_args__ = (UniqueConstraint("trial_id", "seq"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    trial_id: Mapped[int] = mapped_column(ForeignKey("trial.id"))
    seq: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(8))  # "line" or "gate"
    value: Mapped[str] = mapped_column(Text)  # the line; "approve" or "block"
    by: Mapped[str] = mapped_column(String(32))  # participant, experimenter, simulated
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class EventRow(Base):
    """One event of a trial's episode (what the robot and the person said and did)."""

    __tablename__ = "trial_event"
    __table_args__ = (UniqueConstraint("trial_id", "seq"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    trial_id: Mapped[int] = mapped_column(ForeignKey("trial.id"))
    seq: Mapped[int] = mapped_column(Integer)
    turn: Mapped[int] = mapped_column(Integer)
    speaker: Mapped[str] = mapped_column(String(16))
    kind: Mapped[str] = mapped_column(String(16))
    act: Mapped[str | None] = mapped_column(String(32), nullable=True)
    text: Mapped[str] = mapped_column(Text)
    data: Mapped[str] = mapped_column(Text)  # the event's JSON
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class AnswerRow(Base):
    """One answer: a Likert item after trial ``position``, or the preference (position 0)."""

    __tablename__ = "answer"
    __table_args__ = (UniqueConstraint("participant_id", "position", "item"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    participant_id: Mapped[int] = mapped_column(ForeignKey("participant.id"))
    position: Mapped[int] = mapped_column(Integer)
    item: Mapped[str] = mapped_column(String(64))
    value: Mapped[int | None] = mapped_column(Integer, nullable=True)  # Likert 1..5
    choice: Mapped[str | None] = mapped_column(String(16), nullable=True)  # first / second
    condition: Mapped[str | None] = mapped_column(String(64), nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


def database_url(target: str | Path) -> str:
    """A SQLAlchemy URL for ``target``: a URL as it is, a path as a SQLite file."""
    text = str(target)
    if "://" in text:
        return text
    return f"sqlite:///{Path(text).expanduser().resolve()}"


def code_version() -> str:
    """micobot's version and, in a git checkout, the commit (``+dirty`` with local changes)."""
    from micobot import __version__

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "describe", "--always", "--dirty=+dirty", "--abbrev=12"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return __version__
    return f"{__version__}+{commit}" if commit else __version__


def migrate(engine: Engine) -> None:
    """Upgrade the database to the newest schema with the shipped Alembic migrations."""
    from alembic import command
    from alembic.config import Config

    with resources.as_file(resources.files("micobot.study") / "migrations") as folder:
        config = Config()
        config.set_main_option("script_location", str(folder))
        with engine.begin() as connection:
            config.attributes["connection"] = connection
            command.upgrade(config, "head")


class Store:
    """The study's database (one design per database).

    Args:
        target: A SQLAlchemy URL (``postgresql+psycopg://...``) or a SQLite file's path.

    Raises:
        StoreError: when the database cannot be opened or migrated.
    """

    def __init__(self, target: str | Path) -> None:
        self.url = database_url(target)
        if self.url.startswith("sqlite:///"):
            Path(self.url.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
        try:
            self.engine = create_engine(self.url, pool_pre_ping=True)
        except (SQLAlchemyError, ImportError) as exc:
            raise StoreError(f"cannot open the database {self._safe_url()}: {exc}") from None
        if self.engine.dialect.name == "sqlite":
            event.listen(self.engine, "connect", _sqlite_pragmas)
        try:
            migrate(self.engine)
        except SQLAlchemyError as exc:
            raise StoreError(
                f"cannot create or upgrade the study tables in {self._safe_url()}: {exc}"
            ) from None
        self._sessions = sessionmaker(self.engine, expire_on_commit=False)
        self._lock = threading.Lock()  # numbers and input sequence numbers are handed out here

    def _safe_url(self) -> str:
        try:
            return make_url(self.url).render_as_string(hide_password=True)
        except SQLAlchemyError:
            return "(an unreadable URL)"

    def close(self) -> None:
        self.engine.dispose()

    @contextmanager
    def transaction(self) -> Iterator[Session]:
        """One transaction: committed when the block ends, rolled back on an error."""
        with self._sessions.begin() as session:
            yield session

    # -- the design -----------------------------------------------------------------------

    def design(self) -> DesignRow | None:
        with self.transaction() as s:
            return s.scalars(select(DesignRow).order_by(DesignRow.id)).first()

    def ensure_design(self, name: str, version: int, sha256: str, text: str) -> DesignRow:
        """The database's design, recorded now if it has none.

        Raises:
            StoreError: when it holds another design's data.
        """
        with self._lock, self.transaction() as s:
            row = s.scalars(select(DesignRow).order_by(DesignRow.id)).first()
            if row is None:
                row = DesignRow(
                    name=name,
                    version=version,
                    sha256=sha256,
                    text=text,
                    code_version=code_version(),
                    created_at=now(),
                )
                s.add(row)
            elif row.sha256 != sha256:
                raise StoreError(
                    f"the database holds the data of design '{row.name}' v{row.version} "
                    f"(sha256 {row.sha256[:12]}), not this one ({sha256[:12]}): use another "
                    "database for a changed design, or the original design file"
                )
            return row

    # -- participants ---------------------------------------------------------------------

    def add_participant(
        self, assign: Any, *, simulated: bool = False, code: str | None = None
    ) -> ParticipantRow:
        """Enrol the next participant; ``assign(number)`` gives ``(task, conditions)``."""
        with self._lock, self.transaction() as s:
            last = s.scalar(select(func.max(ParticipantRow.number)))
            number = 0 if last is None else last + 1
            task, conditions = assign(number)
            row = ParticipantRow(
                code=code or secrets.token_urlsafe(12),
                number=number,
                task=task,
                conditions=json.dumps(list(conditions)),
                stage=Stage.CONSENT.value,
                position=1,
                status=Status.ACTIVE.value,
                simulated=simulated,
                completion_code=None,
                created_at=now(),
                updated_at=now(),
            )
            s.add(row)
            return row

    def participant(self, code: str) -> ParticipantRow:
        """Raises: UnknownParticipant."""
        with self.transaction() as s:
            row = s.scalars(select(ParticipantRow).where(ParticipantRow.code == code)).first()
        if row is None:
            raise UnknownParticipant("no participant has this code: check the link you were given")
        return row

    def participants(self) -> list[ParticipantRow]:
        with self.transaction() as s:
            return list(s.scalars(select(ParticipantRow).order_by(ParticipantRow.number)))

    def move(
        self,
        participant_id: int,
        *,
        expect: tuple[str, int],
        stage: Stage,
        position: int,
        status: Status | None = None,
        completion_code: str | None = None,
    ) -> bool:
        """Move a participant from stage ``expect`` to ``stage``; ``False`` if they were not
        at ``expect`` (a second click, another tab): nothing is changed then."""
        with self.transaction() as s:
            return _advance(s, participant_id, expect, stage, position, status, completion_code)

    # -- trials ---------------------------------------------------------------------------

    def trial(self, participant_id: int, position: int) -> TrialRow | None:
        with self.transaction() as s:
            return s.scalars(
                select(TrialRow).where(
                    TrialRow.participant_id == participant_id, TrialRow.position == position
                )
            ).first()

    def trials(self, participant_id: int | None = None) -> list[TrialRow]:
        with self.transaction() as s:
            query = select(TrialRow).order_by(TrialRow.participant_id, TrialRow.position)
            if participant_id is not None:
                query = query.where(TrialRow.participant_id == participant_id)
            return list(s.scalars(query))

    def open_trial(
        self,
        participant_id: int,
        position: int,
        *,
        condition: str,
        method: str,
        engine: str,
        task: str,
        seed: int,
    ) -> TrialRow:
        """The participant's trial at ``position``, made now if it is not there yet."""
        try:
            with self.transaction() as s:
                row = TrialRow(
                    participant_id=participant_id,
                    position=position,
                    condition=condition,
                    method=method,
                    engine=engine,
                    task=task,
                    seed=seed,
                    status=Status.ACTIVE.value,
                    started_at=now(),
                )
                s.add(row)
            return row
        except IntegrityError:  # made already (a reload, or a restarted server)
            found = self.trial(participant_id, position)
            assert found is not None
            return found

    def finish_trial(
        self, trial_id: int, summary: dict[str, Any] | None, error: str | None = None
    ) -> None:
        with self.transaction() as s:
            row = s.get(TrialRow, trial_id, with_for_update=True)
            assert row is not None
            if row.status == Status.COMPLETE.value:
                return
            row.status, row.finished_at, row.error = Status.COMPLETE.value, now(), error
            if summary is not None:
                row.summary = json.dumps(summary, sort_keys=True)
                row.success = bool(summary["success"])
                row.steps_completed = int(summary["steps_completed"])
                row.steps_total = int(summary["steps_total"])
                row.human_share = float(summary["human_share"])
                row.termination = summary.get("termination")

    def add_input(self, trial_id: int, seq: int, kind: str, value: str, by: str) -> None:
        """Record a trial's ``seq``-th input (a second write of one seq is ignored)."""
        try:
            with self.transaction() as s:
                s.add(
                    InputRow(
                        trial_id=trial_id, seq=seq, kind=kind, value=value, by=by, created_at=now()
                    )
                )
        except IntegrityError:
            pass

    def inputs(self, trial_id: int) -> list[InputRow]:
        with self.transaction() as s:
            return list(
                s.scalars(
                    select(InputRow).where(InputRow.trial_id == trial_id).order_by(InputRow.seq)
                )
            )

    def add_events(self, trial_id: int, first_seq: int, events: Sequence[dict[str, Any]]) -> None:
        """Record events ``first_seq``, ``first_seq + 1``... of a trial in one transaction."""
        if not events:
            return
        with self.transaction() as s:
            for i, e in enumerate(events):
                s.add(
                    EventRow(
                        trial_id=trial_id,
                        seq=first_seq + i,
                        turn=int(e["turn"]),
                        speaker=str(e["speaker"]),
                        kind=str(e["kind"]),
                        act=e.get("act"),
                        text=str(e["text"]),
                        data=json.dumps(e, sort_keys=True),
                        created_at=now(),
                    )
                )

    def event_count(self, trial_id: int) -> int:
        with self.transaction() as s:
            return int(
                s.scalar(
                    select(func.count()).select_from(EventRow).where(EventRow.trial_id == trial_id)
                )
                or 0
            )

    def events(self, trial_id: int | None = None) -> list[EventRow]:
        with self.transaction() as s:
            query = select(EventRow).order_by(EventRow.trial_id, EventRow.seq)
            if trial_id is not None:
                query = query.where(EventRow.trial_id == trial_id)
            return list(s.scalars(query))

    # -- answers --------------------------------------------------------------------------

    def answer_and_move(
        self,
        participant_id: int,
        rows: Sequence[AnswerRow],
        position: int,
        *,
        expect: tuple[str, int],
        stage: Stage,
        next_position: int,
        status: Status | None,
        completion_code: str | None,
    ) -> bool:
        """Record answers and move the participant on, in one transaction; ``False`` (and
        nothing written) if they were no longer at ``expect``."""
        with self.transaction() as s:
            if not _advance(
                s, participant_id, expect, stage, next_position, status, completion_code
            ):
                return False
            for row in rows:
                row.participant_id, row.position, row.created_at = participant_id, position, now()
                s.add(row)
            return True

    def answers(self, participant_id: int | None = None) -> list[AnswerRow]:
        with self.transaction() as s:
            query = select(AnswerRow).order_by(
                AnswerRow.participant_id, AnswerRow.position, AnswerRow.id
            )
            if participant_id is not None:
                query = query.where(AnswerRow.participant_id == participant_id)
            return list(s.scalars(query))


def _advance(
    s: Session,
    participant_id: int,
    expect: tuple[str, int],
    stage: Stage,
    position: int,
    status: Status | None,
    completion_code: str | None,
) -> bool:
    """Compare-and-set a participant's stage in one UPDATE: of two requests racing (a
    double click, two tabs), one moves them and the other changes nothing."""
    values: dict[str, Any] = {"stage": stage.value, "position": position, "updated_at": now()}
    if status is not None:
        values["status"] = status.value
    if completion_code is not None:
        values["completion_code"] = completion_code
    result = s.execute(
        update(ParticipantRow)
        .where(
            ParticipantRow.id == participant_id,
            ParticipantRow.stage == expect[0],
            ParticipantRow.position == expect[1],
        )
        .values(**values)
    )
    return bool(result.rowcount == 1)  # type: ignore[attr-defined]


def _sqlite_pragmas(connection: Any, _: Any) -> None:
    cursor = connection.cursor()
    # WAL: readers (the experimenter page) never block the writers; FULL: a commit is on
    # disk when it returns, so a killed server keeps it.
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=FULL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA busy_timeout=10000")
    cursor.close()
