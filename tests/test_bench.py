"""Sweeps: the same people for every method, resuming, the tables, the CLI."""

from __future__ import annotations

import json
import zlib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot import bench
from micobot.errors import MicobotError
from micobot.methods import METHODS, NEEDS_LLM
from micobot.people.zoo import family_label
from tests.clirun import micobot


def small(methods=("micobot", "ask"), trials=2):
    return bench.plan_sweep(["pour_package"], list(methods), ["positive"], [0.0, 1.0], trials)


def test_every_method_meets_the_same_people():
    jobs = small(("micobot", "ask", "random"))
    seeds: dict[tuple[str, float, int], set[int]] = {}
    for j in jobs:
        seeds.setdefault((j.mood, j.p_help, j.trial), set()).add(j.seed)
    assert all(len(s) == 1 for s in seeds.values())
    assert len({j.seed for j in jobs}) == len(seeds)


def test_a_sweep_resumes_where_it_stopped(tmp_path: Path):
    jobs = small()
    assert bench.run_sweep(jobs[:3], tmp_path) == 3
    with (tmp_path / bench.EPISODES).open("a") as log:
        log.write('{"key": "torn')  # a crash mid-write
    assert bench.run_sweep(jobs, tmp_path) == len(jobs) - 3
    assert bench.run_sweep(jobs, tmp_path) == 0
    keys = [r["key"] for r in bench.load_records(tmp_path)]
    assert sorted(keys) == sorted(j.key for j in jobs)


def test_records_are_deterministic_and_the_same_with_two_workers(tmp_path: Path):
    jobs = small(("micobot", "random"))
    bench.run_sweep(jobs, tmp_path / "one")
    bench.run_sweep(jobs, tmp_path / "two", workers=2)
    one = {r["key"]: r["summary"] for r in bench.load_records(tmp_path / "one")}
    two = {r["key"]: r["summary"] for r in bench.load_records(tmp_path / "two")}
    assert one == two


def test_the_summary_agrees_with_the_records(tmp_path: Path):
    jobs = small(("micobot", "oracle"), trials=3)
    bench.run_sweep(jobs, tmp_path)
    records = bench.load_records(tmp_path)
    summary = bench.summarise(records)
    for method in ("micobot", "oracle"):
        mine = [r["summary"] for r in records if r["method"] == method]
        m = summary["pour_package"][method]
        assert m["episodes"] == 6
        assert m["success_rate"] == pytest.approx(sum(s["success"] for s in mine) / 6)
        at_zero = m["settings"]["positive 0"]
        assert at_zero["episodes"] == 3
    assert summary["pour_package"]["oracle"]["p_help_mae"] <= 0.02  # it knows the truth
    for r in records:
        if r["method"] == "micobot":
            for estimate, rate in r["p_help_vs_acceptance"]:
                assert 0.0 <= rate <= 1.0
                assert 0.02 <= estimate <= 0.98
    micobot_running = summary["pour_package"]["micobot"]["p_help_mae_running"]
    assert micobot_running is None or 0.0 <= micobot_running <= 1.0
    text = bench.table("pour_package", summary["pour_package"])
    assert "| micobot | success rate |" in text
    assert "positive 0 | positive 1 | all" in text


def test_unknown_method_or_bad_p_help_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown method 'gpt'"):
        bench.plan_sweep(["pour_package"], ["gpt"])
    with pytest.raises(ValueError, match="unknown part 'nlp'"):
        bench.plan_sweep(["pour_package"], ["micobot"], engine="nlp=llm")
    with pytest.raises(ValueError, match="p_help"):
        bench.plan_sweep(["pour_package"], ["ask"], p_helps=[1.5])


def test_every_registered_method_plays_an_episode():
    for name in METHODS:
        if name in NEEDS_LLM:  # needs a language model: tests/llm
            with pytest.raises(MicobotError, match="needs its settings"):
                bench.run_job(bench.Job("pour_package", name, "negative", 0.7, 0))
            continue
        record = bench.run_job(bench.Job("pour_package", name, "negative", 0.7, 0))
        assert record["summary"]["steps_total"] == 5


def test_r_init_silences_the_person_and_h_init_the_robot():
    r = bench.run_job(bench.Job("pour_package", "r-init", "positive", 1.0, 1, initiative=0.9))
    h = bench.run_job(bench.Job("pour_package", "h-init", "positive", 1.0, 1, initiative=0.9))
    assert r["summary"]["human_initiated"] == 0
    assert h["summary"]["robot_initiated"] == 0


