"""The measurement core: a batched environment as a :class:`Bench`, its step timed in repetitions
(median env-steps/s and agent-steps/s per batch size), ratios between sizes timed in rounds, and the
tables they print as. Any batched environment (or face) becomes a benchmark by wrapping its reset
and step."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Distinct pre-generated guardian actions, cycled (see :class:`CyclicActions`).
ACTION_POOL = 16


@dataclass
class Bench:
    """One batched environment prepared for timing.

    ``reset()`` starts fresh episodes (untimed); ``step(action)`` advances every environment with
    one pre-generated action; ``sample(rng, steps)`` returns ``steps`` actions stacked on axis 0.
    """

    num_envs: int
    agents_per_env: int
    reset: Callable[[], Any]
    step: Callable[[Any], Any]
    sample: Callable[[np.random.Generator, int], Any]


def time_repeats(bench: Bench, actions: Any, steps: int, repeats: int, warmup: int) -> list[float]:
    """Seconds of each timed repetition of ``steps`` steps (after ``warmup`` untimed ones)."""
    times = []
    for i in range(warmup + repeats):
        bench.reset()
        step = bench.step
        start = time.perf_counter()
        for k in range(steps):
            step(actions[k])
        elapsed = time.perf_counter() - start
        if i >= warmup:
            times.append(elapsed)
    return times


def measure_throughput(make_bench: Callable[[int], Bench], sizes: Sequence[int], steps: int,
                       repeats: int = 5, warmup: int = 1, seed: int = 0,
                       interleave: bool = False) -> list[dict[str, Any]]:
    """Median env-steps/s and agent-steps/s of ``make_bench(B).step`` for each B in ``sizes``.

    One size after the other, or with ``interleave`` every size's warm-ups first and then its
    timed repetitions in turns (B₁, B₂, …, B₁, B₂, …), so that a change in the machine's load
    during the run falls on every size alike and the ratios between sizes stay meaningful.
    """
    sizes = list(sizes)
    times: list[list[float]] = [[] for _ in sizes]
    agents = [0] * len(sizes)
    prepared: dict[int, tuple[Bench, Any]] = {}

    def timed(i: int, count: int, warm: int) -> None:
        if i not in prepared:
            bench = make_bench(sizes[i])
            prepared[i] = bench, bench.sample(np.random.default_rng(seed), steps)
        bench, actions = prepared[i]
        times[i] += time_repeats(bench, actions, steps, count, warm)
        agents[i] = bench.agents_per_env

    if interleave:
        for i in range(len(sizes)):
            timed(i, 0, warmup)
        for _ in range(repeats):
            for i in range(len(sizes)):
                timed(i, 1, 0)
    else:
        for i in range(len(sizes)):
            timed(i, repeats, warmup)
            prepared.clear()  # one size's arrays at a time
    rows = []
    for size, seconds, per_env in zip(sizes, times, agents, strict=True):
        median = statistics.median(seconds)
        env_steps = size * steps / median
        rows.append({
            "num_envs": size, "steps": steps, "repeats": repeats, "warmup": warmup,
            "interleaved": interleave, "seconds": seconds, "median_seconds": median,
            "step_us": median / steps * 1e6,
            "env_steps_per_s": env_steps,
            "agent_steps_per_s": env_steps * per_env,
        })
    return rows


class CyclicActions:
    """``steps`` actions drawn from a pool of a few, cycled: ``actions[k] = pool[k % len(pool)]``.

    Indexing costs the same as indexing a full array, so the timing is unchanged, while memory
    stays at the pool's size (a full (500, 8192, 10, 3) array would be ~1 GB).
    """

    def __init__(self, pool: np.ndarray, steps: int):
        self.pool, self.steps = pool, steps

    def __len__(self) -> int:
        return self.steps

    def __getitem__(self, k: int) -> np.ndarray:
        return self.pool[k % len(self.pool)]


def format_table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> str:
    """Right-aligned fixed-width table with a dashed rule under the header."""
    lines = [list(header)] + [list(line) for line in lines]
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(text)


def format_rows(rows: list[dict[str, Any]], peer: list[dict[str, Any]] | None,
                reference: int | None = None) -> str:
    """Fixed-width table, with the peer's env-steps/s and the ratio when measured, and with
    ``reference`` (a B among the rows) each row's agent-steps/s over that row's."""
    header = ["B", "µs/step", "env-steps/s", "agent-steps/s"]
    if peer:
        header += ["CartPole env-steps/s", "ratio"]
    base = row_at(rows, reference)
    if base is not None:
        header.append(f"vs B={reference}")
    lines = []
    for i, row in enumerate(rows):
        cells = [str(row["num_envs"]), f"{row['step_us']:.1f}", f"{row['env_steps_per_s']:,.0f}",
                 f"{row['agent_steps_per_s']:,.0f}"]
        if peer:
            other = peer[i]["env_steps_per_s"]
            cells += [f"{other:,.0f}", f"{row['env_steps_per_s'] / other:.2f}"]
        if base is not None:
            cells.append(f"{paired_ratio(row, base)[0]:.2f}")
        lines.append(cells)
    return format_table(header, lines)


def paired_ratio(row: dict[str, Any], base: dict[str, Any], seed: int = 0
                 ) -> tuple[float, tuple[float, float] | None]:
    """``row``'s rate over ``base``'s: with interleaved repetitions the median over the rounds
    of the ratio within each round (a round times every size back to back, so a change of the
    machine's load falls on both), with a 95 % bootstrap interval; else the ratio of the
    medians, without one."""
    rounds = len(row.get("seconds", ()))
    if not (row.get("interleaved") and base.get("interleaved")
            and rounds == len(base.get("seconds", ())) and rounds > 0):
        return row["agent_steps_per_s"] / base["agent_steps_per_s"], None
    work = row["agent_steps_per_s"] * row["median_seconds"]  # agent-steps per repetition
    base_work = base["agent_steps_per_s"] * base["median_seconds"]
    ratios = (work / np.asarray(row["seconds"])) / (base_work / np.asarray(base["seconds"]))
    resampled = np.random.default_rng(seed).choice(ratios, (2000, rounds))
    low, high = np.percentile(np.median(resampled, axis=1), [2.5, 97.5])
    return float(np.median(ratios)), (float(low), float(high))


def row_at(rows: list[dict[str, Any]] | None, num_envs: int | None) -> dict[str, Any] | None:
    """The row measured at B = ``num_envs`` (None: no such row)."""
    return next((row for row in rows or [] if row["num_envs"] == num_envs), None)
