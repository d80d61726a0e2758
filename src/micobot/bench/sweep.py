"""The sweep: its jobs, running them (here, in worker processes or on Ray), its episode log.

A sweep is the cross product of tasks, methods, moods, p_help values and trials. The
simulated person of a (task, mood, p_help, trial) is the same for every method: its seed
does not depend on the method. Each finished episode is appended to ``episodes.jsonl`` at
once and keyed by (task, method, mood, p_help, trial, seed), so a rerun over the same
folder skips what is done and a killed sweep loses only the episodes in flight.

``run_job`` and ``run_batch`` are module-level functions, so that worker processes and Ray
can pickle them by reference (``micobot.bench.sweep.run_job``). A Ray task carries a
batch of episodes (:func:`ray_batches`), so that the cluster's overhead is paid once per
batch (issue 19: one episode per task made Ray slower than local processes at every size).
"""

from __future__ import annotations

import gc
import json
import math
import os
import zlib
from collections import Counter, defaultdict, deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

from micobot.bench.folder import SweepLock, code_version, models_sha256, record_run
from micobot.bench.metrics import record_label
from micobot.engines import Engine, EngineChoice, Engines
from micobot.errors import MicobotError
from micobot.llm.client import fell_back
from micobot.llm.settings import LLMSettings
from micobot.methods import METHODS, NEEDS_LLM, RobotOptions, Setup, build
from micobot.people.zoo import LEGACY, check_families, family_label, family_sha256, make_person
from micobot.processes import die_with_parent
from micobot.robot import MicobotPolicy
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import Bonuses, HumanProfile, Mood
from micobot.sim.layout import GridLayout, layout_task
from micobot.sim.runner import EpisodeResult, run_episode
from micobot.task import MAX_ALPHA, Task
from micobot.taskfile import load_task, task_sha256

EPISODES = "episodes.jsonl"
SEED_SETS = ("dev", "test")
"""Tune on dev seeds, report on test seeds (docs/bench.md)."""


@dataclass(frozen=True)
class Job:
    """One episode of a sweep."""

    task: str
    method: str
    mood: str
    p_help: float
    trial: int
    initiative: float = 0.1
    p_c: float | None = None  # RECB: MICoBot's share of human steps on this task
    engine: str = "offline"  # EngineChoice.label(): which engine each language part uses
    alpha: float | None = None  # the human-effort factor, when not the task's own
    model: str | None = None  # the language model, for jobs that use one
    bonuses: str = "add"  # how the legacy person combines its negotiation bonuses
    people: str = "calibrated"  # the family of simulated people (micobot.people.zoo)
    seeds: str = "dev"  # dev (tune on these) or test (report on these)
    qr: str = "default"  # the robot's Q_R (micobot.robotq.robot_q's spec)
    rl_policy: str = "default"  # the RL baseline's policy folder
    # what the episode was made of: a change to any of these is another episode
    task_sha256: str = ""  # micobot.taskfile.task_sha256 of the task as loaded
    person: str = ""  # the family's name@version
    person_sha256: str | None = None  # the family's profile file
    models_sha256: str = ""  # of the trained models given by --qr / --rl-policy, if any
    code: str = ""  # micobot's version

    @property
    def seed(self) -> int:
        """The same for every method and family: the person's and the world's draws are
        shared. Test seeds are a disjoint set fixed in advance; dev seeds are the ones the
        strategy was tuned on."""
        salt = "" if self.seeds == "dev" else f"{self.seeds}|"
        return zlib.crc32(f"{salt}{self.task}|{self.mood}|{self.p_help:g}|{self.trial}".encode())

    @property
    def key(self) -> str:
        method = self.method if self.engine == "offline" else f"{self.method}@{self.engine}"
        if self.needs_llm and self.model is not None:  # another model: other episodes
            method += f"~{self.model}"
        task = self.task if self.alpha is None else f"{self.task}@alpha={self.alpha:g}"
        if self.bonuses != "add":  # another person: other episodes
            task += f"@bonuses={self.bonuses}"
        if self.people != LEGACY:
            task += f"@people={self.people}"
        if self.seeds != "dev":
            task += f"@seeds={self.seeds}"
        made_of = f"#task={self.task_sha256[:16]}|person={self.person}:"
        made_of += f"{(self.person_sha256 or '')[:12]}|code={self.code}"
        if self.qr == "prior":
            made_of += "|qr=prior"
        if self.models_sha256:
            made_of += f"|models={self.models_sha256[:16]}"
        return f"{task}|{method}|{self.mood}|{self.p_help:g}|{self.trial}|{self.seed}{made_of}"

    @property
    def needs_llm(self) -> bool:
        return self.method in NEEDS_LLM or self.engine != "offline"


