"""The robot: MICoBot's three levels assembled, and the plain policy it is compared with.

:class:`MicobotPolicy` is MICoBot: the meta-planner (L1) writes each turn's program, the
planner (L2) runs it and solves Eq. 1, and the verbal and physical executors (L3) act.
It understands the person's words with its own parser, never the simulated person's act,
so the same policy plays with a simulated person (:mod:`micobot.sim`), a person at a
terminal (``micobot chat``) or in the browser (``micobot serve``).

:class:`AskForHelpPolicy` is the first, plain policy: follow Eq. 1's allocation, do the
robot's steps, ask for help on the human's with a template, and replan after every
answer. It does not negotiate (no explanations, no splits of its own). It reads the
dialog act the simulated human attaches to each line (an oracle understanding).

Both meet :class:`~micobot.interaction.RobotPolicy`.
"""

from __future__ import annotations

import numpy as np

from micobot.agent import Agent
from micobot.allocation import Allocator, Plan, human_run
from micobot.constraints import Assign, ConstraintSet
from micobot.dialog.acts import HumanAct, Utterance
from micobot.dialog.phrasing import (
    Generation,
    TemplateGeneration,
    choose,
    describe_steps,
    fill,
    templates,
)
from micobot.dialog.understanding import OfflineParser
from micobot.executors import VerbalExecutor
from micobot.helpfulness import BetaSentimentHelpfulness, FixedHelpfulness, HelpfulnessEstimator
from micobot.interaction import (
    Move,
    Observation,
    RobotAction,
    RobotPolicy,
    StepResult,
    TurnReport,
)
from micobot.planner import Initiative, MicobotPlanner, Understanding
from micobot.program.api import Decision
from micobot.program.metaplanner import MetaPlanner, OfflineMetaPlanner, ProgramRunner
from micobot.qfunctions import ExperiencedRobotQ, HumanQ, QFunction
from micobot.robotq import robot_q
from micobot.task import Task
from micobot.world import shared_world

__all__ = ["AskForHelpPolicy", "MicobotPolicy", "RobotPolicy"]


class AskForHelpPolicy:
    """Do the robot's steps of the optimal allocation; ask for the human's.

    Args:
        task: The task.
        alpha: The human-effort factor (the task's by default).
        q_robot: The robot's Q-function (the task's shipped model, else the prior).
        hierarchy: Talk about and bundle abstract steps (the plan hierarchy).
        prior: Beta prior pseudo-counts (accepts, refusals) for p_H, which counts the
            person's accept and refuse acts (no sentiment: it reads the acts, not words).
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
        self.world = shared_world(task)
        self.alpha = alpha if alpha is not None else task.alpha
        self.allocator = Allocator(self.world, q_robot or robot_q(self.world), HumanQ(self.world))
        self.hierarchy = hierarchy
        self.estimator = BetaSentimentHelpfulness(prior, sentiment_weight=0.0, offer_weight=0.0)
        self.words = VerbalExecutor(TemplateGeneration(task))
        self.reset(task, np.random.default_rng(0))

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng = rng
        self.words.reset()
        self.estimator.reset()
        self.constraints = ConstraintSet.for_task(task, hierarchy=self.hierarchy)
        self.plan: Plan | None = None
        self._said = 0

    @property
    def p_help(self) -> float:
        return self.estimator.p_help

    def report(self) -> TurnReport:
        plan = self.plan
        return TurnReport(
            p_help=round(self.p_help, 4),
            allocation="".join(a.value for a in plan.allocation) if plan else "",
            relaxed=tuple(str(c) for c in plan.relaxed) if plan else (),
        )

    def act(self, observation: Observation) -> RobotAction:
        heard = observation.human_utterance
        if heard is not None:
            self._understand(heard)
        if observation.next_step >= len(self.task.steps):
            return RobotAction.wait()
        self.plan = self.allocator.allocate(
            observation.state,
            alpha=self.alpha,
            p_help=self.p_help,
            constraints=self.constraints,
            first=observation.next_step,
            last_doer=observation.last_doer,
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
        ask = Decision(Move.ASK, human_steps=self._human_run(nxt))
        return self.words.execute(ask, nxt, self._rng)

    def _human_run(self, first: int) -> tuple[int, ...]:
        """The human's steps from ``first`` on, within its abstract step (or just it)."""
        assert self.plan is not None
        run = human_run(self.task, self.plan.allocation, first, hierarchy=self.hierarchy)
        return run or (first,)

    def _understand(self, heard: Utterance) -> None:
        said_at = self._said = self._said + 1
        assert isinstance(heard.act, HumanAct), "the person's line carries a human act"
        self.estimator.observe(heard.act, 0.0, answered_request=True)
        if heard.act is HumanAct.ACCEPT:
            for s in heard.human_steps:
                self.constraints = self.constraints.add(Assign(s, Agent.HUMAN, said_at))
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
        # The plain policy names the person's own steps when it thanks them, which costs a
        # draw that the template engine's thank-you does not make: its words are its own.
        if cannot:
            line = self._line(Move.REJECT, (), steps)
            return RobotAction.say(Move.REJECT, line, human_steps=tuple(cannot))
        line = self._line(Move.ACCEPT, heard.robot_steps, steps)
        return RobotAction.say(Move.ACCEPT, line, robot_steps=heard.robot_steps)

    def _line(self, move: Move, robot_steps: tuple[int, ...], steps: str) -> str:
        key = move.spec.template_for(robot_steps)
        return fill(choose(templates("robot")[key], self._rng), steps=steps)


