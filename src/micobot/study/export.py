"""The study's data as flat tables: one row per trial, per answer, per event and per input.

``micobot study export DB --out DIR`` writes each table as CSV and Parquet (pyarrow), with
the design's name, version and hash and the code version on every row, and the design's
text beside them. Participants appear by number, never by their code (the code is their
key to the study's pages).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from micobot.errors import StoreError
from micobot.study.store import Store, code_version

SUMMARY_FIELDS = (
    "human_effort_s",
    "time_s",
    "turns",
    "help_requests",
    "initial_acceptance",
    "acceptance_after_negotiation",
    "robot_initiated",
    "human_initiated",
    "initiative_shifts",
    "repeat_requests",
)
"""The episode metrics each trial row carries besides success, steps and human share."""


def tables(store: Store) -> dict[str, list[dict[str, Any]]]:
    """The database's rows as plain records, by table name.

    Raises:
        StoreError: when the database holds no study.
    """
    design = store.design()
    if design is None:
        raise StoreError(f"{store.url} holds no study: run `micobot study serve` or `simulate`")
    stamp = {
        "design": design.name,
        "design_version": design.version,
        "design_sha256": design.sha256,
        "recorded_with": design.code_version,
        "exported_with": code_version(),
    }
    people = {p.id: p for p in store.participants()}
    status = {p.id: ("complete" if p.stage == "done" else "incomplete") for p in people.values()}
    for p in people.values():
        if p.status == "declined":
            status[p.id] = "declined"
    trials = store.trials()
    trial_rows = []
    for t in trials:
        p = people[t.participant_id]
        summary = json.loads(t.summary) if t.summary else {}
        trial_rows.append(
            {
                **stamp,
                "participant": p.number,
                "participant_status": status[p.id],
                "simulated": p.simulated,
                "task": t.task,
                "position": t.position,
                "condition": t.condition,
                "method": t.method,
                "engine": t.engine,
                "seed": t.seed,
                "trial_status": t.status,
                "error": t.error,
                "success": t.success,
                "steps_completed": t.steps_completed,
                "steps_total": t.steps_total,
                "steps_completed_pct": (
                    100.0 * t.steps_completed / t.steps_total
                    if t.steps_completed is not None and t.steps_total
                    else None
                ),
                "human_share": t.human_share,
                "termination": t.termination,
                **{f: _number(summary.get(f)) for f in SUMMARY_FIELDS},
                "started_at": t.started_at.isoformat(),
                "finished_at": t.finished_at.isoformat() if t.finished_at else None,
            }
        )
    answer_rows = [
        {
            **stamp,
            "participant": people[a.participant_id].number,
            "participant_status": status[a.participant_id],
            "simulated": people[a.participant_id].simulated,
            "position": a.position,
            "item": a.item,
            "value": a.value,
            "choice": a.choice,
            "condition": a.condition,
            "answered_at": a.created_at.isoformat(),
        }
        for a in store.answers()
    ]
    by_trial = {t.id: t for t in trials}
    event_rows = [
        {
            "participant": people[by_trial[e.trial_id].participant_id].number,
            "position": by_trial[e.trial_id].position,
            "condition": by_trial[e.trial_id].condition,
            "seq": e.seq,
            "turn": e.turn,
            "speaker": e.speaker,
            "kind": e.kind,
            "act": e.act,
            "text": e.text,
            "data": e.data,
        }
        for e in store.events()
    ]
    input_rows = []
    for t in trials:
        for i in store.inputs(t.id):
            input_rows.append(
                {
                    "participant": people[t.participant_id].number,
                    "position": t.position,
                    "condition": t.condition,
                    "seq": i.seq,
                    "kind": i.kind,
                    "value": i.value,
                    "by": i.by,
                    "at": i.created_at.isoformat(),
                }
            )
    participant_rows = [
        {
            **stamp,
            "participant": p.number,
            "status": status[p.id],
            "simulated": p.simulated,
            "task": p.task,
            "order": ",".join(p.order),
            "stage": p.stage,
            "position": p.position,
            "completion_code": p.completion_code,
            "enrolled_at": p.created_at.isoformat(),
            "last_activity": p.updated_at.isoformat(),
        }
        for p in people.values()
    ]
    return {
        "participants": participant_rows,
        "trials": trial_rows,
        "answers": answer_rows,
        "events": event_rows,
        "inputs": input_rows,
    }


def export(store: Store, out: Path) -> dict[str, int]:
    """Write every table as ``out/NAME.csv`` and ``out/NAME.parquet``, and the design as
    ``out/design.yaml``; return each table's row count."""
    out.mkdir(parents=True, exist_ok=True)
    data = tables(store)
    design = store.design()
    assert design is not None  # tables() checked
    (out / "design.yaml").write_text(design.text, encoding="utf-8")
    counts = {}
    for name, rows in data.items():
        table = pa.Table.from_pylist(rows) if rows else pa.table({})
        pacsv.write_csv(table, out / f"{name}.csv")
        pq.write_table(table, out / f"{name}.parquet")
        counts[name] = len(rows)
    return counts


def _number(value: Any) -> float | None:
    return None if value is None else float(value)
