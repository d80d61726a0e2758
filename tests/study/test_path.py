"""The participant's path over SQLite: stages, answers, resume after a restart, isolation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from micobot.errors import StudyError, UnknownParticipant, WrongStage
from micobot.study.service import Study
from micobot.study.store import Store
from micobot.web.sessions import SessionSettings
from tests.study.conftest import play_trial, small_design

ANSWERS = {"satisfaction": 4, "communication": 3, "help_amount": 5, "limitations": 2}


def test_a_whole_path_stores_exactly_the_answers_given(study: Study):
    p = study.enroll()
    assert study.state(p.code)["stage"] == "consent"
    study.consent(p.code, True)
    for position in (1, 2):
        study.begin_trial(p.code, position)
        assert study.state(p.code)["stage"] == "trial"
        state = play_trial(study, p.code)
        assert state["stage"] == "questionnaire"
        assert state["position"] == position
        study.answer(p.code, position, {k: (v + position) % 5 + 1 for k, v in ANSWERS.items()})
    done = study.prefer(p.code, "second")
    assert done["stage"] == "done"
    assert len(done["completion_code"]) == 8
    answers = study.store.answers()
    likert = {(a.position, a.item): a.value for a in answers if a.item != "preference"}
    assert likert == {(pos, k): (v + pos) % 5 + 1 for pos in (1, 2) for k, v in ANSWERS.items()}
    [pref] = [a for a in answers if a.item == "preference"]
    assert (pref.choice, pref.condition) == ("second", p.order[1])
    trials = study.store.trials()
    assert [t.condition for t in trials] == p.order
    assert all(t.status == "complete" and t.summary for t in trials)
    for t in trials:  # every line the participant said is an input, in order
        lines = [i.value for i in study.store.inputs(t.id) if i.kind == "line"]
        said = [
            e.text for e in study.store.events(t.id) if e.speaker == "human" and e.kind == "say"
        ]
        assert [line for line in lines if line] == said
        gates = [i for i in study.store.inputs(t.id) if i.kind == "gate"]
        assert gates
        assert all(g.value == "approve" and g.by == "experimenter" for g in gates)


def test_a_request_for_another_stage_changes_nothing(study: Study):
    p = study.enroll()
    with pytest.raises(WrongStage):
        study.answer(p.code, 1, ANSWERS)
    with pytest.raises(WrongStage):
        study.begin_trial(p.code, 1)
    study.consent(p.code, True)
    with pytest.raises(WrongStage):
        study.consent(p.code, True)  # a second click
    with pytest.raises(WrongStage):
        study.begin_trial(p.code, 2)
    assert study.store.participant(p.code).stage == "instructions"
    assert study.store.answers() == []


def test_questionnaire_rejects_missing_and_out_of_range_items(study: Study):
    p = study.enroll()
    study.consent(p.code, True)
    study.begin_trial(p.code, 1)
    play_trial(study, p.code)
    with pytest.raises(StudyError, match="missing limitations"):
        study.answer(p.code, 1, {k: v for k, v in ANSWERS.items() if k != "limitations"})
    with pytest.raises(StudyError, match="1 to 5"):
        study.answer(p.code, 1, {**ANSWERS, "satisfaction": 6})
    assert study.store.answers() == []
    study.answer(p.code, 1, ANSWERS)
    with pytest.raises(WrongStage):
        study.answer(p.code, 1, ANSWERS)  # answered once only
    assert len(study.store.answers()) == 4


def test_declining_consent_ends_the_path(study: Study):
    p = study.enroll()
    state = study.consent(p.code, False)
    assert state["stage"] == "done"
    assert state["declined"]
    assert study.store.trials() == []


def test_an_unknown_code_reads_nothing(study: Study):
    study.enroll()
    with pytest.raises(UnknownParticipant):
        study.state("not-a-real-code-123")


def test_no_participant_state_names_a_condition(study: Study):
    p = study.enroll()
    seen = [study.state(p.code), study.consent(p.code, True)]
    study.begin_trial(p.code, 1)
    seen.append(study.state(p.code))
    seen.append(play_trial(study, p.code))
    text = json.dumps(seen)
    for name in ("alpha", "beta", "micobot", "no-hierarchy", "p_help", "llm_calls"):
        assert name not in text, name


def test_a_restarted_server_resumes_the_trial_where_it_was(tmp_path: Path):
    settings = SessionSettings(log_dir=tmp_path / "logs", turn_timeout_s=20)
    store = Store(tmp_path / "s.db")
    first = Study(small_design(), store, settings)
    p = first.enroll()
    first.consent(p.code, True)
    first.begin_trial(p.code, 1)
    before = play_trial(first, p.code, stop_after=2)
    assert before["trial"]["phase"] == "your_turn"
    first.close()  # the worker is gone, as after a crash; only the database remains
    store.close()

    store = Store(tmp_path / "s.db")
    second = Study(small_design(), store, settings)
    after = second.state(p.code)
    assert after["stage"] == "trial"
    assert after["trial"]["transcript"] == before["trial"]["transcript"]
    assert after["trial"]["phase"] == "your_turn"
    [trial] = second._live.values()
    assert trial.diverged == 0
    assert len(store.events(trial.trial_id)) == len(before["trial"]["transcript"])
    state = play_trial(second, p.code)
    assert state["stage"] == "questionnaire"
    second.close()
    store.close()


def test_a_database_of_another_design_is_refused(tmp_path: Path):
    store = Store(tmp_path / "s.db")
    Study(small_design(), store)
    other = small_design(small_design().text.replace("name: small", "name: other"))
    with pytest.raises(StudyError, match="holds the data of design 'small'"):
        Study(other, store)
    store.close()


def test_simulated_participants_walk_the_path_without_a_live_session(tmp_path: Path):
    from micobot.study.simulate import simulate

    store = Store(tmp_path / "s.db")
    study = Study(small_design(), store, SessionSettings(log_dir=tmp_path / "logs"))
    done = simulate(study, 2)
    assert (done.participants, done.trials) == (2, 4)
    assert study._live == {}
    assert not (tmp_path / "logs").exists()  # no browser session was started
    people = store.participants()
    assert [(p.stage, p.status, p.simulated) for p in people] == [("done", "complete", True)] * 2
    for t in store.trials():
        said = [e.text for e in store.events(t.id) if e.speaker == "human" and e.kind == "say"]
        lines = [i.value for i in store.inputs(t.id) if i.kind == "line"]
        assert lines == said
        gates = [i for i in store.inputs(t.id) if i.kind == "gate"]
        assert all(g.by == "simulated" and g.value == "approve" for g in gates)
    assert len(store.answers()) == 2 * (2 * 4 + 1)
    store.close()


def test_a_trial_whose_model_fell_back_is_not_counted_under_its_condition(tmp_path: Path):
    from sqlalchemy import update

    from micobot.study.analysis import analyze
    from micobot.study.simulate import simulate
    from micobot.study.store import TrialRow

    store = Store(tmp_path / "s.db")
    study = Study(small_design(), store)
    simulate(study, 3)
    before = analyze(store)
    first = store.participants()[0]
    [fallen] = [t for t in store.trials(first.id) if t.condition == "beta"]
    summary = json.loads(fallen.summary or "{}")
    summary["llm_fallbacks"] = {"allocator": 3}
    with store.transaction() as s:
        s.execute(
            update(TrialRow).where(TrialRow.id == fallen.id).values(summary=json.dumps(summary))
        )
    after = analyze(store)
    assert before["conditions"]["beta"]["trials"] == 3
    assert after["conditions"]["beta"]["trials"] == 2
    assert after["conditions"]["beta"]["trials_fell_back"] == 1
    assert after["conditions"]["alpha"]["trials"] == 3
    assert after["conditions"]["beta"]["likert"]["satisfaction"]["n"] == 2
    assert after["conditions"]["alpha"]["likert"]["satisfaction"]["n"] == 3
    paired = {t["metric"]: t["n"] for t in after["tests"]}
    assert paired["likert:satisfaction"] == 2
    assert paired["preference"] == 2  # the first participant's choice is not counted
    store.close()