def plan_sweep(
    tasks: Sequence[str],
    methods: Sequence[str],
    moods: Sequence[str] = ("positive", "negative"),
    p_helps: Sequence[float] = (0.0, 0.3, 0.7, 1.0),
    trials: int = 10,
    initiative: float = 0.1,
    engine: str = "offline",
    alpha: float | None = None,
    model: str | None = None,
    bonuses: str = "add",
    people: Sequence[str] = ("calibrated",),
    seeds: str = "dev",
    qr: str = "default",
    rl_policy: str = "default",
) -> list[Job]:
    """Every job of the sweep, in a fixed order. Each job carries the content hash of its
    task and person, micobot's version and the hash of any model given, so that a rerun
    after any of them changed plays new episodes instead of reporting the old ones.

    Raises:
        ValueError: naming an unknown method, mood, family or seed set, or a p_help
            outside [0, 1].
        MicobotError: when a task cannot be loaded.
    """
    check_families(list(people))
    if seeds not in SEED_SETS:
        raise ValueError(f"unknown seeds '{seeds}': use {' or '.join(SEED_SETS)}")
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method '{m}': use {', '.join(METHODS)}")
    engine = EngineChoice.from_label(engine).label()
    if alpha is not None and not 0 < alpha <= MAX_ALPHA:
        raise ValueError(f"alpha must be in (0, {MAX_ALPHA:g}], got {alpha}")
    Bonuses.parse(bonuses)
    for mood in moods:
        Mood(mood)
    for p in p_helps:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p_help must be in [0, 1], got {p}")
    hashes = {t: task_sha256(load_task(t)) for t in tasks}
    persons = {f: (family_label(f), family_sha256(f)) for f in people}
    given = [Path(m) for m in (qr, rl_policy) if m not in ("default", "prior")]
    models = models_sha256(given) if given else ""
    return [
        Job(
            t,
            m,
            mood,
            p,
            trial,
            initiative,
            engine=engine,
            alpha=alpha,
            model=model,
            bonuses=bonuses,
            people=family,
            seeds=seeds,
            qr=qr,
            rl_policy=rl_policy,
            task_sha256=hashes[t],
            person=persons[family][0],
            person_sha256=persons[family][1],
            models_sha256=models,
            code=code_version(),
        )
        for family in people
        for t in tasks
        for m in methods
        for mood in moods
        for p in p_helps
        for trial in range(trials)
    ]


def done_keys(folder: Path) -> set[str]:
    """The keys of the episodes already in ``folder``'s log (a torn last line is ignored).

    An episode in which a language part fell back is not done: a rerun, with the server
    up, plays it again (and :func:`load_records` keeps the newer record of a key).
    """
    return {str(r["key"]) for r in load_records(folder) if not fell_back(r.get("summary", {}))}


@cache
def _world(task: str) -> tuple[Task, GridLayout]:
    loaded = load_task(task)
    return loaded, layout_task(loaded)


@cache
def _sandbox() -> Any:
    from micobot.program.sandbox import Sandbox

    return Sandbox()  # one per process, reused by every episode it runs


