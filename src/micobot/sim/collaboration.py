"""One collaborative episode: the robot acts, then the human answers and acts, turn by turn.

Description:
    The robot and a (simulated) human share a task's plan, done step by step in plan
    order. Each environment step the robot either performs the next step physically or
    says something (a verbal primitive); then, within the same step, the human sees what
    the robot did and said, may answer and commit to steps, and performs any committed
    step that is next in the plan. The human never fails a step it agreed to (the paper's
    assumption); the robot succeeds with the task's declared probability.

Observation:
    :class:`~micobot.interaction.Observation`: the symbolic state (with both agents'
    sites), which steps are done and by whom, the human's latest utterance (or none), the
    time.

Action:
    :class:`~micobot.interaction.RobotAction`: do the next step, say a verbal primitive with
    its text, or wait.

Termination (paper, Sec. V):
    ``success`` (every step done); ``irrecoverable_failure`` (a robot primitive failed in
    a way the task declares unrecoverable); ``infeasible_twice`` (the robot attempted a
    step it cannot do twice in a row); ``human_refused_twice`` (the human refused twice a
    step the robot cannot do). Truncation: ``max_steps`` after 4T environment steps.
    ``robot_lost``: the robot's driver went away (a robot over the protocol,
    ``docs/robot.md``).

Perception: a physical executor that perceives (:class:`~micobot.executors.WorldSensor`)
reports what it saw before each turn and after each of its actions; what it reports
(where agents and objects are, steps it saw the person do) overrides the forward model,
which fills in only what it does not report. A step seen done by the person is theirs:
it is done, the robot does not do it again.

Timing: robot travel is grid path length x seconds per cell (cell size / speed) plus the
step's manipulation seconds; a failed attempt costs the task's timeout, as in Q_R. Human
travel is the same on foot plus the step's stationary seconds. Speech takes
``speech_s_per_word`` seconds a word; waiting takes ``wait_s`` seconds.
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.dialog.phrasing import Naming
from micobot.errors import PreconditionError
from micobot.executors import (
    PhysicalExecutor,
    SimulatedSkills,
    Status,
    Voice,
    WorldReport,
    WorldSensor,
)
from micobot.interaction import (
    Event,
    EventKind,
    HumanTurn,
    HumanView,
    Move,
    Observation,
    RobotAction,
    SimulatedHuman,
    StepResult,
    Termination,
)
from micobot.sim.layout import GridLayout
from micobot.task import Task
from micobot.world import WorldState, shared_world


@dataclass
class _Counters:
    help_requests: int = 0
    requested: dict[int, list[bool]] = field(default_factory=dict)  # first step -> answers
    initiators: list[Speaker] = field(default_factory=list)
    refusals: dict[int, int] = field(default_factory=dict)
    infeasible_attempts_in_a_row: int = 0
    last_request: tuple[object, ...] | None = None  # (act, human steps, robot steps)
    repeat_requests: int = 0  # requests the same as the one before, nothing new
    repeats_in_a_row: int = 0
    most_repeats_in_a_row: int = 0
    # thing -> the robot's names for it (the agreed one: the task file's, or the one the
    # person last used); two or more is a switch the listener did not ask for
    names: dict[str, set[str]] = field(default_factory=dict)
    robot_timeouts: int = 0  # physical calls past their deadline (cancelled)
    robot_cancelled: int = 0  # physical calls the operator stopped in flight
    seen_done: set[int] = field(default_factory=set)  # steps a robot saw the person do
    seen_by_robot: int = 0  # of them, steps the robot's report made done
    # the steps the person's last line asked of the robot, until the robot's next move
    asked_of_robot: tuple[int, ...] = ()
    unanswered_parts: int = 0  # of those, steps the robot's next move neither took nor refused


class Collaboration:
    """The two-agent episode dynamics of one task (independent of any robot policy).

    Args:
        task: The task.
        layout: Its grid (see :func:`micobot.sim.layout.layout_task`).
        human: The simulated human.
        max_steps: Environment steps before truncation; ``4 * T`` by default (the paper).
        speech_s_per_word: Seconds it takes to say one word.
        wait_s: Seconds a robot's wait lasts.
        robot: The robot's physical executor (the capability table by default).
    """

    def __init__(
        self,
        task: Task,
        layout: GridLayout,
        human: SimulatedHuman,
        *,
        max_steps: int | None = None,
        speech_s_per_word: float = 0.35,
        wait_s: float = 5.0,
        robot: PhysicalExecutor | None = None,
    ) -> None:
        self.task, self.layout, self.human = task, layout, human
        self.robot: PhysicalExecutor = robot or SimulatedSkills(task)
        # asked once: a runtime protocol check costs about 25 µs, and _perceive runs
        # several times a turn (issue 19)
        self._voice = self.robot if isinstance(self.robot, Voice) else None
        self._sensor = self.robot if isinstance(self.robot, WorldSensor) else None
        self.world = shared_world(task)
        self.n_steps = len(task.steps)
        self.max_steps = max_steps if max_steps is not None else 4 * self.n_steps
        self.speech_s_per_word, self.wait_s = speech_s_per_word, wait_s
        self.robot_s_per_cell = layout.cell_m / task.robot_speed_m_s
        self.human_s_per_cell = layout.cell_m / task.human_speed_m_s
        self.infeasible = frozenset(s.index for s in task.steps if s.robot.success == 0.0)
        self.naming = Naming(task)  # to count the names the robot gives each thing
        self._clear(np.random.SeedSequence(0))  # ready to observe; reset() starts an episode

    # -- episode ------------------------------------------------------------------------

    def reset(self, seed: int) -> Observation:
        """Start a new episode; the same seed gives the same episode."""
        human_seq = self._clear(np.random.SeedSequence(seed))
        opening = self.human.reset(self.task, np.random.default_rng(human_seq))
        if opening is not None:
            self._hear(opening)
        self._perceive()
        return self.observe(None)

    def _clear(self, seq: np.random.SeedSequence) -> np.random.SeedSequence:
        """The state before the first turn; returns the human's seed sequence."""
        robot_seq, human_seq = seq.spawn(2)
        self.robot.reset(np.random.default_rng(robot_seq))
        self.state = self.world.initial_state()
        self.done_by: list[Agent | None] = [None] * self.n_steps
        self.next_step = 0
        self.committed: set[int] = set()
        self.turn = 0
        self.time_s = 0.0
        self.human_effort_s = 0.0
        self.robot_busy_s = 0.0
        self.events: list[Event] = []
        self.termination: Termination | None = None
        self.counters = _Counters()
        self.naming.reset()
        self._last_human: Utterance | None = None
        return human_seq

    @property
    def finished(self) -> bool:
        return self.termination is not None

    def observe(self, last_result: StepResult | None) -> Observation:
        return Observation(
            self.state,
            self.next_step,
            tuple(self.done_by),
            self._last_human,
            last_result,
            self.turn,
            self.time_s,
        )

    def step(self, action: RobotAction) -> Observation:
        """One environment step: the robot's action, then the human's answer and actions.

        Raises:
            RuntimeError: when the episode has already ended.
        """
        if self.finished:
            raise RuntimeError("the episode has ended: call reset()")
        self.turn += 1
        self._last_human = None
        if self._perceive():  # what arrived while the robot decided finished the task
            return self.observe(None)
        did: int | None = None
        succeeded: bool | None = None
        said: Utterance | None = None
        result: StepResult | None = None
        self._answered(action)
        if action.move is Move.DO_NEXT:
            result = self._robot_do(action.step)
            self._perceive()  # what the robot saw while it acted, before the person answers
            if result is not StepResult.INVALID:  # an attempt at a step not due: nothing to see
                did, succeeded = action.step, result is StepResult.SUCCESS
        elif action.utterance is not None:
            said = action.utterance
            self._robot_say(said, action.move)
            result = StepResult.SAID
        if action.move is Move.WAIT:
            self.time_s += self.wait_s
        if action.move is not Move.DO_NEXT:
            self.counters.infeasible_attempts_in_a_row = 0
        if not self.finished:
            view = HumanView(
                self.task,
                self.state,
                self.next_step,
                tuple(self.done_by),
                frozenset(self.committed),
                said,
                did,
                succeeded,
                self.turn,
            )
            answer = self.human.respond(view)
            if answer.utterance is not None:
                self._hear(answer.utterance)
                self._note_answer(said, answer)
            self.committed.update(s for s in answer.commits if s >= self.next_step)
            self._human_work()
        self._perceive()
        if not self.finished:
            if self.next_step >= self.n_steps:
                self.termination = Termination.SUCCESS
            elif self.turn >= self.max_steps:
                self.termination = Termination.MAX_STEPS
        return self.observe(result)

    # -- the robot ----------------------------------------------------------------------

    def _robot_do(self, step_index: int | None) -> StepResult:
        if step_index is None or step_index != self.next_step:
            seen = step_index is not None and self.done_by[step_index] is Agent.HUMAN
            why = "the person has done it" if seen else f"step {self.next_step + 1} is next"
            self._log(
                Speaker.ROBOT,
                EventKind.FAIL,
                f"cannot do step {'?' if step_index is None else step_index + 1}: {why}",
            )
            return StepResult.INVALID
        step = self.task.steps[step_index]
        route = self.world.route(self.state, step.primitive)
        cells = self._route_cells(self.state.robot, route)
        outcome = self.robot.execute(step, cells * self.robot_s_per_cell)
        what = str(step.primitive) + (f" ({outcome.note})" if outcome.note else "")
        if outcome.status is Status.LOST:
            self.time_s += outcome.seconds
            self._log(Speaker.ROBOT, EventKind.FAIL, what, step=step_index)
            self.termination = Termination.ROBOT_LOST
            return StepResult.FAILURE
        if outcome.status in (Status.BLOCKED, Status.CANCELLED):
            if outcome.status is Status.CANCELLED:
                self.counters.robot_cancelled += 1
                self.time_s += outcome.seconds
                self.robot_busy_s += outcome.seconds
            self._log(Speaker.ROBOT, EventKind.BLOCKED, what, step=step_index)
            self._overlay(outcome.changed)
            return StepResult.BLOCKED
        if outcome.status is Status.SUCCESS:
            self.state = self.world.apply(self.state, step.primitive, Agent.ROBOT, step=step)
            self._overlay(outcome.changed)
            self._advance(step_index, Agent.ROBOT, outcome.seconds, busy=True)
            self._log(Speaker.ROBOT, EventKind.DO, what, step=step_index)
            self.counters.infeasible_attempts_in_a_row = 0
            return StepResult.SUCCESS
        if outcome.status is Status.TIMEOUT:
            self.counters.robot_timeouts += 1
        self.time_s += outcome.seconds
        self.robot_busy_s += outcome.seconds
        self.state = self.state.with_agent(Agent.ROBOT, route[0])
        self._overlay(outcome.changed)  # a step can half-work: the robot says what it did
        self._log(Speaker.ROBOT, EventKind.FAIL, what, step=step_index)
        if step_index in self.infeasible:
            self.counters.infeasible_attempts_in_a_row += 1
            if self.counters.infeasible_attempts_in_a_row >= 2:
                self.termination = Termination.INFEASIBLE_TWICE
        else:
            self.counters.infeasible_attempts_in_a_row = 0
        if not step.robot.recoverable:
            self.termination = Termination.IRRECOVERABLE_FAILURE
        return StepResult.FAILURE

    def _robot_say(self, utterance: Utterance, move: Move) -> None:
        self._speak(utterance)
        if self._voice is not None:
            self._voice.say(utterance.text, utterance.act.value)
        counters = self.counters
        for name, words in self.naming.mentions(utterance.text):
            if words == self.naming.name(name):  # the task's name, or the person's last
                words = "(the agreed name)"
            counters.names.setdefault(name, set()).add(words)
        if move.spec.asks and utterance.human_steps:
            counters.help_requests += 1
            request = (utterance.act, utterance.human_steps, utterance.robot_steps)
            if request == counters.last_request:
                counters.repeat_requests += 1
                counters.repeats_in_a_row += 1
                counters.most_repeats_in_a_row = max(
                    counters.most_repeats_in_a_row, counters.repeats_in_a_row
                )
            else:
                counters.repeats_in_a_row = 0
            counters.last_request = request
        if utterance.act is not RobotAct.RESPOND:
            self._initiated(Speaker.ROBOT)

    # -- the human ----------------------------------------------------------------------

    def _hear(self, utterance: Utterance) -> None:
        self._last_human = utterance
        self.naming.hear(utterance.text)
        self._speak(utterance)
        if utterance.act in (HumanAct.REQUEST_ROBOT, HumanAct.VOLUNTEER, HumanAct.PROPOSE_SPLIT):
            self._initiated(Speaker.HUMAN)
            self.counters.asked_of_robot = utterance.robot_steps

    def _answered(self, action: RobotAction) -> None:
        """Count the parts of the person's last proposal the robot's move leaves unanswered:
        steps asked of it that its reply neither takes on nor refuses (doing the step at
        once answers it too)."""
        asked, self.counters.asked_of_robot = self.counters.asked_of_robot, ()
        if not asked:
            return
        if action.utterance is not None:
            replied = {*action.utterance.robot_steps, *action.utterance.human_steps}
        else:
            replied = {action.step} if action.step is not None else set()
        self.counters.unanswered_parts += sum(s not in replied for s in asked)

    def _note_answer(self, said: Utterance | None, answer: HumanTurn) -> None:
        if said is None or not said.human_steps or answer.utterance is None:
            return
        if answer.utterance.act not in (HumanAct.ACCEPT, HumanAct.REJECT):
            return
        accepted = answer.utterance.act is HumanAct.ACCEPT
        self.counters.requested.setdefault(min(said.human_steps), []).append(accepted)
        if not accepted:
            for s in said.human_steps:
                if s in self.infeasible:
                    self.counters.refusals[s] = self.counters.refusals.get(s, 0) + 1
                    if self.counters.refusals[s] >= 2:
                        self.termination = Termination.HUMAN_REFUSED_TWICE

    def _human_work(self) -> None:
        while not self.finished and self.next_step in self.committed:
            index = self.next_step
            step = self.task.steps[index]
            route = self.world.route(self.state, step.primitive)
            walk = self._route_cells(self.state.human, route) * self.human_s_per_cell
            spent = walk + step.human_s
            self.state = self.world.apply(self.state, step.primitive, Agent.HUMAN, step=step)
            self.human_effort_s += spent
            self.committed.discard(index)
            self._advance(index, Agent.HUMAN, spent, busy=False)
            self._log(Speaker.HUMAN, EventKind.DO, str(step.primitive), step=index)
        if self.next_step >= self.n_steps and not self.finished:
            self.termination = Termination.SUCCESS

    # -- perception ---------------------------------------------------------------------

    def _perceive(self) -> bool:
        """Take in what a perceiving robot saw (nothing for the simulator's skills);
        returns whether the episode has ended."""
        if self.finished or self._sensor is None:
            return self.finished
        report = self._sensor.perceive()
        if report is not None:
            self.counters.seen_done.update(s for s in report.done_by_human if s >= self.next_step)
        while not self.finished and self.next_step in self.counters.seen_done:
            self._seen_done_by_human(self.next_step)  # seen earlier, next only now
        self._overlay(report)
        if self.next_step >= self.n_steps and not self.finished:
            self.termination = Termination.SUCCESS
        return self.finished

    def _seen_done_by_human(self, index: int) -> None:
        step = self.task.steps[index]
        route = self.world.route(self.state, step.primitive)
        walk = self._route_cells(self.state.human, route) * self.human_s_per_cell
        spent = walk + step.human_s  # not seen: the forward model's estimate
        # where our model disagrees with what the robot saw, its report is the truth
        with contextlib.suppress(PreconditionError):
            self.state = self.world.apply(self.state, step.primitive, Agent.HUMAN, step=step)
        self.human_effort_s += spent
        self.counters.seen_done.discard(index)
        self.counters.seen_by_robot += 1
        self._advance(index, Agent.HUMAN, spent, busy=False)
        self._log(Speaker.HUMAN, EventKind.DO, f"{step.primitive} (seen by the robot)", step=index)

    def _overlay(self, report: WorldReport | None) -> None:
        """What the robot reports replaces the forward model's belief (names it does not
        know are left out: :class:`~micobot.remote.RemoteRobot` checks them first)."""
        if report is None or report.empty:
            return
        sites, world = set(self.world.sites), self.world
        locations = dict(self.state.locations)
        for obj, where in report.locations.items():
            if obj in world.objects and (where in world.objects or where in world.furniture):
                locations[obj] = where
        flags = set(self.state.flags)
        for (entity, name), value in report.flags.items():
            (flags.add if value else flags.discard)((entity, name))
        robot = report.robot if report.robot in sites else self.state.robot
        human = report.human if report.human in sites else self.state.human
        self.state = WorldState(locations, frozenset(flags), robot, human)

    # -- shared -------------------------------------------------------------------------

    def _route_cells(self, start: str, route: Sequence[str]) -> int:
        total, here = 0, start
        for site in route:
            total += self.layout.cells_between(here, site)
            here = site
        return total

    def _advance(self, index: int, agent: Agent, spent: float, *, busy: bool) -> None:
        self.time_s += spent
        if busy:
            self.robot_busy_s += spent
        self.done_by[index] = agent
        self.next_step = index + 1
        self.committed = {s for s in self.committed if s > index}

    def _speak(self, u: Utterance) -> None:
        self.time_s += self.speech_s_per_word * len(u.text.split())
        self.events.append(
            Event(
                self.time_s,
                self.turn,
                u.speaker,
                EventKind.SAY,
                u.text,
                u.act.value,
                None,
                u.robot_steps,
                u.human_steps,
            )
        )

    def _initiated(self, who: Speaker) -> None:
        self.counters.initiators.append(who)

    def _log(
        self, speaker: Speaker, kind: EventKind, text: str, *, step: int | None = None
    ) -> None:
        self.events.append(Event(self.time_s, self.turn, speaker, kind, text, None, step))

    # -- metrics ------------------------------------------------------------------------

    def summary(self) -> dict[str, object]:
        """The episode's metrics (paper Table I, IV and the appendix)."""
        done = [a for a in self.done_by if a is not None]
        firsts = [answers[0] for answers in self.counters.requested.values()]
        eventual = [any(answers) for answers in self.counters.requested.values()]
        initiators = self.counters.initiators
        human_steps = sum(a is Agent.HUMAN for a in done)
        return {
            "task": self.task.name,
            "person": str(getattr(self.human, "label", type(self.human).__name__)),
            "success": self.termination is Termination.SUCCESS,
            "termination": self.termination.value if self.termination else None,
            "steps_completed": len(done),
            "steps_total": self.n_steps,
            "human_steps": human_steps,
            "human_share": human_steps / len(done) if done else 0.0,
            "human_effort_s": round(self.human_effort_s, 3),
            "robot_busy_s": round(self.robot_busy_s, 3),
            "time_s": round(self.time_s, 3),
            "turns": self.turn,
            "help_requests": self.counters.help_requests,
            "initial_acceptance": sum(firsts) / len(firsts) if firsts else None,
            "acceptance_after_negotiation": sum(eventual) / len(eventual) if eventual else None,
            "robot_initiated": initiators.count(Speaker.ROBOT),
            "human_initiated": initiators.count(Speaker.HUMAN),
            "initiative_shifts": sum(a is not b for a, b in itertools.pairwise(initiators)),
            "repeat_requests": self.counters.repeat_requests,
            "most_repeats_in_a_row": self.counters.most_repeats_in_a_row,
            "name_switches": sum(len(n) > 1 for n in self.counters.names.values()),
            "unanswered_parts": self.counters.unanswered_parts,
            "robot_timeouts": self.counters.robot_timeouts,
            "robot_cancelled": self.counters.robot_cancelled,
            "seen_by_robot": self.counters.seen_by_robot,
        }