def test_cli_bench_json_resume_and_files(tmp_path: Path):
    args = (
        "bench",
        "-t",
        "pour_package",
        "--methods",
        "micobot,random",
        "--trials",
        "1",
        "--person-p-help",
        "0.3,1",
        "--moods",
        "positive",
        "--out",
        str(tmp_path),
        "--json",
    )
    first = micobot(*args)
    assert first.returncode == 0, first.stderr
    data = json.loads(first.stdout)
    assert data["episodes_run"] == 4
    ours = data["people"]["calibrated"]
    assert ours["person"] == [family_label("calibrated")]
    assert set(ours["methods"]) == {"micobot", "random"}
    for key in ("success_rate", "steps_completed", "human_share", "human_effort_s"):
        assert key in ours["methods"]["micobot"]
    again = json.loads(micobot(*args).stdout)
    assert again["episodes_run"] == 0
    assert (tmp_path / "tables.md").read_text().startswith("# people: calibrated (calibrated@")
    assert "## pour_package" in (tmp_path / "tables.md").read_text()
    assert (tmp_path / "success_vs_effort-calibrated.png").stat().st_size > 1000
    assert (tmp_path / "p_help-calibrated.png").stat().st_size > 1000
    assert set(again["people"]["calibrated"]["tasks"]) == {"pour_package"}
    bad = micobot("bench", "--methods", "telepathy", "--out", str(tmp_path))
    assert bad.returncode == 2
    assert "unknown method" in bad.stderr + bad.stdout


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=2, max_size=40),
    st.randoms(use_true_random=False),
)
def test_recbs_share_does_not_depend_on_the_order_micobots_records_arrived_in(shares, rnd):
    # Two workers hand records back in whichever order they finish. np.mean's last bit
    # depended on that order (0.4647619047619048 or ...047 on assemble_car's dev table).
    def records(values):
        return [
            {"method": "micobot", "task": "pour_package", "summary": {"human_share": v}}
            for v in values
        ]

    shuffled = list(shares)
    rnd.shuffle(shuffled)
    first = bench.sweep._micobot_shares(records(shares))
    assert first == bench.sweep._micobot_shares(records(shuffled))
    assert next(iter(first.values())) == pytest.approx(sum(shares) / len(shares))


def test_recb_uses_micobots_human_share_and_b2_gives_the_human_only_what_the_robot_cannot(
    tmp_path: Path,
):
    jobs = bench.plan_sweep(["pour_package"], ["micobot", "recb", "b2"], ["positive"], [0.3], 6)
    bench.run_sweep(jobs, tmp_path)
    records = bench.load_records(tmp_path)
    share = sum(r["summary"]["human_share"] for r in records if r["method"] == "micobot") / 6
    recb = [r for r in records if r["method"] == "recb"]
    assert all(r["p_c"] == pytest.approx(share) for r in recb)
    for r in recb:  # oracle skills, a person who always helps: only step 4 given to the robot fails
        assert r["summary"]["success"] or r["summary"]["termination"] == "infeasible_twice"
    finished = [r for r in records if r["method"] == "b2" and r["summary"]["steps_completed"] == 5]
    assert finished
    for r in finished:  # step 4 only: the robot cannot open the package
        assert r["summary"]["human_steps"] == 1


def test_the_ray_backend_gives_the_same_records(tmp_path: Path):
    pytest.importorskip("ray")
    jobs = small(("micobot", "random"))
    bench.run_sweep(jobs, tmp_path / "local")
    bench.run_sweep(jobs, tmp_path / "ray", workers=2, backend="ray")
    local = {r["key"]: r["summary"] for r in bench.load_records(tmp_path / "local")}
    remote = {r["key"]: r["summary"] for r in bench.load_records(tmp_path / "ray")}
    assert local == remote
    assert bench.run_sweep(jobs, tmp_path / "ray", workers=2, backend="ray") == 0  # resumes


@settings(max_examples=60, deadline=None)
@given(n=st.integers(0, 3000), cpus=st.integers(1, 64))
def test_ray_batches_cover_every_job_once_in_order_in_a_few_tasks_per_cpu(n: int, cpus: int):
    from micobot.bench.sweep import RAY_MAX_BATCH, RAY_TASKS_PER_CPU, ray_batches

    jobs = list(range(n))  # any sequence: the batches only cut it
    batches = ray_batches(jobs, cpus)
    assert [j for b in batches for j in b] == jobs
    assert all(0 < len(b) <= RAY_MAX_BATCH for b in batches)
    if n:
        wanted = cpus * RAY_TASKS_PER_CPU
        assert len(batches) <= wanted or len(batches[0]) == RAY_MAX_BATCH
        assert len(batches) >= min(n, wanted) // 2  # not one batch for a whole cluster