@cache
def _runner(offline_meta: bool) -> Any:
    from micobot.program.trust import program_runner

    # The offline meta-planner's own programs run in process; a language model's always
    # in the (shared) sandbox, whose worker starts only when a program needs it.
    return program_runner(_sandbox(), offline_meta=offline_meta)


@cache
def _engines(label: str, settings: LLMSettings | None) -> Engines:
    return Engines(EngineChoice.from_label(label), settings)  # one client per process


def run_job(job: Job, settings: LLMSettings | None = None) -> dict[str, Any]:
    """Play one episode; return its record. ``settings``: the language model's, for jobs
    that use one."""
    result, setup = play(job, settings)
    estimates: list[float] = []
    against: list[list[float]] = []
    if isinstance(setup.policy, MicobotPolicy):  # the methods that estimate p_H from words
        estimates = list(setup.policy.planner.estimator.history)
        against = [list(pair) for pair in setup.policy.planner.against_rate]
    return {
        "key": job.key,
        **vars(job),  # its fields, as asdict gives them: all scalars, so no deep copy
        "person": family_label(job.people),
        "person_sha256": family_sha256(job.people),
        "summary": result.summary,
        "p_help_estimates": estimates,
        "p_help_vs_acceptance": against,
    }


def play(job: Job, settings: LLMSettings | None = None) -> tuple[EpisodeResult, Setup]:
    """Play one episode of ``job``: its whole result (events and dialog included) and the
    robot, person and skills it was played with."""
    task, layout = _world(job.task)
    if job.alpha is not None:  # every method weighs the person's effort the same way
        task = task.model_copy(update={"alpha": job.alpha})
    profile = HumanProfile(
        p_help=job.p_help,
        mood=Mood(job.mood),
        initiative=job.initiative,
        bonuses=Bonuses(job.bonuses),
    )
    engines = _engines(job.engine, settings if job.needs_llm else None)
    options = RobotOptions(
        p_c=job.p_c if job.p_c is not None else 0.5, qr=job.qr, rl_policy=job.rl_policy
    )
    runner = _runner(engines.choice.meta is Engine.OFFLINE)
    setup = build(job.method, task, profile, options=options, engines=engines, runner=runner)
    human = make_person(job.people, setup.profile, phrasing=engines.human_phrasing())
    world = Collaboration(task, layout, human, robot=setup.robot)
    meter = engines.client if job.needs_llm else None
    return run_episode(world, setup.policy, job.seed, meter=meter), setup


