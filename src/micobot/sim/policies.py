"""Robot policies for the simulation, and the protocol every policy meets.

:class:`AskForHelpPolicy` is the first, plain policy: follow Eq. 1's allocation, do the
robot's steps, ask for help on the human's with a template, and replan after every
answer. It does not negotiate (no explanations, no splits of its own). It reads the
dialog act the simulated human attaches to each line (an oracle understanding); the
dialog stack replaces it with a policy that negotiates and understands the words.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from micobot.agent import Agent
from micobot.allocation import Allocator, Plan, human_run
from micobot.constraints import Assign, ConstraintSet
from micobot.dialog.acts import HumanAct, RobotAct, Utterance
from micobot.dialog.phrasing import (
    Generation,
    TemplateGeneration,
    choose,
    describe_steps,
    fill,
    templates,
)
from micobot.dialog.understanding import OfflineParser
from micobot.helpfulness import BetaSentimentHelpfulness, FixedHelpfulness, HelpfulnessEstimator
from micobot.planner import MicobotPlanner, Understanding
from micobot.program.api import Decision
from micobot.program.metaplanner import MetaPlanner, OfflineMetaPlanner, ProgramRunner
from micobot.qfunctions import HumanQ, QFunction
from micobot.robotq import robot_q
from micobot.sim.collaboration import Observation, RobotAction
from micobot.task import Task
from micobot.world import World


class RobotPolicy(Protocol):
    """Chooses the robot's action each environment step."""

    def reset(self, task: Task, rng: np.random.Generator) -> None: ...

    def act(self, observation: Observation) -> RobotAction: ...

    def annotations(self) -> dict[str, object]:
        """What the log records of the policy's state (p_H, allocation, ...)."""
        ...


class AskForHelpPolicy:
    """Do the robot's steps of the optimal allocation; ask for the human's.

    Args:
        task: The task.
        alpha: The human-effort factor (the task's by default).
        q_robot: The robot's Q-function (the task's shipped model, else the prior).
        hierarchy: Talk about and bundle abstract steps (the plan hierarchy).
        prior: Beta prior pseudo-counts (accepts, refusals) for p_H.
    """

    def __init__(
        self,
        task: Task,
        *,
        alpha: float | None = None,
        q_robot: QFunction | None = None,
        hierarchy: bool = True,
        prior: tuple[float, float] = (1.0, 1.0),
    ) -> None:
        self.task = task
        self.world = World(task)
        self.alpha = alpha if alpha is not None else task.alpha
        self.allocator = Allocator(self.world, q_robot or robot_q(self.world), HumanQ(self.world))
        self.hierarchy = hierarchy
        self.prior = prior
        self.reset(task, np.random.default_rng(0))

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng = rng
        self.accepts, self.refusals = self.prior
        self.constraints = ConstraintSet.for_task(task, hierarchy=self.hierarchy)
        self.plan: Plan | None = None
        self._said = 0

    @property
    def p_help(self) -> float:
        return float(np.clip(self.accepts / (self.accepts + self.refusals), 0.02, 0.98))

    def annotations(self) -> dict[str, object]:
        return {
            "p_help": round(self.p_help, 4),
            "allocation": "".join(a.value for a in self.plan.allocation) if self.plan else "",
            "relaxed": [str(c) for c in self.plan.relaxed] if self.plan else [],
        }

    def act(self, observation: Observation) -> RobotAction:
        heard = observation.human_utterance
        if heard is not None:
            self._understand(heard)
        if observation.next_step >= len(self.task.steps):
            return RobotAction.wait()
        last_doer = (
            observation.done_by[observation.next_step - 1] if observation.next_step else None
        )
        self.plan = self.allocator.allocate(
            observation.state,
            alpha=self.alpha,
            p_help=self.p_help,
            constraints=self.constraints,
            first=observation.next_step,
            last_doer=last_doer,
        )
        if heard is not None and heard.act in (
            HumanAct.REQUEST_ROBOT,
            HumanAct.VOLUNTEER,
            HumanAct.PROPOSE_SPLIT,
        ):
            return self._respond(heard)
        nxt = observation.next_step
        if self.plan.allocation[0] is Agent.ROBOT:
            return RobotAction.do(nxt)
        ask = self._human_run(nxt)
        line = self._line(
            RobotAct.ASK_FOR_HELP.value, steps=describe_steps(self.task, ask, self._rng)
        )
        return RobotAction.say(RobotAct.ASK_FOR_HELP, line, human_steps=ask)

    def _human_run(self, first: int) -> tuple[int, ...]:
        """The human's steps from ``first`` on, within its abstract step (or just it)."""
        assert self.plan is not None
        run = human_run(self.task, self.plan.allocation, first, hierarchy=self.hierarchy)
        return run or (first,)

    def _understand(self, heard: Utterance) -> None:
        said_at = self._said = self._said + 1
        if heard.act is HumanAct.ACCEPT:
            self.accepts += 1
            for s in heard.human_steps:
                self.constraints = self.constraints.add(Assign(s, Agent.HUMAN, said_at))
        elif heard.act is HumanAct.REJECT:
            self.refusals += 1
        elif heard.act in (HumanAct.VOLUNTEER, HumanAct.REQUEST_ROBOT, HumanAct.PROPOSE_SPLIT):
            if heard.act is HumanAct.PROPOSE_SPLIT:
                self.constraints = self.constraints.untie([*heard.robot_steps, *heard.human_steps])
            for s in heard.robot_steps:
                self.constraints = self.constraints.add(Assign(s, Agent.ROBOT, said_at))
            for s in heard.human_steps:
                self.constraints = self.constraints.add(Assign(s, Agent.HUMAN, said_at))

    def _respond(self, heard: Utterance) -> RobotAction:
        assert self.plan is not None
        cannot = [s for s in heard.robot_steps if s in self.plan.infeasible_for_robot]
        steps = describe_steps(
            self.task, cannot or heard.robot_steps or heard.human_steps, self._rng
        )
        if cannot:
            return RobotAction.say(
                RobotAct.RESPOND,
                self._line("respond_reject", steps=steps),
                human_steps=tuple(cannot),
                accept=False,
            )
        if heard.robot_steps:
            line = self._line("respond_accept", steps=steps)
        else:
            line = self._line("respond_thanks")
        return RobotAction.say(RobotAct.RESPOND, line, robot_steps=heard.robot_steps, accept=True)

    def _line(self, key: str, **slots: str) -> str:
        return fill(choose(templates("robot")[key], self._rng), **slots)