def test_alpha_is_part_of_the_key_and_reaches_every_method(tmp_path: Path):
    own = bench.plan_sweep(["pour_package"], ["micobot"], ["positive"], [1.0], 2)
    cheap = bench.plan_sweep(["pour_package"], ["micobot"], ["positive"], [1.0], 2, alpha=1.0)
    assert {j.key for j in own}.isdisjoint(j.key for j in cheap)
    assert [j.seed for j in own] == [j.seed for j in cheap]  # the same people
    bench.run_sweep(own + cheap, tmp_path)
    summary = bench.summarise(bench.load_records(tmp_path))
    assert set(summary) == {"pour_package", "pour_package (alpha 1)"}
    # effort counts for less at alpha 1: the person is given every step (alpha 10: two)
    assert summary["pour_package (alpha 1)"]["micobot"]["human_share"] == 1.0
    assert summary["pour_package"]["micobot"]["human_share"] < 0.5
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1000\]"):
        bench.plan_sweep(["pour_package"], ["micobot"], alpha=0.0)
    with pytest.raises(ValueError, match="alpha must be in"):  # once a traceback in run
        bench.plan_sweep(["pour_package"], ["micobot"], alpha=1e308)


def test_the_persons_bonus_rule_is_part_of_the_key_and_of_the_table(tmp_path: Path):
    args = (["pour_package"], ["micobot", "recb"], ["negative"], [0.0], 3)
    add, top = bench.plan_sweep(*args), bench.plan_sweep(*args, bonuses="max")
    assert {j.key for j in add}.isdisjoint(j.key for j in top)
    assert [j.seed for j in add] == [j.seed for j in top]  # the same people otherwise
    bench.run_sweep(add + top, tmp_path)
    summary = bench.summarise(bench.load_records(tmp_path))
    assert set(summary) == {"pour_package", "pour_package (bonuses max)"}
    assert set(summary["pour_package (bonuses max)"]) == {"micobot", "recb"}
    rules = {(r["method"], r["bonuses"]) for r in bench.load_records(tmp_path)}
    assert rules == {(m, b) for m in ("micobot", "recb") for b in ("add", "max")}
    with pytest.raises(ValueError, match="bonuses must be add or max"):
        bench.plan_sweep(["pour_package"], ["micobot"], bonuses="both")


def test_the_summary_does_not_depend_on_the_order_episodes_finished(tmp_path: Path):
    import random

    bench.run_sweep(small(("micobot", "random"), trials=3), tmp_path)
    records = bench.load_records(tmp_path)
    shuffled = list(records)
    random.Random(0).shuffle(shuffled)
    assert shuffled != records
    assert bench.summarise(shuffled) == bench.summarise(records)  # to the last digit


def test_dev_and_test_seeds_are_disjoint_and_fixed_in_advance():
    dev = bench.plan_sweep(
        ["pour_package", "assemble_car", "pack_gift_box"], ["micobot"], trials=40
    )
    test = bench.plan_sweep(
        ["pour_package", "assemble_car", "pack_gift_box"], ["micobot"], trials=40, seeds="test"
    )
    assert {j.seed for j in dev}.isdisjoint(j.seed for j in test)
    assert len({j.seed for j in test}) == len(test)
    # fixed: the first test seed is written down, so a change to the rule shows
    assert test[0].seed == zlib.crc32(b"test|pour_package|positive|0|0")
    assert dev[0].seed == zlib.crc32(b"pour_package|positive|0|0")  # what strategy 2 was tuned on
    with pytest.raises(ValueError, match="unknown seeds"):
        bench.plan_sweep(["pour_package"], ["micobot"], seeds="holdout")


def record(success: bool, effort: float) -> dict[str, object]:
    return {"summary": {"success": success, "human_effort_s": effort}}


def test_a_difference_is_a_lead_or_a_trail_only_when_fishers_test_says_so():
    ten = [record(True, 10.0)] * 10
    none = [record(False, 10.0)] * 10
    assert bench.compare(none, ten)["verdict"] == "trails"
    assert bench.compare(ten, none)["verdict"] == "leads"
    close = [record(True, 10.0)] * 6 + [record(False, 10.0)] * 4
    tie = bench.compare(close, [record(True, 10.0)] * 8 + [record(False, 10.0)] * 2)
    assert tie["verdict"] == "ties"
    assert 0.05 < tie["fisher_p"] < 1.0
    assert tie["effort_p"] == 1.0