def run_sweep(
    jobs: Iterable[Job],
    folder: Path,
    *,
    workers: int = 1,
    backend: str = "local",
    on_done: Callable[[dict[str, Any]], None] | None = None,
    settings: LLMSettings | None = None,
    manifest: dict[str, Any] | None = None,
    on_start: Callable[[list[dict[str, Any]]], None] | None = None,
) -> int:
    """Run the jobs not yet in ``folder``'s log, appending each record as it finishes.

    ``backend`` is ``local`` (this process, or ``workers`` processes) or ``ray`` (a Ray
    cluster, from the ``ray`` extra; ``ray.init()`` joins the one ``RAY_ADDRESS`` names,
    or starts one on this machine with ``workers`` CPUs). ``settings`` are the language
    model's, for the ``llm`` method and LLM engines; their response cache is in
    ``folder/llm-cache`` unless they name one, so a rerun is reproducible and free.
    ``manifest`` (what the front end knows of the run: its command and settings) is
    added to ``folder/manifest.json`` with the versions and hashes of what the jobs use.
    ``on_start`` is handed the folder's records (:func:`load_records`) as read, under the
    lock, before any job runs; ``on_done`` each new record as it is written. Together they
    are the folder's records at the end, without reading the log again.

    With worker processes, one pool plays every job: RECB's episodes of a task wait only
    for MICoBot's of the same task (whose human share they use), not for the whole sweep.

    The folder has one writer at a time (:class:`~micobot.bench.folder.SweepLock`), and
    worker processes end when this process does, even when it is killed.

    Returns:
        How many episodes were run.

    Raises:
        SweepLocked: when another process is writing ``folder``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    jobs = list(jobs)
    with SweepLock(folder):
        record_run(folder, jobs, manifest or {}, settings)
        known = load_records(folder)
        if on_start is not None:
            on_start(known)
        return _run_sweep(jobs, folder, known, workers, backend, on_done, settings)


def _run_sweep(
    jobs: Iterable[Job],
    folder: Path,
    known: list[dict[str, Any]],
    workers: int,
    backend: str,
    on_done: Callable[[dict[str, Any]], None] | None,
    settings: LLMSettings | None,
) -> int:
    if settings is not None and settings.cache_dir is None:
        settings = settings.model_copy(update={"cache_dir": folder / "llm-cache"})
    done = {str(r["key"]) for r in known if not fell_back(r.get("summary", {}))}
    todo: list[Job] = []
    later: list[Job] = []  # RECB's: they wait for MICoBot's share
    for job in jobs:
        if job.key not in done:
            (later if job.method == "recb" else todo).append(job)
    records = {str(r["key"]): r for r in known}  # the log as load_records reads it
    path = folder / EPISODES
    torn = path.is_file() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
    with path.open("a", encoding="utf-8") as log:
        if torn:  # a crash mid-line: start the next record on a line of its own
            log.write("\n")

        def keep(record: dict[str, Any]) -> None:
            log.write(json.dumps(record, separators=(",", ":")) + "\n")
            log.flush()
            records[str(record["key"])] = record
            if on_done is not None:
                on_done(record)

        if backend != "ray" and workers > 1:
            _in_pool(todo, later, records, workers, settings, keep)
            return len(todo) + len(later)
        for batch in (todo, None):
            if batch is None:  # RECB after MICoBot: it uses MICoBot's measured human share
                shares = _micobot_shares(records.values())
                batch = [replace(j, p_c=shares.get(_share_key(vars(j)), 0.5)) for j in later]
            if backend == "ray":
                for record in _on_ray(batch, workers, settings):
                    keep(record)
            else:
                for job in batch:
                    keep(run_job(job, settings))
    return len(todo) + len(later)


IN_FLIGHT_PER_WORKER = 2
"""How many batches each worker process has been handed and not finished: enough that a
worker never waits for its next batch, few enough that RECB's jobs, once MICoBot's share
of their task is known, are played next instead of after everything else."""
POOL_MAX_BATCH = 8
"""The most episodes one pool task plays (:func:`pool_batch`). One episode a task cost the
sweep's parent about 0.4 ms of CPU per episode (the job's and the record's pickles, the
future, the executor's wake-ups: 1.3 s of the whole table's 2,880), CPU that two workers on
two cores need (issue 19); eight leave the last batch's tail at a few tens of ms."""
POOL_BATCHES_PER_WORKER = 16
"""A small sweep is cut finer, so that its batches still spread over the workers."""


