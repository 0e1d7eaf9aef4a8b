"""The guardians' N_P curve: the cost per agent-step of the batched step at each swarm size (the
same guardians per batch), with the default neighbour search and the all-pairs reference."""

from __future__ import annotations

import contextlib
import dataclasses
import statistics
from collections.abc import Sequence
from typing import Any

import numpy as np

from mozzie_eval.speed.benches import guardians_bench, guardians_config
from mozzie_eval.speed.timing import format_table, paired_ratio, time_repeats

#: The swarm sizes of the N_P curve, and the guardians per batch at each (B = agents // N_P).
NP_CURVE = (10, 30, 100, 300)
NP_CURVE_AGENTS = 10_240


@contextlib.contextmanager
def neighbour_search(name: str):
    """Run the block with ``kernels.NEIGHBOURS`` set to ``name`` (the guardians' search)."""
    from mozzie_envs.core import kernels

    before, kernels.NEIGHBOURS = kernels.NEIGHBOURS, name
    try:
        yield
    finally:
        kernels.NEIGHBOURS = before


def measure_np_curve(sizes: Sequence[int], agents: int, steps: int, repeats: int,
                     warmup: int = 1, seed: int = 0) -> list[dict[str, Any]]:
    """Cost per agent-step of ``GuardiansBatch.step`` at each swarm size N_P of ``sizes``, with
    B = ``agents`` // N_P environments (the same guardians per batch), for the default neighbour
    search (a cell list from ``kernels.CELL_LIST_MIN_AGENTS`` agents on) and the all-pairs
    reference; the settings timed in turns, ``repeats`` rounds (median)."""
    settings = [(search, n) for search in ("auto", "all_pairs") for n in sizes]
    prepared = []
    for _, n in settings:
        config = dataclasses.replace(guardians_config(steps), n_guardians=int(n))
        bench = guardians_bench(config, seed)(max(1, agents // int(n)))
        prepared.append((bench, bench.sample(np.random.default_rng(seed), steps)))
    times: list[list[float]] = [[] for _ in settings]
    for round_ in range(warmup + repeats):
        for i, ((search, _), (bench, actions)) in enumerate(zip(settings, prepared,
                                                                strict=True)):
            with neighbour_search(search):
                seconds = time_repeats(bench, actions, steps, 1, 0)
            if round_ >= warmup:
                times[i] += seconds
    rows = []
    for (search, n), (bench, _), seconds in zip(settings, prepared, times, strict=True):
        median = statistics.median(seconds)
        agent_steps = bench.num_envs * bench.agents_per_env * steps / median
        rows.append({"neighbours": search, "n_guardians": int(n), "num_envs": bench.num_envs,
                     "steps": steps, "repeats": repeats, "interleaved": True,
                     "seconds": seconds, "median_seconds": median,
                     "agent_steps_per_s": agent_steps, "ns_per_agent_step": 1e9 / agent_steps})
    return rows


def format_np_curve(rows: list[dict[str, Any]]) -> str:
    """One line per N_P: B, ns per agent-step with each search (medians), and the default's cost
    over the smallest swarm's (the median of the rounds' ratios,
    :func:`~mozzie_eval.speed.timing.paired_ratio`)."""
    by = {(r["neighbours"], r["n_guardians"]): r for r in rows}
    sizes = sorted({r["n_guardians"] for r in rows})
    lines = [[str(n), str(by[("auto", n)]["num_envs"]),
              f"{by[('auto', n)]['ns_per_agent_step']:.0f}",
              f"{by[('all_pairs', n)]['ns_per_agent_step']:.0f}",
              f"{1 / paired_ratio(by[('auto', n)], by[('auto', sizes[0])])[0]:.2f}"]
             for n in sizes]
    return format_table(["N_P", "B", "ns/agent-step (default)", "ns/agent-step (all pairs)",
                         f"cost vs N_P={sizes[0]}"], lines)