def test_wilson_intervals_are_not_zero_width_at_the_edges():
    low, high = bench.wilson(80, 80)
    assert high == 1.0
    assert 0.9 < low < 0.99
    low, high = bench.wilson(0, 10)
    assert low == 0.0
    assert 0.2 < high < 0.35


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 100_000).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_the_wilson_interval_is_scipys_to_the_last_bit(case):
    from scipy import special, stats

    successes, n = case
    ci = stats.binomtest(successes, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert bench.wilson(successes, n) == (float(ci.low), float(ci.high))
    assert float(special.ndtri(0.975)) == bench.metrics.Z_95


def test_the_wilson_interval_at_small_counts_and_other_confidences_is_scipys():
    from scipy import stats

    for n in range(1, 41):
        for k in range(n + 1):
            for confidence in (0.95, 0.9):
                ci = stats.binomtest(k, n).proportion_ci(
                    confidence_level=confidence, method="wilson"
                )
                assert bench.wilson(k, n, confidence) == (float(ci.low), float(ci.high))
    with pytest.raises(ValueError, match="in \\[0, n\\]"):
        bench.wilson(11, 10)


def test_every_record_knows_the_person_it_was_played_with(tmp_path: Path):
    jobs = bench.plan_sweep(
        ["pour_package"], ["micobot"], ["positive"], [0.7], 1, people=["stubborn", "legacy"]
    )
    bench.run_sweep(jobs, tmp_path)
    people = {(r["people"], r["person"]) for r in bench.load_records(tmp_path)}
    assert people == {("stubborn", family_label("stubborn")), ("legacy", "legacy@1")}
    assert all(
        r["person_sha256"] is None or len(r["person_sha256"]) == 64
        for r in bench.load_records(tmp_path)
    )


def test_the_effort_plot_has_wilson_bars_the_papers_order_and_no_label_over_a_point(
    tmp_path: Path,
):
    pytest.importorskip("matplotlib")
    from micobot.bench.metrics import wilson
    from micobot.bench.report import plot_success_vs_effort, task_order

    def method(successes: int, n: int, effort: float) -> dict[str, object]:
        return {
            "success_rate": successes / n,
            "success_ci": list(wilson(successes, n)),
            "human_effort_s": effort,
        }

    crowded = {  # close points, as a sweep's table gives them
        "micobot": method(17, 20, 14.0),
        "ask": method(16, 20, 15.0),
        "random": method(9, 20, 14.5),
        "oracle": method(18, 20, 13.5),
        "recb": method(16, 20, 15.0),  # ties ask: one point, labelled "ask = recb"
        "b2": method(10, 20, 30.0),
    }
    summary = {"serve_dinner": crowded, "pack_gift_box": crowded, "pour_package": crowded}
    drawn = plot_success_vs_effort(summary, tmp_path / "plot.png")
    assert (tmp_path / "plot.png").stat().st_size > 10_000
    assert list(drawn) == ["pour_package", "pack_gift_box", "serve_dinner"]
    assert task_order(["b", "assemble_car", "a", "pour_package"]) == [
        "pour_package",
        "assemble_car",
        "a",
        "b",
    ]
    for points in drawn.values():
        assert sorted(len(p["methods"]) for p in points) == [1, 1, 1, 1, 2]
        for p in points:
            low, high = p["interval"]
            assert low < p["success"] < high  # a bar of the Wilson interval, not a dot
            for other in points:
                b, o = p["label_box"], other["point_box"]
                assert not (b[0] < o[2] and o[0] < b[2] and b[1] < o[3] and o[1] < b[3]), (
                    p["methods"],
                    other["methods"],
                )
    low, high = wilson(17, 20)
    ours = next(p for p in drawn["pour_package"] if "micobot" in p["methods"])
    assert ours["interval"] == pytest.approx((100 * low, 100 * high))


def test_a_record_holds_its_jobs_fields_as_asdict_gives_them():
    from dataclasses import asdict

    from micobot.bench.sweep import run_job

    job = small(("random",), trials=1)[0]
    record = run_job(job)
    assert {k: record[k] for k in asdict(job)} == asdict(job)
    assert list(record)[1 : 1 + len(asdict(job))] == list(asdict(job))