class MicobotPolicy:
    """MICoBot: the meta-planner (L1), the planner (L2) and the verbal executor (L3).

    It understands the human's words with its parser, not the simulated human's act.

    Args:
        task: The task.
        runner: The sandbox programs run in (a :class:`micobot.program.sandbox.Sandbox` by
            default, one worker process per policy).
        alpha: The human-effort factor (the task's by default).
        q_robot: The robot's Q-function (the task's shipped model, else the prior).
        hierarchy: Talk in abstract steps (the plan hierarchy).
        initiative: ``mixed``, ``robot`` (R-init) or ``human`` (H-init).
        fixed_p_help: Keep p_H at this value (the "w/o p_H" ablation).
        parser: Language understanding (the offline parser by default).
        estimator: p_H (the offline Beta–sentiment estimator by default).
        meta: The meta-planner (the offline one by default; the offline one is then also
            the fall-back for a turn no program of ``meta``'s runs).
        generation: The robot's words (templates by default).
        fallback_meta: Writes a turn's program when ``meta``'s fail (the offline
            meta-planner when ``meta`` is given).
    """

    def __init__(
        self,
        task: Task,
        *,
        runner: ProgramRunner | None = None,
        alpha: float | None = None,
        q_robot: QFunction | None = None,
        hierarchy: bool = True,
        initiative: str = "mixed",
        fixed_p_help: float | None = None,
        parser: Understanding | None = None,
        estimator: HelpfulnessEstimator | None = None,
        meta: MetaPlanner | None = None,
        generation: Generation | None = None,
        fallback_meta: MetaPlanner | None = None,
    ) -> None:
        from micobot.program.sandbox import Sandbox

        self.task = task
        world = World(task)
        if fixed_p_help is not None:
            estimator = FixedHelpfulness(fixed_p_help)
        offline_meta = OfflineMetaPlanner()
        self.planner = MicobotPlanner(
            Allocator(world, q_robot or robot_q(world), HumanQ(world)),
            parser or OfflineParser(task),
            estimator or BetaSentimentHelpfulness(),
            meta or offline_meta,
            runner or Sandbox(),
            alpha=alpha if alpha is not None else task.alpha,
            hierarchy=hierarchy,
            initiative=initiative,
            fallback_meta=fallback_meta or (offline_meta if meta is not None else None),
        )
        self.generation = generation or TemplateGeneration(task)
        self._rng = np.random.default_rng(0)
        self._dialog: list[tuple[str, str]] = []

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng = rng
        self._dialog = []
        self.planner.reset()

    @property
    def p_help(self) -> float:
        return self.planner.estimator.p_help

    def annotations(self) -> dict[str, object]:
        return self.planner.annotations()

    def act(self, observation: Observation) -> RobotAction:
        if observation.next_step >= len(self.task.steps):
            return RobotAction.wait()
        heard = observation.human_utterance
        if heard is not None:
            self._dialog = [*self._dialog[-7:], ("human", heard.text)]
        last = observation.done_by[observation.next_step - 1] if observation.next_step else None
        decision = self.planner.turn(
            heard.text if heard else None, observation.state, observation.next_step, last
        )
        action = self._execute(decision, observation.next_step)
        if action.utterance is not None:
            self._dialog = [*self._dialog[-7:], ("robot", action.utterance.text)]
        return action

    def _execute(self, decision: Decision, next_step: int) -> RobotAction:
        """L3 for words: a verbal primitive becomes a grounded utterance."""
        robot, human = decision.robot_steps, decision.human_steps

        def line(key: str) -> str:
            return self.generation.line(key, robot, human, self._rng, dialog=self._dialog)

        if decision.kind == "do_next":
            return RobotAction.do(next_step)
        if decision.kind == "wait":
            return RobotAction.wait()
        if decision.kind in ("ask", "explain"):
            act = RobotAct.ASK_FOR_HELP if decision.kind == "ask" else RobotAct.EXPLAIN_INCAPABILITY
            return RobotAction.say(act, line(act.value), human_steps=human)
        if decision.kind == "propose_split":
            return RobotAction.say(
                RobotAct.PROPOSE_SPLIT, line("propose_split"), robot_steps=robot, human_steps=human
            )
        if decision.accept:
            key = "respond_accept" if robot else "respond_thanks"
            return RobotAction.say(RobotAct.RESPOND, line(key), robot_steps=robot, accept=True)
        return RobotAction.say(
            RobotAct.RESPOND, line("respond_reject"), human_steps=human, accept=False
        )
