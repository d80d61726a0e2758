"""L2, the planner: one turn of MICoBot's decision (paper, Sec. IV-B and Fig. 4).

Each turn: understand what the human said (if anything); update p_H; have the
meta-planner write the turn's Program and run its allocation code in the sandbox, which
adds constraints; solve Eq. 1 under all constraints (relaxing the newest when infeasible);
run its action-selection code in the sandbox, which picks the next action. A faulty program
is handled by the meta-planner's fault recovery. The planner knows protocols, not engines:
it is handed its parser, estimator, meta-planner, sandbox and Q-functions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

from micobot.agent import Agent
from micobot.allocation import Allocator, Plan, human_run
from micobot.constraints import Assign, ConstraintSet
from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import Parse
from micobot.errors import MicobotError
from micobot.helpfulness import HelpfulnessEstimator
from micobot.interaction import Move, TurnReport
from micobot.program.api import (
    ALLOCATION_API,
    SELECTION_API,
    Decision,
    Program,
    constraints_from_calls,
    decision_from_calls,
    selection_inputs,
)
from micobot.program.metaplanner import (
    Context,
    FaultLog,
    MetaPlanner,
    ProgramRunner,
    run_with_recovery,
)
from micobot.program.sandbox import Call
from micobot.task import Task
from micobot.world import WorldState


class Initiative(StrEnum):
    """Who may take the initiative in dialog (the paper's R-init and H-init ablations)."""

    MIXED = "mixed"  # either side
    ROBOT = "robot"  # the person's initiatives are not taken up
    HUMAN = "human"  # the robot never initiates dialog


class Understanding(Protocol):
    """Language understanding (the offline parser, or a language model)."""

    def parse(self, text: str, *, pending: tuple[int, ...] = (), next_step: int = 0) -> Parse: ...


@dataclass
class TurnRecord:
    """What the planner decided in one turn, for the log."""

    heard: Parse | None
    p_help: float
    plan: Plan
    decision: Decision
    program: Program


@dataclass
class _Dialog:
    pending: tuple[int, ...] = ()
    proposal: tuple[tuple[int, ...], tuple[int, ...]] | None = None
    refused: set[int] = field(default_factory=set)
    explained: set[int] = field(default_factory=set)
    split_offered: set[int] = field(default_factory=set)  # abstract steps
    committed_at: int | None = None  # the turn whose words last committed anyone
    last_request: tuple[Move, tuple[int, ...], tuple[int, ...]] | None = None
    repeats: int = 0  # times running the last request was made again, nothing new
    request_step: int = -1  # the plan's next step when it was made


class MicobotPlanner:
    """MICoBot's L2 planner.

    Args:
        allocator: Eq. 1 for the task (with its Q-functions).
        parser: Language understanding.
        estimator: p_H.
        meta: The meta-planner (L1).
        runner: The sandbox every program runs in.
        fallback_meta: Writes the turn's program when ``meta`` cannot (the offline
            meta-planner behind a language model's).
        alpha: The human-effort factor.
        hierarchy: Talk in abstract steps and bundle them (the plan hierarchy).
        initiative: Who may take the initiative.
    """

    def __init__(
        self,
        allocator: Allocator,
        parser: Understanding,
        estimator: HelpfulnessEstimator,
        meta: MetaPlanner,
        runner: ProgramRunner,
        *,
        alpha: float,
        hierarchy: bool = True,
        initiative: Initiative = Initiative.MIXED,
        fallback_meta: MetaPlanner | None = None,
    ) -> None:
        self.allocator, self.parser, self.estimator = allocator, parser, estimator
        self.meta, self.runner, self.fallback_meta = meta, runner, fallback_meta
        self.task = allocator.world.task
        self.alpha, self.hierarchy = alpha, hierarchy
        self.initiative = Initiative(initiative)
        self.reset()

    def reset(self) -> None:
        self.estimator.reset()
        self.constraints = ConstraintSet.for_task(self.task, hierarchy=self.hierarchy)
        self.dialog = _Dialog()
        self.faults = FaultLog()
        self.last_good: Program | None = None
        self.turns = 0
        self.record: TurnRecord | None = None
        self.answers: list[bool] = []  # the person's accept (True) / refuse answers so far
        self.against_rate: list[tuple[float, float]] = []  # (p_H, acceptance rate so far)

    def turn(
        self, text: str | None, state: WorldState, next_step: int, last_doer: Agent | None
    ) -> Decision:
        """Decide the robot's next action after the human said ``text`` (``None``: silence)."""
        self.turns += 1
        d = self.dialog
        heard = self.parser.parse(text, pending=d.pending, next_step=next_step) if text else None
        if heard is not None and heard.retracts:
            self._take_back(next_step)
        d = self.dialog
        # Something new: a step done, or words that commit someone. Anything else (a
        # refusal, a question, small talk, a line not understood) leaves the request as it
        # was, so asking again is a repeat.
        news = heard is not None and heard.act in (
            HumanAct.ACCEPT,
            HumanAct.VOLUNTEER,
            HumanAct.REQUEST_ROBOT,
            HumanAct.PROPOSE_SPLIT,
        )
        if next_step != d.request_step or news:
            d.last_request, d.repeats = None, 0
        if heard is not None:
            answered = bool(d.pending)
            self.estimator.observe(
                heard.act, heard.sentiment, answered_request=answered, text=text or ""
            )
            if answered and heard.act in (HumanAct.ACCEPT, HumanAct.REJECT):
                self.answers.append(heard.act is HumanAct.ACCEPT)
                # The paper's reference for p_H: the share of requests accepted so far.
                rate = sum(self.answers) / len(self.answers)
                self.against_rate.append((self.estimator.p_help, rate))
            if answered and heard.act is HumanAct.REJECT:
                # the part a refusal names ("the wheels are too heavy for me"), or all of it
                named = set(heard.human_steps) | set(heard.robot_steps)
                d.refused.update(named & set(d.pending) or d.pending)
            elif answered and heard.act is HumanAct.INFORM:
                d.refused.update(d.pending)
        if (
            self.initiative is Initiative.ROBOT
            and heard is not None
            and heard.act
            in (
                HumanAct.VOLUNTEER,
                HumanAct.REQUEST_ROBOT,
                HumanAct.PROPOSE_SPLIT,
            )
        ):
            heard = Parse(HumanAct.OTHER, sentiment=heard.sentiment)  # R-init: not taken up
        context = Context(
            self.task,
            heard,
            d.pending,
            d.proposal,
            text if heard else None,
            next_step=next_step,
            state=state,
        )
        p_help = self.estimator.p_help

        def run(program: Program) -> tuple[ConstraintSet, Plan, Decision]:
            heard_data = None
            if context.heard is not None:
                heard_data = {
                    "act": context.heard.act.value,
                    "robot_steps": [s + 1 for s in context.heard.robot_steps],
                    "human_steps": [s + 1 for s in context.heard.human_steps],
                }
            calls: list[Call] = []
            if program.allocation.strip():  # an empty program makes no calls: skip the trip
                inputs = {"heard": heard_data, "next_step": next_step + 1}
                calls = self.runner.run(program.allocation, inputs, ALLOCATION_API)
            new, unties = constraints_from_calls(calls, self.task, self.turns)
            constraints = self.constraints
            for u in unties:
                constraints = constraints.untie(self.task.bundles[u.abstract])
            for c in new:
                constraints = constraints.add(c)
            plan = self.allocator.allocate(
                state,
                alpha=self.alpha,
                p_help=p_help,
                constraints=constraints,
                first=next_step,
                last_doer=last_doer,
            )
            if plan.relaxed:  # given up once (and said so), not re-examined every turn
                constraints = ConstraintSet(c for c in constraints if c not in plan.relaxed)
            abstract = (
                self.task.steps[next_step].abstract if next_step < len(self.task.steps) else -1
            )
            inputs = selection_inputs(
                task=self.task,
                next_step=next_step,
                allocation=plan.allocation,
                infeasible=plan.infeasible_for_robot,
                heard=heard_data,
                pending=d.pending,
                refused=sorted(d.refused),
                explained=sorted(d.explained),
                relaxed=[str(c) for c in plan.relaxed],
                p_help=p_help,
                initiative=self.initiative.value,
                hierarchy=self.hierarchy,
                split_offered=abstract in d.split_offered,
                last_request=d.last_request[1] if d.last_request else (),
                repeats=d.repeats,
                promised=[
                    c.step
                    for c in constraints
                    if isinstance(c, Assign) and c.agent is Agent.HUMAN and c.step >= next_step
                ],
            )
            decision = decision_from_calls(
                self.runner.run(program.selection, inputs, SELECTION_API), self.task
            )
            return constraints, plan, decision

        try:
            program, outcome = run_with_recovery(
                self.meta,
                context,
                run,
                self.last_good,
                self.faults,
                fallback=self.fallback_meta,
            )
        except MicobotError as exc:
            # Not even the last good program ran (the sandbox itself is down, say): never
            # fatal. Follow Eq. 1 under the constraints so far: act, or ask for help.
            self.faults.add(f"no program ran ({exc}); fell back to the plan")

            def eq1() -> Plan:
                return self.allocator.allocate(
                    state,
                    alpha=self.alpha,
                    p_help=p_help,
                    constraints=self.constraints,
                    first=next_step,
                    last_doer=last_doer,
                )

            try:
                plan = eq1()
            except MicobotError as too_much:  # the constraints themselves: keep the plan's own
                self.faults.add(f"the constraints so far cannot be solved ({too_much}); dropped")
                self.constraints = ConstraintSet.for_task(self.task, hierarchy=self.hierarchy)
                plan = eq1()
            decision = _fallback(plan, self.task, next_step, self.hierarchy)
            self._remember(decision, heard, next_step)
            self.record = TurnRecord(heard, p_help, plan, decision, Program("", ""))
            return decision
        constraints, plan, decision = outcome
        self.constraints, self.last_good = constraints, program
        self._remember(decision, heard, next_step)
        self.record = TurnRecord(heard, p_help, plan, decision, program)
        return decision

    def release(self, step: int) -> None:
        """Let Eq. 1 reconsider who does ``step`` on its own: the robot has failed at it more
        than once, so neither the words that gave it to the robot nor its abstract step's
        bundle bind it any more (the robot may now ask for this one step alone)."""
        kept = ConstraintSet(
            c for c in self.constraints if not (isinstance(c, Assign) and c.step == step)
        ).untie([step])
        if len(kept) != len(self.constraints):
            self.constraints = kept
            self.faults.note(f"step {step + 1}: failed again, so who does it is open again")

    def _take_back(self, next_step: int) -> None:
        """Drop what the person's last commitment added, for steps not yet done ("No, that's
        not what I said")."""
        said = self.dialog.committed_at
        if said is None:
            return
        self.constraints = ConstraintSet(
            c
            for c in self.constraints
            if getattr(c, "said_at", None) != said or getattr(c, "step", next_step) < next_step
        )
        self.dialog.committed_at = None
        self.faults.note(f"took back what was understood at turn {said}")

    def _remember(self, decision: Decision, heard: Parse | None, next_step: int) -> None:
        d = self.dialog
        if heard is not None and heard.act in (
            HumanAct.ACCEPT,
            HumanAct.VOLUNTEER,
            HumanAct.PROPOSE_SPLIT,
            HumanAct.REQUEST_ROBOT,
        ):
            d.committed_at = self.turns
        if heard is not None and heard.act in (HumanAct.ACCEPT, HumanAct.REJECT):
            d.pending, d.proposal = (), None
        move = decision.move
        if move.spec.asks:
            request = (move, decision.human_steps, decision.robot_steps)
            d.repeats = d.repeats + 1 if request == d.last_request else 0
            d.last_request, d.request_step = request, next_step
            d.pending = decision.human_steps
            d.proposal = (
                (decision.robot_steps, decision.human_steps) if move is Move.PROPOSE_SPLIT else None
            )
            if move is Move.EXPLAIN:
                d.explained.update(decision.human_steps)
            if move is Move.PROPOSE_SPLIT:
                d.split_offered.update(self.task.steps[s].abstract for s in decision.human_steps)
        elif move not in (Move.WAIT, Move.ANSWER):  # done a step, or answered an offer
            d.pending, d.proposal = (), None

    def report(self) -> TurnReport:
        """The turn as the log records it."""
        plan = self.record.plan if self.record else None
        heard = self.record.heard if self.record else None
        return TurnReport(
            p_help=round(self.estimator.p_help, 4),
            allocation="".join(a.value for a in plan.allocation) if plan else "",
            allocation_from=plan.steps[0].step.index + 1 if plan and plan.steps else None,
            relaxed=tuple(str(c) for c in plan.relaxed) if plan else (),
            faults=self.faults.faults,
            fault_messages=tuple(self.faults.messages[-5:]),
            heard=heard.to_json() if heard else None,
        )


def _fallback(plan: Plan, task: Task, next_step: int, hierarchy: bool) -> Decision:
    """The decision when no program can run: do the robot's step, or ask for the human's."""
    if not plan.steps or plan.allocation[0] is Agent.ROBOT:
        return Decision(Move.DO_NEXT)
    run = human_run(task, plan.allocation, next_step, hierarchy=hierarchy)
    return Decision(Move.ASK, human_steps=run or (next_step,))
