"""Running an episode: the turn loop, its JSONL log written as it goes, and its summary.

A recorder (:class:`EpisodeRecorder`, such as :class:`micobot.recording.McapRecorder`)
sees the same turns as the log, as they happen.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import IO, Any, Protocol

import numpy as np

from micobot.interaction import (
    Event,
    EventKind,
    Observation,
    RobotAction,
    RobotPolicy,
    TurnReport,
)
from micobot.sim.collaboration import Collaboration
from micobot.world import WorldState


class Meter(Protocol):
    """Counts what an episode cost (the language model's usage): reset at the start, its
    summary merged into the episode's."""

    def reset(self) -> None: ...

    def summary(self) -> dict[str, object]: ...


class EpisodeRecorder(Protocol):
    """Records an episode as it goes, beside the JSONL log (an MCAP file, say)."""

    def start(self, seed: int, events: Sequence[Event], state: WorldState) -> None: ...

    def turn(
        self,
        observation: Observation,
        action: RobotAction | None,
        events: Sequence[Event],
        report: TurnReport,
    ) -> None: ...

    def finish(self, summary: Mapping[str, Any]) -> None: ...


@dataclass(frozen=True)
class EpisodeResult:
    """An episode's summary (the metrics) and every event, in order."""

    summary: dict[str, Any]
    events: tuple[Event, ...]

    def dialog(self) -> list[dict[str, str]]:
        return [
            {"speaker": e.speaker.value, "act": e.act or e.kind.value, "text": e.text}
            for e in self.events
            if e.kind is EventKind.SAY
        ]


def run_episode(
    collaboration: Collaboration,
    policy: RobotPolicy,
    seed: int,
    *,
    log: IO[str] | None = None,
    on_turn: Callable[[Observation, RobotAction | None, list[Event]], None] | None = None,
    meter: Meter | None = None,
    recorder: EpisodeRecorder | None = None,
) -> EpisodeResult:
    """Play one episode to its end.

    Args:
        collaboration: The world and the simulated human.
        policy: The robot.
        seed: The episode's seed: the same seed gives the same episode.
        log: A text file to append one JSON record per turn to, flushed each turn.
        on_turn: Called after each turn with the observation, the action and its events
            (for printing or rendering as the episode goes).
        meter: Counts the episode's language-model use (``llm_calls``, ``llm_tokens``...
            in the summary; 0 without one).
        recorder: Records each turn as it happens (the caller closes it).
    """
    if meter is not None:
        meter.reset()
    observation = collaboration.reset(seed)
    policy.reset(
        collaboration.task, np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
    )
    if log is not None:
        _write(
            log, {"turn": 0, "seed": seed, "events": [e.to_json() for e in collaboration.events]}
        )
    if recorder is not None:
        recorder.start(seed, collaboration.events, observation.state)
    if on_turn is not None:
        on_turn(observation, None, list(collaboration.events))
    seen = len(collaboration.events)
    while not collaboration.finished:
        action = policy.act(observation)
        observation = collaboration.step(action)
        new = collaboration.events[seen:]
        seen = len(collaboration.events)
        if log is not None:
            record: dict[str, Any] = {
                "turn": observation.turn,
                "time_s": round(observation.time_s, 3),
                "events": [e.to_json() for e in new],
                "next_step": observation.next_step + 1,
                "state": {
                    "robot": observation.state.robot,
                    "human": observation.state.human,
                    "done_by": "".join(a.value if a else "." for a in observation.done_by),
                },
                **policy.report().to_json(),
            }
            _write(log, record)
        if recorder is not None:
            recorder.turn(observation, action, new, policy.report())
        if on_turn is not None:
            on_turn(observation, action, new)
    summary = collaboration.summary()
    summary["faults"] = policy.report().faults
    summary["seed"] = seed
    summary.update(meter.summary() if meter is not None else {"llm_calls": 0, "llm_tokens": 0})
    if log is not None:
        _write(log, {"summary": summary})
    if recorder is not None:
        recorder.finish(summary)
    return EpisodeResult(summary, tuple(collaboration.events))


def _write(log: IO[str], record: dict[str, Any]) -> None:
    log.write(json.dumps(record, separators=(",", ":")) + "\n")
    log.flush()