class MicobotPolicy:
    """MICoBot: the meta-planner (L1), the planner (L2) and the verbal executor (L3).

    It understands the human's words with its parser, not the simulated human's act.

    Args:
        task: The task.
        runner: Runs the programs (by default a
            :class:`~micobot.program.trust.TrustedRunner` of its own: the offline
            meta-planner's programs in process, any other in a sandbox worker process,
            started when first needed; every program in the worker when ``meta`` is given
            or ``MICOBOT_SANDBOX_ALL=1``).
        alpha: The human-effort factor (the task's by default).
        q_robot: The robot's Q-function (the task's shipped model, else the prior).
        hierarchy: Talk in abstract steps (the plan hierarchy).
        initiative: Mixed, robot-only (R-init) or human-only (H-init).
        fixed_p_help: Keep p_H at this value (the "w/o p_H" ablation).
        parser: Language understanding (the offline parser by default).
        estimator: p_H (the offline Beta–sentiment estimator by default).
        meta: The meta-planner (the offline one by default; the offline one is then also
            the fall-back for a turn no program of ``meta``'s runs).
        generation: The robot's words (templates by default).
        fallback_meta: Writes a turn's program when ``meta``'s fail (the offline
            meta-planner when ``meta`` is given).
        learn: Correct Q_R by the robot's own successes and failures within the episode
            (:class:`~micobot.qfunctions.ExperiencedRobotQ`); ``False`` keeps the paper's
            fixed Q_R.
    """

    def __init__(
        self,
        task: Task,
        *,
        runner: ProgramRunner | None = None,
        alpha: float | None = None,
        q_robot: QFunction | None = None,
        hierarchy: bool = True,
        initiative: Initiative = Initiative.MIXED,
        fixed_p_help: float | None = None,
        parser: Understanding | None = None,
        estimator: HelpfulnessEstimator | None = None,
        meta: MetaPlanner | None = None,
        generation: Generation | None = None,
        fallback_meta: MetaPlanner | None = None,
        learn: bool = True,
    ) -> None:
        from micobot.program.trust import program_runner  # a worker starts on first use

        self.task = task
        world = shared_world(task)
        if fixed_p_help is not None:
            estimator = FixedHelpfulness(fixed_p_help)
        offline_meta = OfflineMetaPlanner()
        q_robot = q_robot or robot_q(world)
        self.experience = ExperiencedRobotQ(q_robot, task.timeout_s) if learn else None
        self.planner = MicobotPlanner(
            Allocator(world, self.experience or q_robot, HumanQ(world)),
            parser or OfflineParser(task),
            estimator or BetaSentimentHelpfulness(),
            meta or offline_meta,
            runner or program_runner(offline_meta=meta is None),
            alpha=alpha if alpha is not None else task.alpha,
            hierarchy=hierarchy,
            initiative=initiative,
            fallback_meta=fallback_meta or (offline_meta if meta is not None else None),
        )
        self.words = VerbalExecutor(generation or TemplateGeneration(task))
        self._rng = np.random.default_rng(0)
        self._dialog: list[tuple[str, str]] = []
        self._tried: int | None = None  # the step the robot last attempted

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng = rng
        self._dialog = []
        self._tried = None
        self.words.reset()
        self.planner.reset()
        if self.experience is not None:
            self.experience.reset()

    @property
    def p_help(self) -> float:
        return self.planner.estimator.p_help

    def report(self) -> TurnReport:
        return self.planner.report()

    def act(self, observation: Observation) -> RobotAction:
        self._learn(observation)
        if observation.next_step >= len(self.task.steps):
            return RobotAction.wait()
        heard = observation.human_utterance
        if heard is not None:
            self._dialog = [*self._dialog[-7:], ("human", heard.text)]
        decision = self.planner.turn(
            heard.text if heard else None,
            observation.state,
            observation.next_step,
            observation.last_doer,
        )
        action = self.words.execute(decision, observation.next_step, self._rng, dialog=self._dialog)
        if action.utterance is not None:
            self._dialog = [*self._dialog[-7:], ("robot", action.utterance.text)]
        self._tried = action.step if action.move is Move.DO_NEXT else None
        return action

    def _learn(self, observation: Observation) -> None:
        """Count how the robot's last attempt went (an operator's block is no attempt)."""
        tried, self._tried = self._tried, None
        result = observation.last_result
        if self.experience is None or tried is None:
            return
        if result in (StepResult.SUCCESS, StepResult.FAILURE):
            step = self.task.steps[tried]
            self.experience.observe(step, result is StepResult.SUCCESS)
            if result is StepResult.FAILURE and self.experience.attempts[tried][1] >= 2:
                self.planner.release(tried)
