"""Sweeps: every method against the same simulated people, resumable, with the paper's tables.

One module per noun: ``sweep`` plans the jobs, runs them and keeps their log (resumable);
``metrics`` turns the logged records into the paper's figures; ``report`` writes those as
Markdown tables and plots; ``reporter`` makes them while the sweep runs, in a process of its
own (what ``micobot bench`` does).
"""

from __future__ import annotations

from micobot.bench.metrics import compare, family_labels, summarise, summarise_families, wilson
from micobot.bench.report import families_report, plot_p_help, plot_success_vs_effort, table
from micobot.bench.sweep import (
    EPISODES,
    SEED_SETS,
    Job,
    done_keys,
    load_records,
    plan_sweep,
    run_job,
    run_sweep,
)

__all__ = [
    "EPISODES",
    "SEED_SETS",
    "Job",
    "compare",
    "done_keys",
    "families_report",
    "family_labels",
    "load_records",
    "plan_sweep",
    "plot_p_help",
    "plot_success_vs_effort",
    "run_job",
    "run_sweep",
    "summarise",
    "summarise_families",
    "table",
    "wilson",
]
