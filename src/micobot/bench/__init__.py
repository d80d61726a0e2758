"""Sweeps: every method against the same simulated people, resumable, with the paper's tables.

One module per noun: ``sweep`` plans the jobs, runs them and keeps their log (resumable);
``metrics`` turns the logged records into the paper's figures; ``report`` writes those as
Markdown tables and plots.
"""

from __future__ import annotations

from micobot.bench.metrics import summarise
from micobot.bench.report import plot_p_help, plot_success_vs_effort, table
from micobot.bench.sweep import (
    EPISODES,
    Job,
    done_keys,
    load_records,
    plan_sweep,
    run_job,
    run_sweep,
)

__all__ = [
    "EPISODES",
    "Job",
    "done_keys",
    "load_records",
    "plan_sweep",
    "plot_p_help",
    "plot_success_vs_effort",
    "run_job",
    "run_sweep",
    "summarise",
    "table",
]
