"""The same study against a real PostgreSQL server, started by the test in a temp folder.

Skipped cleanly when no PostgreSQL server is installed (Debian: apt-get install postgresql)
or psycopg is missing. As root, the cluster runs as the ``postgres`` user (PostgreSQL
refuses to run as root).
"""

from __future__ import annotations

import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("psycopg", reason="psycopg is not installed: pip install 'psycopg[binary]'")


def _binary(name: str) -> str | None:
    found = shutil.which(name)
    if found:
        return found
    for folder in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (folder / name).exists():
            return str(folder / name)
    return None


INITDB, PG_CTL = _binary("initdb"), _binary("pg_ctl")
pytestmark = pytest.mark.skipif(
    INITDB is None or PG_CTL is None, reason="no PostgreSQL server: apt-get install -y postgresql"
)


@pytest.fixture(scope="module")
def postgres_url() -> Iterator[str]:
    assert INITDB is not None
    assert PG_CTL is not None
    folder = Path(tempfile.mkdtemp(prefix="micobot-pg-"))
    prefix: list[str] = []
    user = pwd.getpwuid(os.getuid()).pw_name
    if os.getuid() == 0:
        try:
            pg = pwd.getpwnam("postgres")
        except KeyError:
            pytest.skip("running as root and there is no postgres user to run the server as")
        os.chown(folder, pg.pw_uid, pg.pw_gid)
        prefix, user = ["runuser", "-u", "postgres", "--"], "postgres"
    data = folder / "data"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    subprocess.run(
        [*prefix, INITDB, "-D", str(data), "-A", "trust", "-U", user],
        check=True,
        capture_output=True,
    )
    options = f"-k {folder} -p {port} -c listen_addresses='' -c fsync=off"
    subprocess.run(
        [*prefix, PG_CTL, "-D", str(data), "-o", options, "-l", str(folder / "log"), "-w", "start"],
        check=True,
        capture_output=True,
    )
    try:
        yield f"postgresql+psycopg://{user}@/postgres?host={folder}&port={port}"
    finally:
        subprocess.run(
            [*prefix, PG_CTL, "-D", str(data), "-m", "immediate", "stop"], capture_output=True
        )
        shutil.rmtree(folder, ignore_errors=True)


def test_a_live_path_and_a_simulation_on_postgresql(postgres_url: str, tmp_path: Path):
    from micobot.study.analysis import analyze
    from micobot.study.export import tables
    from micobot.study.service import Study
    from micobot.study.simulate import simulate
    from micobot.study.store import Store
    from micobot.web.sessions import SessionSettings
    from tests.study.conftest import play_trial, small_design

    store = Store(postgres_url)
    assert store.engine.dialect.name == "postgresql"
    study = Study(small_design(), store, SessionSettings(log_dir=tmp_path / "logs"))
    try:
        p = study.enroll()
        study.consent(p.code, True)
        study.begin_trial(p.code, 1)
        assert play_trial(study, p.code)["stage"] == "questionnaire"
        study.answer(
            p.code, 1, {"satisfaction": 2, "communication": 3, "help_amount": 4, "limitations": 5}
        )
        simulate(study, 3)
    finally:
        study.close()
    report = analyze(store)
    assert report["participants"] == {
        "enrolled": 4,
        "complete": 3,
        "incomplete": 1,
        "declined": 0,
        "simulated": 3,
    }
    assert sum(c["trials"] for c in report["conditions"].values()) == 7
    assert {t["metric"] for t in report["tests"]} >= {"success", "steps_completed_pct"}
    rows = tables(store)
    assert [r["value"] for r in rows["answers"] if r["participant"] == 0] == [2, 3, 4, 5]
    store.close()
    again = Store(postgres_url)  # migrations run again on an up-to-date database: nothing
    assert len(again.participants()) == 4
    again.close()