def pool_batch(jobs: int, workers: int) -> int:
    """How many consecutive jobs one pool task plays: :data:`POOL_MAX_BATCH`, fewer when
    there are not :data:`POOL_BATCHES_PER_WORKER` such batches per worker."""
    return max(1, min(POOL_MAX_BATCH, jobs // (max(1, workers) * POOL_BATCHES_PER_WORKER)))


def _in_pool(
    todo: Sequence[Job],
    later: Sequence[Job],
    records: dict[str, dict[str, Any]],
    workers: int,
    settings: LLMSettings | None,
    keep: Callable[[dict[str, Any]], None],
) -> None:
    """Play ``todo`` in ``workers`` processes in their order, in batches of consecutive jobs
    (:func:`pool_batch`; a batch's records are kept in its order), and each of RECB's jobs
    (``later``) as soon as every MICoBot job of its share key (:func:`_share_key`) in
    ``todo`` is done, before the rest of ``todo``. ``records``: the log's records by key,
    which ``keep`` updates; RECB's ``p_c`` is taken from them as the two-pass sweep took
    it from the log (:func:`_micobot_shares`), so the records are the same.

    The first offline job of each (task, method) is played here before the pool forks
    (:func:`_warm_ups`), so the workers start with what it made."""
    waiting: dict[str, list[Job]] = defaultdict(list)
    for job in later:  # a job's fields as asdict gives them (scalars), without its deep copy
        waiting[_share_key(vars(job))].append(job)
    shares = {id(j): _share_key(vars(j)) for j in todo if j.method == "micobot"}
    missing: Counter[str] = Counter(shares.values())
    theirs: dict[str, set[str]] = defaultdict(set)  # MICoBot's records of each share key
    for key, record in records.items():
        if record["method"] == "micobot":
            theirs[_share_key(record)].add(key)
    ready: deque[Job] = deque()
    warm_ups = _warm_ups(todo)
    played = {id(job) for job in warm_ups}  # by identity: deque.remove compared every field
    queue: deque[Job] = deque(job for job in todo if id(job) not in played)

    def release(share: str) -> None:
        if share in waiting:
            p_c = _micobot_shares(records[k] for k in theirs[share]).get(share, 0.5)
            ready.extend(replace(j, p_c=p_c) for j in waiting.pop(share))

    for share in list(waiting):
        if not missing[share]:
            release(share)

    def done(job: Job, record: dict[str, Any]) -> None:
        keep(record)
        if job.method == "micobot":
            share = shares[id(job)]
            theirs[share].add(str(record["key"]))
            missing[share] -= 1
            if not missing[share]:
                release(share)

    for job in warm_ups:
        done(job, run_job(job, settings))
    _sandbox().close()  # a sandbox worker started here must not be shared by the pool's
    # What the warm-ups made is the workers' for good: frozen, their collector never walks
    # it again (0.3 s of each worker's gen-2 collections in the whole table; the gc
    # module's advice for a fork without exec). The pool forks every worker at its first
    # submit; then this process collects as before.
    gc.freeze()
    with ProcessPoolExecutor(workers, initializer=_pool_worker, initargs=(os.getpid(),)) as pool:
        running: dict[Future[list[dict[str, Any]]], list[Job]] = {}
        size = pool_batch(len(todo) + len(later), workers)

        def feed() -> None:
            slots = workers * IN_FLIGHT_PER_WORKER
            while len(running) < slots and (ready or queue):
                source = ready if ready else queue
                # the last batches shrink, so that the workers finish together: a whole
                # batch left to one worker kept the other idle for up to a batch's time
                left = -(-(len(ready) + len(queue)) // slots)
                batch = [source.popleft() for _ in range(min(size, len(source), left))]
                running[pool.submit(run_batch, batch, settings)] = batch

        feed()
        gc.unfreeze()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                batch = running.pop(future)
                for job, record in zip(batch, future.result(), strict=True):
                    done(job, record)
            feed()


POOL_GC_THRESHOLD = (20_000, 50, 1_000)
"""The collector's thresholds in a pool worker (Python's are 700, 10, 10). An episode makes
few reference cycles, and what the warm-ups made is frozen, so a worker collected about 160
young, 14 middle and one full generation in the whole table, 0.10 to 0.13 s; with these, 5
young ones, 0.06 s (``gc.callbacks``, issue 19). What it keeps meanwhile is a few tens of
thousands of objects at most."""


def _pool_worker(parent: int) -> None:
    """A pool worker's start: it ends with ``parent`` and collects less often."""
    die_with_parent(parent)
    gc.set_threshold(*POOL_GC_THRESHOLD)


def _warm_ups(jobs: Iterable[Job]) -> list[Job]:
    """The first offline job of each (task, method): played by the sweep's own process
    before its pool forks, so that every worker starts with what they made (the lazy
    imports, the task's parser, models and caches) instead of making it again."""
    first: dict[tuple[str, str], Job] = {}
    for job in jobs:
        if not job.needs_llm:
            first.setdefault((job.task, job.method), job)
    return list(first.values())


_J = TypeVar("_J")
RAY_TASKS_PER_CPU = 4
"""How many Ray tasks each CPU gets: enough for the cluster to balance a table whose
episodes differ in length, few enough that Ray's overhead (a task's scheduling, its
arguments and records through the object store) is paid per batch, not per episode."""
RAY_MAX_BATCH = 256
"""The most episodes one Ray task plays: a killed sweep loses at most the batches in
flight, and their records arrive at least this often."""


def run_batch(jobs: Sequence[Job], settings: LLMSettings | None = None) -> list[dict[str, Any]]:
    """Play ``jobs`` one after the other in this process; their records, in order (a Ray
    task: one worker process builds the per-task parts once for the whole batch)."""
    return [run_job(job, settings) for job in jobs]


def ray_batches(jobs: Sequence[_J], cpus: int) -> list[list[_J]]:
    """``jobs`` cut into consecutive batches, :data:`RAY_TASKS_PER_CPU` per CPU (at most
    :data:`RAY_MAX_BATCH` episodes each): consecutive jobs share a task and a method, so a
    batch reuses what its worker made for the first of them."""
    if not jobs:
        return []
    size = min(RAY_MAX_BATCH, max(1, -(-len(jobs) // (max(1, cpus) * RAY_TASKS_PER_CPU))))
    return [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]


def _on_ray(
    jobs: Sequence[Job], workers: int, settings: LLMSettings | None
) -> Iterator[dict[str, Any]]:
    """Run ``jobs`` as Ray tasks of a batch each (:func:`ray_batches`); yield each record
    as its batch finishes."""
    try:
        import ray
    except ImportError as exc:
        raise MicobotError("the ray backend needs the ray extra: pip install -e '.[ray]'") from exc
    if not ray.is_initialized():
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    cpus = int(ray.cluster_resources().get("CPU", workers))
    remote = ray.remote(run_batch)
    pending = [remote.remote(batch, settings) for batch in ray_batches(jobs, cpus)]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        yield from ray.get(done[0])


def _share_key(r: dict[str, Any]) -> str:
    """RECB's p_c is MICoBot's share on the same task variant, people and seeds."""
    return f"{record_label(r)}|{r.get('people', LEGACY)}|{r.get('seeds', 'dev')}"


def _micobot_shares(records: Iterable[dict[str, Any]]) -> dict[str, float]:
    """MICoBot's proportion of steps done by the human, per task as the tables name it,
    family and seed set (RECB's p_c)."""
    shares: dict[str, list[float]] = defaultdict(list)
    for r in records:
        if r["method"] == "micobot":
            shares[_share_key(r)].append(r["summary"]["human_share"])
    # fsum is exactly rounded, so the mean does not depend on the order the workers'
    # records arrived in (np.mean's did, in its last bit, and RECB's records with it).
    return {t: math.fsum(v) / len(v) for t, v in shares.items()}


def load_records(folder: Path) -> list[dict[str, Any]]:
    """The records in ``folder``'s log, one per key: the last one written of each key, in
    the order first written (lines that are not JSON records with a key are skipped).

    A key written twice (a resumed fall-back, or a log two writers appended to before the
    sweep lock existed) counts once, so duplicates never weigh in the tables.
    """
    path = folder / EPISODES
    records: dict[str, dict[str, Any]] = {}
    for line in path.read_text(encoding="utf-8").splitlines() if path.is_file() else []:
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and isinstance(record.get("key"), str):
            records[record["key"]] = record  # a dict keeps the first position of a key
    return list(records.values())
