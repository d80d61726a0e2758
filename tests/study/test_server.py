"""The study server's HTTP API: the experimenter's secret, participants kept apart."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed")
from fastapi.testclient import TestClient

from micobot.errors import StudyError
from micobot.study.server import create_study_app
from micobot.study.service import Study

SECRET = "correct-horse-battery"


@pytest.fixture
def client(study: Study) -> Iterator[TestClient]:
    with TestClient(create_study_app(study, SECRET)) as c:
        yield c


def _auth(secret: str = SECRET) -> dict[str, str]:
    return {"Authorization": f"Bearer {secret}"}


def test_the_experimenter_api_refuses_requests_without_the_secret(client: TestClient):
    for headers in ({}, _auth("wrong-secret-wrong"), {"Authorization": SECRET[:-1]}):
        assert client.get("/api/experimenter/overview", headers=headers).status_code == 401
        assert client.post("/api/experimenter/participants", headers=headers).status_code == 401
        gate = client.post(
            "/api/experimenter/gate", json={"trial": 1, "allow": True}, headers=headers
        )
        assert gate.status_code == 401
    assert client.get("/api/experimenter/overview", headers=_auth()).status_code == 200


def test_there_is_no_default_secret(study: Study):
    for secret in ("", "short"):
        with pytest.raises(StudyError, match="MICOBOT_STUDY_SECRET"):
            create_study_app(study, secret)


def test_a_code_reads_only_its_own_participant(client: TestClient):
    a = client.post("/api/experimenter/participants", headers=_auth()).json()
    b = client.post("/api/experimenter/participants", headers=_auth()).json()
    assert client.post(f"/api/p/{a['code']}/consent", json={"agree": True}).status_code == 200
    assert client.get(f"/api/p/{b['code']}").json()["stage"] == "consent"
    assert client.get(f"/api/p/{a['code']}").json()["stage"] == "instructions"
    assert client.get(f"/api/p/{a['code']}x").status_code == 404
    assert client.get("/api/p/../experimenter/overview").status_code in (404, 401)
    assert client.get(f"/p/{a['code']}").status_code == 200


def test_participant_responses_never_name_a_condition(client: TestClient):
    p = client.post("/api/experimenter/participants", headers=_auth()).json()
    code = p["code"]
    bodies = [client.post(f"/api/p/{code}/consent", json={"agree": True}).text]
    state = client.post(f"/api/p/{code}/start", json={"position": 1}).json()
    bodies.append(str(state))
    for _ in range(40):
        if state["stage"] != "trial":
            break
        if state["trial"]["waiting_for_experimenter"]:
            gate = client.get("/api/experimenter/overview", headers=_auth()).json()["gates"][0]
            client.post(
                "/api/experimenter/gate",
                json={"trial": gate["trial"], "allow": True},
                headers=_auth(),
            )
            state = client.get(f"/api/p/{code}").json()
        elif state["trial"]["phase"] == "your_turn":
            state = client.post(f"/api/p/{code}/say", json={"text": "sure, I'll do it"}).json()
        else:
            state = client.get(f"/api/p/{code}").json()
        bodies.append(str(state))
    assert state["stage"] == "questionnaire"
    overview = client.get("/api/experimenter/overview", headers=_auth()).json()
    assert overview["participants"][0]["order"] == ["alpha", "beta"]  # the experimenter sees it
    for text in bodies:
        for name in ("alpha", "beta", "micobot", "hierarchy", "p_help"):
            assert name not in text, name


def test_the_study_api_takes_the_demos_limits(client: TestClient):
    """The same guard as the demo's: no 500 on a non-finite number, no body over 64 KB,
    the security headers on every answer."""
    code = client.post("/api/experimenter/participants", headers=_auth()).json()["code"]
    nan = client.post(
        f"/api/p/{code}/consent",
        content=b'{"agree": NaN}',
        headers={"content-type": "application/json"},
    )
    assert nan.status_code == 422
    assert "NaN" not in nan.text
    big = client.post(
        f"/api/p/{code}/say",
        content=b'{"text": "' + b"a" * 70_000 + b'"}',
        headers={"content-type": "application/json"},
    )
    assert big.status_code == 413
    assert "aaaa" not in big.text
    assert big.headers["X-Content-Type-Options"] == "nosniff"
