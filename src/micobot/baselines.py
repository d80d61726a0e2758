"""The baselines' own policies: a fixed or random allocation, and the pure-LLM allocator.

The paper's other comparisons are MICoBot's ablations (:mod:`micobot.robot` with an
option set) and the RL baseline (:mod:`micobot.rl`); :mod:`micobot.methods` names them all.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from micobot.agent import Agent
from micobot.allocation import human_run
from micobot.dialog.phrasing import TemplateGeneration
from micobot.engines import Engines
from micobot.errors import LanguageModelError
from micobot.executors import VerbalExecutor
from micobot.interaction import Move, Observation, RobotAction, TurnReport
from micobot.llm.allocator import LLMAllocator
from micobot.program.api import Decision
from micobot.task import Task


class FixedAllocationPolicy:
    """Follows an allocation it draws itself: does its steps, asks plainly for the others.

    ``human_step(step, rng)`` says whether a step is the human's. It is drawn once per step
    (RECB: with MICoBot's human share ``p_c``; B2: the steps the robot cannot do), or anew
    every turn with ``redraw`` (the paper's random agent: either agent, 50% each).
    """

    def __init__(
        self,
        task: Task,
        human_step: Callable[[int, np.random.Generator], bool],
        *,
        redraw: bool = False,
    ) -> None:
        self.task, self.human_step, self.redraw = task, human_step, redraw
        self._rng = np.random.default_rng(0)
        self._mine: dict[int, bool] = {}
        self.words = TemplateGeneration(task)  # one name per thing per episode

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng, self._mine = rng, {}
        self.words.reset()

    def act(self, observation: Observation) -> RobotAction:
        nxt = observation.next_step
        if observation.human_utterance is not None:  # take up the person's names
            self.words.naming.hear(observation.human_utterance.text)
        if nxt >= len(self.task.steps):
            return RobotAction.wait()
        if self.redraw or nxt not in self._mine:
            self._mine[nxt] = not self.human_step(nxt, self._rng)
        if self._mine[nxt]:
            return RobotAction.do(nxt)
        text = self.words.line(Move.ASK, (), (nxt,), self._rng)
        return RobotAction.say(Move.ASK, text, human_steps=(nxt,))

    def report(self) -> TurnReport:
        return TurnReport()


class LLMAllocationPolicy:
    """The pure-LLM baseline: each turn a language model allocates the remaining steps
    (:class:`~micobot.llm.allocator.LLMAllocator`); the robot does the next step if it is
    R's, and otherwise asks plainly for the human's run of steps within its abstract step.

    A turn the model gives no valid allocation keeps the previous one; with none, the
    robot takes every step it can do (counted as a fall-back). Its words are the engines'
    (templates, or the model's with ``--nlg llm``).
    """

    def __init__(self, task: Task, engines: Engines) -> None:
        self.task, self.engines = task, engines
        self.allocator = LLMAllocator(task, engines.client)
        self.words = VerbalExecutor(engines.generation(task))
        self._rng = np.random.default_rng(0)
        self._dialog: list[tuple[str, str]] = []
        self._plan: dict[int, Agent] = {}

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng, self._dialog, self._plan = rng, [], {}
        self.words.reset()

    def act(self, observation: Observation) -> RobotAction:
        task, nxt = self.task, observation.next_step
        if observation.human_utterance is not None:
            self._dialog.append(("human", observation.human_utterance.text))
        if nxt >= len(task.steps):
            return RobotAction.wait()
        try:
            agents = self.allocator.allocate(observation.state, nxt, self._dialog)
            self._plan = dict(zip(range(nxt, len(task.steps)), agents, strict=True))
        except LanguageModelError as exc:
            self.engines.client.usage.fallback(self.allocator.part, str(exc))
            for s in range(nxt, len(task.steps)):
                can = task.steps[s].robot.success > 0
                self._plan.setdefault(s, Agent.ROBOT if can else Agent.HUMAN)
        if self._plan[nxt] is Agent.ROBOT:
            return RobotAction.do(nxt)
        agents = [self._plan[s] for s in range(nxt, len(task.steps))]
        run = human_run(task, agents, nxt, hierarchy=True)
        ask = Decision(Move.ASK, human_steps=run)
        action = self.words.execute(ask, nxt, self._rng, dialog=self._dialog)
        assert action.utterance is not None
        self._dialog.append(("robot", action.utterance.text))
        return action

    def report(self) -> TurnReport:
        nxt = min(self._plan, default=0)
        plan = "".join(self._plan[s].value for s in sorted(self._plan) if s >= nxt)
        return TurnReport(allocation=plan)
