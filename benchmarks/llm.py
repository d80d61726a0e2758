"""The LLM engine's own cost: episodes on a local scripted server against the offline engine.

A scripted OpenAI-compatible server on 127.0.0.1 (the tests' ``Faithful``, which answers in
microseconds) stands in for the model, so what is measured is micobot's side: building the
prompts, the HTTP round trip through the ``openai`` client, checking the answers, and the
cache. A real model adds its own latency per call on top; the calls per episode tell how
many. Run from the repository root:

    PYTHONPATH=. python benchmarks/llm.py [--episodes 20] [--task pour_package]
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from micobot.engines import EngineChoice, Engines
from micobot.llm.settings import LLMSettings
from micobot.methods import build
from micobot.program.sandbox import Sandbox
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task
from micobot.sim.runner import run_episode
from micobot.taskfile import load_task
from tests.llm.server import Faithful, serve


def episodes(task_name: str, n: int, engines: Engines, box: Sandbox) -> list[dict[str, Any]]:
    task = load_task(task_name)
    layout = layout_task(task)
    out = []
    for seed in range(n):
        profile = HumanProfile(p_help=(0.3, 0.7, 1.0)[seed % 3], initiative=0.1)
        policy = build("micobot", task, profile, engines=engines, runner=box).policy
        human = OfflineHuman(profile, phrasing=engines.human_phrasing())
        start = time.perf_counter()
        result = run_episode(Collaboration(task, layout, human), policy, seed, meter=engines.meter)
        out.append({**result.summary, "wall_s": time.perf_counter() - start})
    return out


def main(
    episodes_n: Annotated[int, typer.Option("--episodes", help="Episodes per set-up.")] = 20,
    task: Annotated[str, typer.Option(help="The task.")] = "pour_package",
) -> None:
    rows = []
    with Sandbox() as box, serve(Faithful(load_task(task))) as server:
        cache = Path(tempfile.mkdtemp(prefix="micobot-llm-cache-"))
        settings = LLMSettings(base_url=server.base_url, model="scripted", cache_dir=cache)
        uncached = settings.model_copy(update={"cache_dir": None})
        setups = [
            ("offline", Engines()),
            ("llm, no cache", Engines(EngineChoice.of("llm"), uncached)),
            ("llm, filling the cache", Engines(EngineChoice.of("llm"), settings)),
            ("llm, rerun from the cache", Engines(EngineChoice.of("llm"), settings)),
        ]
        for name, engines in setups:
            before = len(server.requests)
            runs = episodes(task, episodes_n, engines, box)
            walls = [r["wall_s"] for r in runs]
            calls = statistics.mean(r["llm_calls"] + r.get("llm_cached", 0) for r in runs)
            turns = statistics.mean(r["turns"] for r in runs)
            requests = (len(server.requests) - before) / episodes_n
            rows.append((name, statistics.median(walls), turns, calls, requests))
    print(f"{task}, {episodes_n} episodes per set-up (MICoBot, p_help 0.3/0.7/1.0)")
    print("| engine | median episode | turns | questions / episode | HTTP requests / episode |")
    print("|---|---:|---:|---:|---:|")
    for name, wall, turns, calls, requests in rows:
        print(f"| {name} | {wall * 1000:.0f} ms | {turns:.1f} | {calls:.1f} | {requests:.1f} |")
    print(
        f"median episode, llm without cache / offline: {rows[1][1] / rows[0][1]:.1f}x; "
        f"rerun from the cache / offline: {rows[3][1] / rows[0][1]:.1f}x"
    )


if __name__ == "__main__":
    typer.run(main)
