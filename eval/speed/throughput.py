"""Steps per second of the batched pursuit and guardians tasks, against peers, with the targets.

Usage::

    mozzie-throughput [--out results] [--envs pursuit guardians] [--sizes 1 32 1024 8192]
                              [--steps 500] [--guardians-steps 100] [--repeats 5]
                              [--curve-rounds 20]
                              [--noise none|hovercraft] [--no-peer] [--no-face] [--quick]
                              [--no-mpe] [--mpe-steps N] [--no-memory] [--memory-envs 8192]
                              [--ppo | --no-ppo] [--ppo-envs 8] [--ppo-timesteps 20000]
                              [--ppo-repeats 5] [--torch-threads 1]

For each batch size B, ``PursuitBatch.step`` is timed on pre-generated random normalised actions
(so no policy is timed): a warm-up repetition, then ``--repeats`` timed repetitions of ``--steps``
steps, each starting from a fresh (untimed) reset; the median is reported as env-steps/s
(B·steps/time) and agent-steps/s (×2: pursuer and target). The peer is Gymnasium's natively
vectorised ``CartPoleVectorEnv`` at the same sizes, timed the same way in the same run, so the
ratio is meaningful across machines. Writes ``<out>/throughput/pursuit.json`` atomically.

Guardians (``--envs guardians``): ``GuardiansBatch.step`` with N_P = 10 guardians, K = 10 slots,
one intruder and the alert channel on (actions (B, 10, 3): acceleration and alert bit, uniform in
[−1, 1], pre-generated as a pool of 16 steps that is cycled, so that B = 8192 does not need
gigabytes of actions). The intruder is on its way in during every repetition (it arrives at O at
the end of one), so sensing and locks are exercised. Agent-steps count the N_P acting guardians.
The core is built with ``copy=False`` (its own rate: it hands out its observation buffer, which
the timing loop does not keep) and timed in ``--curve-rounds`` rounds (default 20), each round
one repetition of every size in turn. The B curve — the rate at each B over the rate at
B = 1024, printed as ``vs B=1024`` — is the median over the rounds of the ratio within a round,
with a 95 % bootstrap interval (:func:`paired_ratio`): a round's sizes run back to back under the
same load, which on a shared machine moves a memory-bound step at large B by ±15 % from one
minute to the next. The target is that it does not fall (B = 8192 against B = 1024).
The PettingZoo face ``guardians_v1.parallel_env()`` (agent-name dictionaries, float32 arrays) is
timed at B = 1 the same way, unless ``--no-face``. Each repetition is ``--guardians-steps`` steps
(default: ``min(--steps, 100)``; one step at B = 8192 takes of the order of 20 ms). Writes
``<out>/throughput/guardians.json``.

With the guardians, in the same run (each part skips with a message when its packages are
missing; ``pip install -e ".[bench]"`` has them all):

* the peer: PettingZoo MPE ``simple_tag`` of ``mpe2`` (``simple_tag_v4`` from mpe2 1.2 on,
  ``simple_tag_v3`` before; 10 adversaries, 1 good agent, no
  obstacles, continuous actions; parallel API, pre-sampled random actions; 11 agents/step), timed
  as the face, ``--mpe-steps`` steps a repetition (default ``--steps``), unless ``--no-mpe``;
* memory: the resident-memory growth of a fresh subprocess that builds
  ``GuardiansBatch(GuardiansConfig(alert=True), --memory-envs)``, resets it and steps it
  ``--memory-steps`` times (peak and final RSS over the RSS after imports), unless
  ``--no-memory``;
* the N_P curve (``--np-curve``, default 10 30 100 300; ``--np-curve 0`` skips it): the cost per
  agent-step of the same step at each swarm size, B = ``--np-agents`` // N_P environments (the
  same 10,240 guardians per batch; the disc they start in grows as √N_P, so the density stays),
  with the default neighbour search (a cell list from 24 agents on) and with the all-pairs
  reference, the settings timed in turns for ``--repeats`` rounds; the target is that N_P = 300
  costs less than twice N_P = 10 per agent-step. Writes ``<out>/throughput/np_curve.json``;
* RLlib (``--rllib``, default on when ray[rllib] is importable, i.e. in RLlib's environment):
  the guardians sampled through RLlib's env runner on B = ``--rllib-envs`` copies of the plain
  PettingZoo face and on one batched core (:class:`mozzie_envs.rllib.BatchedEnvRunner`), against
  SharedVecEnv stepped directly (:mod:`mozzie_eval.speed.rllib_throughput`), ``--rllib-steps`` env
  steps a row. Writes ``<out>/throughput/rllib.json``;
* PPO training throughput (``--ppo``, default on when stable-baselines3 is importable): the same
  SB3 PPO (:data:`PPO_HYPERPARAMETERS`, ``--ppo-timesteps`` a repetition, repetitions of the two
  backends interleaved) on the guardians task (:func:`ppo_config`) through our
  ``mozzie_envs.sb3.SharedVecEnv`` and through SuperSuit (``pettingzoo_env_to_vec_env_v1`` of
  ``black_death_v3(guardians_v1.parallel_env())`` — black death because a guardian that captures
  leaves the game — concatenated ``--ppo-envs`` times with ``concat_vec_envs_v1``), both B·N_P
  rows; samples/s of each, their ratio, and each VecEnv's own step rate on random actions.
  Torch runs ``--torch-threads`` intra-op threads (default 1: on this 2-core machine under load,
  two spinning OpenMP threads made the same PPO 100× slower, ~600 against ~56,000 samples/s).

Then the project's targets are checked on these numbers (:func:`evaluate_targets`; PASS, FAIL or
SKIP per target, printed with the numbers) and everything — machine, library versions, settings,
all rows, targets — goes to ``<out>/throughput/summary.json``. ``--quick`` shrinks the defaults
(sizes 1 1024, 100 steps, 3 repeats and rounds, 5,120 PPO timesteps × 2, 3,000 guardians a
batch on the N_P curve, 400 RLlib steps a row).

:func:`measure_throughput` and :class:`Bench` are the reusable part: any batched environment (or
face) becomes a benchmark by wrapping its reset and step.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib
import importlib.metadata
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_envs.pursuit.batch import ACT_DIM
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_eval.common.io import write_json_atomic

DEFAULT_SIZES = (1, 32, 1024, 8192)
ENVS = ("pursuit", "guardians")
#: Distinct pre-generated guardian actions, cycled (see :class:`CyclicActions`).
ACTION_POOL = 16
#: The swarm sizes of the N_P curve, and the guardians per batch at each (B = agents // N_P).
NP_CURVE = (10, 30, 100, 300)
NP_CURVE_AGENTS = 10_240
#: Options whose defaults ``--quick`` shrinks: name → (full default, quick default).
SIZED_DEFAULTS: dict[str, tuple[Any, Any]] = {
    "sizes": (list(DEFAULT_SIZES), [1, 1024]), "steps": (500, 100), "repeats": (5, 3),
    "ppo_timesteps": (20_000, 5_120), "ppo_repeats": (5, 2), "curve_rounds": (20, 3),
    "np_agents": (NP_CURVE_AGENTS, 3_000),
}
#: Distributions whose versions are recorded with the machine.
LIBRARIES = ("numpy", "gymnasium", "pettingzoo", "mpe2", "supersuit", "stable-baselines3",
             "torch")
#: The peer: MPE simple_tag with 10 adversaries chasing 1 good agent, no obstacles.
MPE_TAG = {"num_adversaries": 10, "num_good": 1, "num_obstacles": 0}
#: The PPO of the training-throughput comparison (the same for both VecEnvs).
PPO_HYPERPARAMETERS = {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 256, "n_epochs": 1,
                       "device": "cpu"}
GIB = 2**30
# The project's targets (checked by :func:`evaluate_targets`).
#: "Batched" means B >= this.
BATCHED_MIN_ENVS = 1024
#: The cost per agent-step at the largest N_P over the smallest's stays below this.
NP_COST_RATIO = 2.0
#: Guardians batch agent-steps/s over MPE simple_tag agent-steps/s.
GUARDIANS_VS_MPE = 300.0
#: Guardians parallel_env (B = 1, dictionaries) agent-steps/s over MPE's.
FACE_VS_MPE = 10.0
#: Pursuit batch env-steps/s.
PURSUIT_ENV_STEPS = 500_000.0
#: The guardians core's rate may not fall with the batch: its agent-steps/s at B = CURVE_ENVS
#: over those at B = BATCHED_MIN_ENVS, at least CURVE_MIN_RATIO (in one run, interleaved).
CURVE_ENVS, CURVE_MIN_RATIO = 8192, 0.9
#: Resident memory of a guardians batch at B = MEMORY_ENVS, GiB (upper bound).
MEMORY_ENVS, MEMORY_GIB = 8192, 1.0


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


def pursuit_bench(config: PursuitConfig, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for ``PursuitBatch`` (uniform actions in [−1, 1], scripted target)."""
    from mozzie_envs.pursuit.batch import PursuitBatch

    def make(num_envs: int) -> Bench:
        batch = PursuitBatch(config, num_envs)
        return Bench(num_envs=num_envs, agents_per_env=2,
                     reset=lambda: batch.reset(seed=seed), step=batch.step,
                     sample=lambda rng, steps: rng.uniform(-1.0, 1.0, (steps, num_envs, ACT_DIM)))

    return make


def cartpole_bench(seed: int = 0) -> Callable[[int], Bench]:
    """Peer benchmark: Gymnasium's numpy-vectorised CartPole (one agent, autoreset inside)."""
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    def make(num_envs: int) -> Bench:
        env = CartPoleVectorEnv(num_envs=num_envs)
        return Bench(num_envs=num_envs, agents_per_env=1,
                     reset=lambda: env.reset(seed=seed), step=env.step,
                     sample=lambda rng, steps: rng.integers(0, 2, (steps, num_envs)))

    return make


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


def guardians_config(steps: int):
    """The timed guardians configuration: N_P = 10, K = 10, one intruder, alert channel on; the
    intruder arrives at O at the end of a repetition of ``steps`` steps (so it is present, and
    no episode ends, while timing)."""
    from mozzie_envs.guardians.config import GuardiansConfig

    base = GuardiansConfig(n_guardians=10, k_neighbors=10, n_intruders=1, alert=True)
    travel = base.intruder_distance / base.intruder_speed
    span = steps * base.dt
    return dataclasses.replace(base, warmup=max(span, travel), arrival_spread=0.0,
                               max_time=max(span, travel) + 5.0)


def guardians_bench(config, seed: int = 0, copy: bool = False) -> Callable[[int], Bench]:
    """Benchmark factory for ``GuardiansBatch`` (uniform actions in [−1, 1], cycled pool).

    ``copy=False`` (default) times the core's own rate: it hands out its observation buffer,
    which the timing loop never keeps; ``copy=True`` adds the copy the default core returns.
    """
    from mozzie_envs.guardians.batch import GuardiansBatch

    def make(num_envs: int) -> Bench:
        batch = GuardiansBatch(config, num_envs, copy=copy)
        shape = (num_envs, config.n_guardians, batch.act_size)

        def sample(rng: np.random.Generator, steps: int) -> CyclicActions:
            pool = rng.uniform(-1.0, 1.0, (min(steps, ACTION_POOL),) + shape)
            return CyclicActions(pool, steps)

        return Bench(num_envs=num_envs, agents_per_env=config.n_guardians,
                     reset=lambda: batch.reset(seed=seed), step=batch.step, sample=sample)

    return make


def guardians_face_bench(config, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for the PettingZoo face ``guardians_v1.parallel_env`` (B = 1 only),
    stepped with agent-name dictionaries of float32 actions."""
    from mozzie_envs import guardians_v1

    def make(num_envs: int) -> Bench:
        if num_envs != 1:
            raise ValueError(f"the parallel_env face is one environment, not {num_envs}")
        env = guardians_v1.parallel_env(config=config)
        agents = list(env.possible_agents)
        size = env.action_space(agents[0]).shape

        def sample(rng: np.random.Generator, steps: int) -> list[dict[str, np.ndarray]]:
            return [{a: rng.uniform(-1.0, 1.0, size).astype(np.float32) for a in agents}
                    for _ in range(steps)]

        def step(actions: dict[str, np.ndarray]):
            if not env.agents:  # an (unlikely) early capture ended the episode
                env.reset()
            return env.step(actions)

        return Bench(num_envs=1, agents_per_env=len(agents),
                     reset=lambda: env.reset(seed=seed), step=step, sample=sample)

    return make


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
    over the smallest swarm's (the median of the rounds' ratios, :func:`paired_ratio`)."""
    by = {(r["neighbours"], r["n_guardians"]): r for r in rows}
    sizes = sorted({r["n_guardians"] for r in rows})
    lines = [[str(n), str(by[("auto", n)]["num_envs"]),
              f"{by[('auto', n)]['ns_per_agent_step']:.0f}",
              f"{by[('all_pairs', n)]['ns_per_agent_step']:.0f}",
              f"{1 / paired_ratio(by[('auto', n)], by[('auto', sizes[0])])[0]:.2f}"]
             for n in sizes]
    return format_table(["N_P", "B", "ns/agent-step (default)", "ns/agent-step (all pairs)",
                         f"cost vs N_P={sizes[0]}"], lines)


def np_curve_target(rows: list[dict[str, Any]] | None) -> dict[str, Any]:
    """The swarm-size target: the default search's cost per agent-step at the largest N_P over
    the smallest's, below NP_COST_RATIO, as the median over the rounds of the ratio within a
    round (:func:`paired_ratio`: the two ran back to back, under the same load)."""
    auto = sorted((r for r in rows or [] if r["neighbours"] == "auto"),
                  key=lambda r: r["n_guardians"])
    name = "guardians cost per agent-step at the largest N_P / at the smallest"
    if len(auto) < 2:
        return _target(name, None, NP_COST_RATIO, "x", False, "no N_P curve in this run")
    small, large = auto[0], auto[-1]
    rate, interval = paired_ratio(large, small)
    spread = ("" if interval is None else f"median of {len(large['seconds'])} rounds' ratios, "
              f"95 % interval [{1 / interval[1]:.2f}, {1 / interval[0]:.2f}]; ")
    return _target(name, 1.0 / rate, NP_COST_RATIO, "x", False,
                   f"{spread}medians {large['ns_per_agent_step']:.0f} ns at N_P = "
                   f"{large['n_guardians']} vs {small['ns_per_agent_step']:.0f} ns at N_P = "
                   f"{small['n_guardians']}")


def library_versions() -> dict[str, str | None]:
    """Installed versions of the libraries the numbers depend on (None: not installed)."""
    versions: dict[str, str | None] = {}
    for name in LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def machine_info() -> dict[str, Any]:
    """Where the numbers come from: cores, CPU model, Python, numpy and library versions."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu_model": model, "cpu_count": os.cpu_count(), "usable_cores": usable,
            "platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__, "mozzie_envs": mozzie_envs.__version__,
            "libraries": library_versions()}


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


# ------------------------------------------------------------------------------ the MPE peer
def mpe_simple_tag() -> tuple[str, Any]:
    """MPE's simple_tag module of the installed ``mpe2`` and its name: ``simple_tag_v4`` from
    mpe2 1.2 on, ``simple_tag_v3`` before (the same scenario, renamed)."""
    module = importlib.import_module("mpe2")
    for name in ("simple_tag_v4", "simple_tag_v3"):
        if importlib.util.find_spec(f"mpe2.{name}") is not None:
            return name, importlib.import_module(f"mpe2.{name}")
    raise ImportError(f"mpe2 {getattr(module, '__version__', '?')} has neither simple_tag_v4 "
                      "nor simple_tag_v3")


def mpe_bench(max_cycles: int, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for the peer, MPE ``simple_tag`` of ``mpe2`` (B = 1 only): the
    parallel API, :data:`MPE_TAG` agents (11 per step), continuous actions uniform in their
    boxes, pre-sampled as agent-name dictionaries. ``max_cycles`` should cover a repetition."""
    name, simple_tag = mpe_simple_tag()

    def make(num_envs: int) -> Bench:
        if num_envs != 1:
            raise ValueError(f"the {name} parallel_env is one environment, not {num_envs}")
        env = simple_tag.parallel_env(**MPE_TAG, continuous_actions=True,
                                         max_cycles=max_cycles)
        env.reset(seed=seed)
        spaces = {agent: env.action_space(agent) for agent in env.possible_agents}

        def sample(rng: np.random.Generator, steps: int) -> list[dict[str, np.ndarray]]:
            return [{a: rng.uniform(s.low, s.high).astype(s.dtype) for a, s in spaces.items()}
                    for _ in range(steps)]

        def step(actions: dict[str, np.ndarray]):
            if not env.agents:  # truncated at max_cycles
                env.reset()
            return env.step(actions)

        return Bench(num_envs=1, agents_per_env=len(spaces),
                     reset=lambda: env.reset(seed=seed), step=step, sample=sample)

    return make


def run_mpe(args: argparse.Namespace) -> dict[str, Any]:
    """Time the MPE peer at B = 1 and print it; ``{"skipped": reason}`` when not measured."""
    if args.no_mpe:
        return {"skipped": "--no-mpe"}
    if importlib.util.find_spec("mpe2") is None:
        reason = 'mpe2 is not installed (pip install -e ".[bench]")'
        print(f"MPE simple_tag peer skipped: {reason}")
        return {"skipped": reason}
    steps = args.mpe_steps
    rows = measure_throughput(mpe_bench(max_cycles=steps), [1], steps=steps,
                              repeats=args.repeats, warmup=args.warmup)
    name = mpe_simple_tag()[0]
    print(f"MPE {name} (mpe2 {importlib.metadata.version('mpe2')}, PettingZoo parallel, "
          f"{MPE_TAG['num_adversaries']} adversaries + {MPE_TAG['num_good']} good, no obstacles, "
          f"continuous), B = 1, {steps} steps × {args.repeats} repeats (median), random actions; "
          "agent-steps count all 11 agents")
    print(format_rows(rows, None))
    return {"name": f"mpe2 {name} parallel_env",
            "config": {**MPE_TAG, "continuous_actions": True, "max_cycles": steps}, "rows": rows}


# ------------------------------------------------------------------------------------ memory
def _rss_kib() -> tuple[int, int]:
    """(current, peak) resident set size of this process in KiB."""
    values = {}
    try:
        with open("/proc/self/status", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    values[line[:5]] = int(line.split()[1])
    except OSError:
        pass
    if len(values) == 2:
        return values["VmRSS"], values["VmHWM"]
    import resource  # not Linux: only the peak is known (bytes on macOS, KiB elsewhere)

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    peak = peak // 1024 if sys.platform == "darwin" else peak
    return peak, peak


def memory_child(num_envs: int, steps: int) -> None:
    """Body of the memory subprocess: print the RSS growth (JSON) of building
    ``GuardiansBatch(GuardiansConfig(alert=True), num_envs)``, resetting and stepping it."""
    from mozzie_envs.guardians import layout
    from mozzie_envs.guardians.batch import GuardiansBatch
    from mozzie_envs.guardians.config import GuardiansConfig

    config = GuardiansConfig(alert=True)
    actions = np.random.default_rng(0).uniform(
        -1.0, 1.0, (num_envs, config.n_guardians, layout.action_size(config.alert)))
    try:  # reset the peak to the current RSS (Linux), so that import peaks do not count
        with open("/proc/self/clear_refs", "w", encoding="ascii") as handle:
            handle.write("5")
    except OSError:
        pass
    base, _ = _rss_kib()
    start = time.perf_counter()
    batch = GuardiansBatch(config, num_envs)
    batch.reset(seed=0)
    for _ in range(steps):
        batch.step(actions)
    seconds = time.perf_counter() - start
    current, peak = _rss_kib()
    print(json.dumps({"num_envs": num_envs, "steps": steps, "seconds": seconds,
                      "baseline_bytes": base * 1024, "final_growth_bytes": (current - base) * 1024,
                      "peak_growth_bytes": (peak - base) * 1024}))


def measure_memory(num_envs: int, steps: int, timeout: float = 600.0) -> dict[str, Any]:
    """Run :func:`memory_child` in a fresh interpreter; its result, or ``{"skipped": reason}``."""
    root = Path(__file__).resolve().parents[2]  # the checkout (eval/speed/ is two below)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
    code = (f"from mozzie_eval.speed.throughput import memory_child; "
            f"memory_child({num_envs}, {steps})")
    try:
        proc = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, text=True,
                              capture_output=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"skipped": f"memory probe ran past {timeout:.0f} s"}
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ["no output"]
        return {"skipped": f"memory probe failed (exit {proc.returncode}): {tail[0]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_memory(args: argparse.Namespace) -> dict[str, Any]:
    """Measure and print the guardians batch's memory at ``--memory-envs``."""
    if args.no_memory:
        return {"skipped": "--no-memory"}
    result = measure_memory(args.memory_envs, args.memory_steps)
    if "skipped" in result:
        print(f"memory skipped: {result['skipped']}")
    else:
        print(f"GuardiansBatch(GuardiansConfig(alert=True), {result['num_envs']}), reset + "
              f"{result['steps']} steps in a fresh process: RSS growth peak "
              f"{result['peak_growth_bytes'] / 2**20:,.0f} MiB, final "
              f"{result['final_growth_bytes'] / 2**20:,.0f} MiB "
              f"(over {result['baseline_bytes'] / 2**20:,.0f} MiB after imports)")
    return result


# --------------------------------------------------------------------------------------- PPO
def ppo_config():
    """The PPO task: the guardians with N_P = 10, K = 10, one scripted intruder, alert on
    (Table 5.1 otherwise; episodes end and autoreset while training)."""
    from mozzie_envs.guardians.config import GuardiansConfig

    return GuardiansConfig(n_guardians=10, k_neighbors=10, n_intruders=1, alert=True)


def make_shared_vec_env(config, num_envs: int, seed: int):
    """Our VecEnv: one batched core, B·N_P parameter-shared rows."""
    from mozzie_envs.sb3 import SharedVecEnv

    return SharedVecEnv(config, num_envs, team="guardians", seed=seed)


def make_supersuit_vec_env(config, num_envs: int, seed: int):
    """The usual PettingZoo route: SuperSuit's Markov vector env of ``guardians_v1``
    (black death: a capturing guardian leaves), concatenated B times, SB3 base class."""
    import supersuit

    from mozzie_envs import guardians_v1

    parallel = supersuit.black_death_v3(guardians_v1.parallel_env(config=config))
    vec = supersuit.concat_vec_envs_v1(supersuit.pettingzoo_env_to_vec_env_v1(parallel),
                                       num_vec_envs=num_envs, num_cpus=0,
                                       base_class="stable_baselines3")
    vec.venv.reset(seed=seed)  # copy i gets seed + i; SB3 itself resets without a seed
    return vec


#: name → (label, factory(config, num_envs, seed) → SB3 VecEnv of B·N_P rows).
PPO_BACKENDS: dict[str, tuple[str, Callable[..., Any]]] = {
    "shared_vec_env": ("SharedVecEnv", make_shared_vec_env),
    "supersuit": ("SuperSuit", make_supersuit_vec_env),
}


def vec_env_bench(vec, agents_per_env: int) -> Callable[[int], Bench]:
    """Benchmark factory stepping an already built SB3 VecEnv on random actions (cycled pool);
    ``num_envs`` is the number of environments behind its rows."""

    def make(num_envs: int) -> Bench:
        shape = (vec.num_envs,) + vec.action_space.shape

        def sample(rng: np.random.Generator, steps: int) -> CyclicActions:
            pool = rng.uniform(-1.0, 1.0, (min(steps, ACTION_POOL),) + shape)
            return CyclicActions(pool.astype(np.float32), steps)

        return Bench(num_envs=num_envs, agents_per_env=agents_per_env, reset=vec.reset,
                     step=vec.step, sample=sample)

    return make


def make_ppo(vec, seed: int = 0):
    """SB3 PPO with :data:`PPO_HYPERPARAMETERS` on ``vec``, global seeds set first (SuperSuit's
    VecEnv has no ``seed``, so PPO's own ``seed=`` cannot be used)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    set_random_seed(seed)
    kwargs = dict(PPO_HYPERPARAMETERS)
    return PPO(kwargs.pop("policy"), vec, verbose=0, **kwargs)


def time_ppo(models: dict[str, Any], timesteps: int, repeats: int,
             warmup: int) -> dict[str, dict[str, Any]]:
    """Median samples/s of ``model.learn(timesteps)`` per model, repetitions interleaved across
    models (so drifting machine load hits all alike); warm-up learns one rollout each."""
    results = {name: {"seconds": [], "timesteps": []} for name in models}
    for _ in range(warmup):
        for model in models.values():
            model.learn(total_timesteps=model.n_steps * model.n_envs)
    for _ in range(repeats):
        for name, model in models.items():
            start = time.perf_counter()
            model.learn(total_timesteps=timesteps, reset_num_timesteps=True)
            results[name]["seconds"].append(time.perf_counter() - start)
            results[name]["timesteps"].append(model.num_timesteps)
    for result in results.values():
        result["samples_per_s"] = statistics.median(
            n / t for n, t in zip(result["timesteps"], result["seconds"], strict=True))
    return results


def _ratio(results: dict[str, dict[str, Any]], key: str) -> float | None:
    """SharedVecEnv ÷ SuperSuit of ``key``, when both were measured."""
    ours, theirs = results.get("shared_vec_env", {}), results.get("supersuit", {})
    if key in ours and key in theirs:
        return ours[key] / theirs[key]
    return None


def format_ppo(results: dict[str, dict[str, Any]], rows: int) -> str:
    """Table of PPO samples/s and VecEnv rows/s per backend, with the ratio line."""
    lines = []
    for name, (label, _) in PPO_BACKENDS.items():
        result = results[name]
        if "skipped" in result:
            lines.append([label, "skipped", "skipped", "-"])
        else:
            lines.append([label, f"{result['samples_per_s']:,.0f}",
                          f"{result['vec_env_rows_per_s']:,.0f}", str(rows)])
    ratios = [_ratio(results, "samples_per_s"), _ratio(results, "vec_env_rows_per_s")]
    lines.append(["ratio"] + ["-" if r is None else f"{r:.2f}×" for r in ratios] + [""])
    return format_table(["backend", "PPO samples/s", "VecEnv rows/s (random)", "rows"], lines)


def run_ppo(args: argparse.Namespace) -> dict[str, Any]:
    """PPO training throughput through :data:`PPO_BACKENDS`, printed; a skip when unavailable."""
    if not args.ppo:
        return {"skipped": "--no-ppo"}
    if importlib.util.find_spec("stable_baselines3") is None:
        reason = 'stable-baselines3 is not installed (pip install -e ".[bench]")'
        print(f"PPO throughput skipped: {reason}")
        return {"skipped": reason}
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(args.torch_threads)
    try:
        return _run_ppo(args, torch.get_num_threads())
    finally:
        torch.set_num_threads(threads)


def _run_ppo(args: argparse.Namespace, torch_threads: int) -> dict[str, Any]:
    """Body of :func:`run_ppo`, with torch's threads set."""
    config, num_envs = ppo_config(), args.ppo_envs
    rows = num_envs * config.n_guardians
    results: dict[str, dict[str, Any]] = {}
    vecs, models = {}, {}
    for name, (label, make) in PPO_BACKENDS.items():
        try:
            vecs[name] = make(config, num_envs, seed=0)
        except Exception as exc:  # missing package or a VecEnv still being written: skip it
            results[name] = {"skipped": f"{label} unavailable: {type(exc).__name__}: {exc}"}
            print(f"PPO backend {label} skipped: {results[name]['skipped']}")
            continue
        timing = {"steps": args.guardians_steps, "repeats": args.repeats, "warmup": args.warmup}
        row = measure_throughput(vec_env_bench(vecs[name], config.n_guardians), [num_envs],
                                 **timing)[0]
        results[name] = {"label": label, "vec_env": row,
                         "vec_env_rows_per_s": row["agent_steps_per_s"]}
        models[name] = make_ppo(vecs[name])
    if models:
        for name, timed in time_ppo(models, args.ppo_timesteps, args.ppo_repeats,
                                    args.warmup).items():
            results[name].update(timed)
    for vec in vecs.values():
        vec.close()
    report = {"config": config.to_dict(), "hyperparameters": PPO_HYPERPARAMETERS,
              "num_envs": num_envs, "rows": rows, "timesteps": args.ppo_timesteps,
              "repeats": args.ppo_repeats, "torch_threads": torch_threads,
              "backends": results, "ratio": _ratio(results, "samples_per_s"),
              "vec_env_ratio": _ratio(results, "vec_env_rows_per_s")}
    hyper = ", ".join(f"{k}={v}" for k, v in PPO_HYPERPARAMETERS.items())
    print(f"SB3 PPO ({hyper}, torch threads: {report['torch_threads']}) on the guardians "
          f"(N_P=10, K=10, alert on), B={num_envs} ({rows} rows), {args.ppo_timesteps:,} "
          f"timesteps × {args.ppo_repeats} (median); VecEnv alone: {args.guardians_steps} steps "
          f"× {args.repeats}")
    print(format_ppo(results, rows))
    return report


# ----------------------------------------------------------------------------------- targets
def best_row(rows: list[dict[str, Any]] | None, key: str,
             min_envs: int = 1) -> dict[str, Any] | None:
    """The row with the largest ``key`` among those with B ≥ ``min_envs`` (None: no such row)."""
    rows = [row for row in rows or [] if row["num_envs"] >= min_envs]
    return max(rows, key=lambda row: row[key]) if rows else None


def _target(name: str, value: float | None, threshold: float, unit: str, higher: bool,
            detail: str) -> dict[str, Any]:
    """One checked target: PASS/FAIL against ``threshold`` (SKIP when ``value`` is None)."""
    if value is None:
        status = "SKIP"
    else:
        status = "PASS" if (value >= threshold if higher else value < threshold) else "FAIL"
    return {"name": name, "value": value, "threshold": threshold, "unit": unit,
            "rule": ">=" if higher else "<", "status": status, "detail": detail}


def evaluate_targets(pursuit: list[dict[str, Any]] | None,
                     guardians: list[dict[str, Any]] | None,
                     face: list[dict[str, Any]] | None, mpe: dict[str, Any] | None,
                     memory: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The project's throughput and memory targets, checked on one run's measurements.

    ``pursuit``/``guardians``/``face`` are :func:`measure_throughput` rows, ``mpe`` the
    :func:`run_mpe` report and ``memory`` the :func:`measure_memory` result (any may be None).
    """
    mpe_row = (mpe or {}).get("rows", [None])[0]
    mpe_rate = mpe_row["agent_steps_per_s"] if mpe_row else None
    targets = []
    core = best_row(guardians, "agent_steps_per_s", BATCHED_MIN_ENVS)
    face_row = best_row(face, "agent_steps_per_s")
    for name, row, threshold in (
            (f"guardians batch (B >= {BATCHED_MIN_ENVS}) / MPE simple_tag, agent-steps/s", core,
             GUARDIANS_VS_MPE),
            ("guardians parallel_env (B = 1, dicts) / MPE simple_tag, agent-steps/s", face_row,
             FACE_VS_MPE)):
        if row is None or mpe_rate is None:
            missing = "MPE peer" if mpe_rate is None else "such measurement"
            targets.append(_target(name, None, threshold, "x", True, f"no {missing} in this run"))
            continue
        detail = (f"{row['agent_steps_per_s']:,.0f} at B = {row['num_envs']} vs "
                  f"{mpe_rate:,.0f} agent-steps/s")
        targets.append(_target(name, row["agent_steps_per_s"] / mpe_rate, threshold, "x", True,
                               detail))
    small, large = row_at(guardians, BATCHED_MIN_ENVS), row_at(guardians, CURVE_ENVS)
    name = (f"guardians batch agent-steps/s at B = {CURVE_ENVS} / at B = {BATCHED_MIN_ENVS} "
            "(the rate does not fall with the batch)")
    if small is None or large is None:
        targets.append(_target(name, None, CURVE_MIN_RATIO, "x", True,
                               f"B = {BATCHED_MIN_ENVS} and B = {CURVE_ENVS} not both measured "
                               "in this run"))
    else:
        ratio, interval = paired_ratio(large, small)
        spread = ("" if interval is None else f"median of {len(large['seconds'])} rounds' "
                  f"ratios, 95 % interval [{interval[0]:.2f}, {interval[1]:.2f}]; ")
        targets.append(_target(name, ratio, CURVE_MIN_RATIO, "x", True,
                               f"{spread}medians {large['agent_steps_per_s']:,.0f} vs "
                               f"{small['agent_steps_per_s']:,.0f} agent-steps/s"))
    row = best_row(pursuit, "env_steps_per_s", BATCHED_MIN_ENVS)
    targets.append(_target(
        f"pursuit batch (B >= {BATCHED_MIN_ENVS}), env-steps/s",
        row["env_steps_per_s"] if row else None, PURSUIT_ENV_STEPS, "env-steps/s", True,
        f"at B = {row['num_envs']}" if row else f"no B >= {BATCHED_MIN_ENVS} in this run"))
    memory = memory or {"skipped": "not measured"}
    value = None
    if "peak_growth_bytes" not in memory:
        detail = memory.get("skipped", "not measured")
    elif memory["num_envs"] < MEMORY_ENVS:
        detail = f"measured at B = {memory['num_envs']}, the target is at B = {MEMORY_ENVS}"
    else:
        value = memory["peak_growth_bytes"] / GIB
        detail = (f"peak RSS growth at B = {memory['num_envs']} "
                  f"(final {memory['final_growth_bytes'] / GIB:.3f} GiB)")
    targets.append(_target(f"guardians batch memory at B = {MEMORY_ENVS:,}, GiB", value,
                           MEMORY_GIB, "GiB", False, detail))
    return targets


def format_targets(targets: list[dict[str, Any]]) -> str:
    """One ``PASS|FAIL|SKIP  name: value (target rule threshold) — detail`` line per target."""
    lines = []
    for t in targets:
        unit = "×" if t["unit"] == "x" else f" {t['unit']}"
        rule = "≥" if t["rule"] == ">=" else "<"
        digits = {"GiB": 3, "x": 1 if abs(t["value"] or 0) >= 10 else 2}.get(t["unit"], 0)
        value = "-" if t["value"] is None else f"{t['value']:,.{digits}f}"
        lines.append(f"{t['status']}  {t['name']}: {value}{'' if t['value'] is None else unit} "
                     f"(target {rule} {t['threshold']:,g}{unit}) — {t['detail']}")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-throughput",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="results folder; writes <out>/throughput/<env>.json and summary.json")
    parser.add_argument("--envs", nargs="+", choices=ENVS, default=list(ENVS),
                        help="environments to time (default: pursuit guardians)")
    parser.add_argument("--quick", action="store_true",
                        help="smaller defaults: sizes 1 1024, 100 steps, 3 repeats, "
                             "5,120 PPO timesteps × 2")
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help="batch sizes B (default: 1 32 1024 8192)")
    parser.add_argument("--steps", type=int, default=None,
                        help="steps per repetition (default: 500)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timed repetitions (median; default 5)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed repetitions first")
    parser.add_argument("--curve-rounds", type=int, default=None,
                        help="timed rounds of the guardians core, every size in turn (its "
                             "table and B curve; default 20, --quick 3)")
    parser.add_argument("--noise", default="none", choices=("none", "hovercraft"),
                        help="measurement noise of the timed configuration")
    parser.add_argument("--no-peer", action="store_true", help="skip the CartPole peer")
    parser.add_argument("--guardians-steps", type=int, default=None,
                        help="steps per guardians repetition (default: min(--steps, 100))")
    parser.add_argument("--no-face", action="store_true",
                        help="skip the guardians PettingZoo parallel_env at B = 1")
    parser.add_argument("--no-mpe", action="store_true", help="skip the MPE simple_tag peer")
    parser.add_argument("--mpe-steps", type=int, default=None,
                        help="steps per MPE repetition (default: --steps)")
    parser.add_argument("--no-memory", action="store_true", help="skip the memory subprocess")
    parser.add_argument("--rllib", action=argparse.BooleanOptionalAction, default=None,
                        help="sample the guardians through RLlib's env runner, on the plain "
                             "PettingZoo face and on the batched core, beside SharedVecEnv "
                             "(default: on when ray[rllib] is importable)")
    parser.add_argument("--rllib-envs", type=int, nargs="+", default=[1, 8, 32],
                        help="environments B per RLlib env runner (default: 1 8 32)")
    parser.add_argument("--rllib-steps", type=int, default=None,
                        help="timed env steps per RLlib row (default 4000; --quick: 400)")
    parser.add_argument("--np-curve", type=int, nargs="+", default=list(NP_CURVE),
                        help="swarm sizes N_P of the guardians' cost curve (default: "
                             f"{' '.join(map(str, NP_CURVE))}); --np-curve 0 skips it")
    parser.add_argument("--np-agents", type=int, default=None,
                        help="guardians per batch on the N_P curve, B = this // N_P (default: "
                             f"{NP_CURVE_AGENTS:,}; --quick: 3,000)")
    parser.add_argument("--memory-envs", type=int, default=MEMORY_ENVS,
                        help=f"B of the memory measurement (default: {MEMORY_ENVS})")
    parser.add_argument("--memory-steps", type=int, default=5,
                        help="steps after the reset in the memory measurement (default: 5)")
    parser.add_argument("--ppo", action=argparse.BooleanOptionalAction, default=None,
                        help="time SB3 PPO through SharedVecEnv and SuperSuit "
                             "(default: on when stable-baselines3 is importable)")
    parser.add_argument("--ppo-envs", type=int, default=8,
                        help="environments B behind the PPO VecEnvs (B·N_P rows; default: 8)")
    parser.add_argument("--ppo-timesteps", type=int, default=None,
                        help="timesteps per PPO repetition (default: 20000)")
    parser.add_argument("--ppo-repeats", type=int, default=None,
                        help="timed PPO repetitions per backend (default: 5)")
    parser.add_argument("--torch-threads", type=int, default=1,
                        help="torch intra-op threads while timing PPO (default: 1; the MLP is "
                             "too small to gain from more, and on a loaded machine spinning "
                             "OpenMP threads slowed PPO 100x here)")
    args = parser.parse_args(argv)
    for name, (full, quick) in SIZED_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, quick if args.quick else full)
    if args.guardians_steps is None:
        args.guardians_steps = min(args.steps, 100)
    if args.mpe_steps is None:
        args.mpe_steps = args.steps
    if args.ppo is None:
        args.ppo = importlib.util.find_spec("stable_baselines3") is not None
    if args.rllib is None:
        args.rllib = importlib.util.find_spec("ray") is not None
    if args.rllib_steps is None:
        args.rllib_steps = 400 if args.quick else 4000
    if args.rllib_steps < 1 or min(args.rllib_envs) < 1:
        parser.error("--rllib-steps and every --rllib-envs value must be >= 1")
    for name in ("steps", "repeats", "curve_rounds", "guardians_steps", "mpe_steps",
                 "memory_envs", "ppo_envs",
                 "ppo_timesteps", "ppo_repeats", "torch_threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}={getattr(args, name)} must be >= 1")
    if args.np_curve == [0]:
        args.np_curve = []
    if min(args.np_curve, default=1) < 1 or args.np_agents < 1:
        parser.error("every --np-curve size and --np-agents must be >= 1 (--np-curve 0 skips)")
    if args.warmup < 0 or args.memory_steps < 0 or min(args.sizes) < 1:
        parser.error("--warmup and --memory-steps must be >= 0 and every --sizes value >= 1")
    return args


def run_pursuit(args: argparse.Namespace, machine: dict[str, Any]) -> dict[str, Any]:
    """Time the pursuit batch (and the peer), print the table, write pursuit.json; returns it."""
    # The default configuration's horizon (1000 steps) must cover a repetition, or episodes
    # would run past truncation; lengthen it rather than time post-episode steps.
    config = PursuitConfig(noise=args.noise)
    if args.steps > config.max_steps:
        config = dataclasses.replace(config, max_time=args.steps * config.dt)
    timing = {"steps": args.steps, "repeats": args.repeats, "warmup": args.warmup}
    rows = measure_throughput(pursuit_bench(config), args.sizes, **timing)
    peer = None if args.no_peer else measure_throughput(cartpole_bench(), args.sizes, **timing)
    print(f"PursuitBatch.step, noise={args.noise}, {args.steps} steps × {args.repeats} repeats "
          "(median), random normalised actions")
    print(format_rows(rows, peer))
    report = {
        "script": "mozzie_eval.speed.throughput",
        "version": mozzie_envs.__version__,
        "machine": machine,
        "config": config.to_dict(),
        "pursuit": rows,
        "peer": None if peer is None else {"name": "gymnasium CartPoleVectorEnv", "rows": peer},
    }
    path = write_json_atomic(args.out / "throughput" / "pursuit.json", report)
    print(f"wrote {path}")
    return report


def run_face(args: argparse.Namespace) -> list[dict[str, Any]] | None:
    """Time the guardians' PettingZoo face at B = 1 (None with ``--no-face``)."""
    if args.no_face:
        return None
    steps = args.guardians_steps
    return measure_throughput(guardians_face_bench(guardians_config(steps)), [1], steps=steps,
                              repeats=args.repeats, warmup=args.warmup)


def run_guardians(args: argparse.Namespace, machine: dict[str, Any],
                  face: list[dict[str, Any]] | None) -> dict[str, Any]:
    """Time the guardians batch, print it with the face's rows (:func:`run_face`), write
    guardians.json."""
    steps = args.guardians_steps
    config = guardians_config(steps)
    timing = {"steps": steps, "repeats": args.curve_rounds, "warmup": args.warmup}
    rows = measure_throughput(guardians_bench(config), args.sizes, **timing, interleave=True)
    print(f"GuardiansBatch(copy=False).step, N_P={config.n_guardians}, K={config.k_neighbors}, "
          f"N_T={config.n_intruders}, alert on, {steps} steps × {args.curve_rounds} rounds of "
          "every size in turn (median; vs B: median of the rounds' ratios), random actions; "
          "agent-steps count the guardians")
    print(format_rows(rows, None, BATCHED_MIN_ENVS))
    if face:
        print("guardians_v1.parallel_env (PettingZoo, dictionaries), B = 1:")
        print(format_rows(face, None))
    report = {
        "script": "mozzie_eval.speed.throughput",
        "version": mozzie_envs.__version__,
        "machine": machine,
        "config": config.to_dict(),
        "copy": False,
        "guardians": rows,
        "parallel_env": face,
    }
    path = write_json_atomic(args.out / "throughput" / "guardians.json", report)
    print(f"wrote {path}")
    return report


def run_np_curve(args: argparse.Namespace) -> list[dict[str, Any]] | None:
    """Time the guardians' N_P curve (:func:`measure_np_curve`), print it, write
    np_curve.json; None with ``--np-curve 0``."""
    if not args.np_curve:
        return None
    steps = args.guardians_steps
    rows = measure_np_curve(args.np_curve, args.np_agents, steps, args.repeats, args.warmup)
    print(f"GuardiansBatch(copy=False).step by swarm size, B·N_P ≈ {args.np_agents:,} guardians, "
          f"K=10, N_T=1, alert on, {steps} steps × {args.repeats} rounds of every setting in "
          "turn (median), random actions")
    print(format_np_curve(rows))
    path = write_json_atomic(args.out / "throughput" / "np_curve.json",
                             {"script": "mozzie_eval.speed.throughput",
                              "version": mozzie_envs.__version__, "rows": rows})
    print(f"wrote {path}")
    return rows


def run_rllib(args: argparse.Namespace) -> dict[str, Any]:
    """Time RLlib's sampling of the guardians (:func:`mozzie_eval.speed.rllib_throughput.run_rllib`:
    the plain face, the batched core, SharedVecEnv) at each ``--rllib-envs``, print it, write
    rllib.json; ``{"skipped": reason}`` without ``--rllib``."""
    if not args.rllib:
        print("RLlib sampling skipped (--no-rllib, or ray[rllib] is not installed)")
        return {"skipped": "--no-rllib or ray[rllib] not installed"}
    from mozzie_eval.speed import rllib_throughput

    rows = [row for num_envs in args.rllib_envs
            for row in _rllib_rows(rllib_throughput.run_rllib(args.rllib_steps, num_envs))]
    print(f"guardians sampled through RLlib's env runner (N_P=10, K=10, alert on, random "
          f"actions, {args.rllib_steps} env steps a row) against SharedVecEnv stepped directly:")
    print(rllib_throughput.format_rows(rows))
    report = {"script": "mozzie_eval.speed.throughput", "version": mozzie_envs.__version__,
              "steps": args.rllib_steps, "rows": rows}
    path = write_json_atomic(args.out / "throughput" / "rllib.json", report)
    print(f"wrote {path}")
    return report


def _rllib_rows(rows: dict[str, Any]) -> list[dict[str, Any]]:
    """The rows of one B in the order plain, batched, SharedVecEnv."""
    return [rows[name] for name in ("rllib_plain", "rllib_batched", "shared_vec_env")]


def run_summary(args: argparse.Namespace, out: dict[str, Any]) -> dict[str, Any]:
    """Check the targets on this run's numbers, print them, write summary.json; returns it."""
    pursuit, guardians = out["pursuit"] or {}, out["guardians"] or {}
    targets = evaluate_targets(pursuit.get("pursuit"), guardians.get("guardians"),
                               guardians.get("parallel_env"), out["mpe"], out["memory"])
    targets.append(np_curve_target(out["np_curve"]))
    print("targets (all numbers from this run):")
    print(format_targets(targets))
    summary = {
        "script": "mozzie_eval.speed.throughput",
        "version": mozzie_envs.__version__,
        "machine": out["machine"],
        "settings": vars(args),
        "pursuit": pursuit.get("pursuit"),
        "cartpole_peer": pursuit.get("peer"),
        "guardians": guardians.get("guardians"),
        "parallel_env": guardians.get("parallel_env"),
        "guardians_config": guardians.get("config"),
        "mpe": out["mpe"],
        "memory": out["memory"],
        "ppo": out["ppo"],
        "np_curve": out["np_curve"],
        "rllib": out["rllib"],
        "targets": targets,
    }
    path = write_json_atomic(args.out / "throughput" / "summary.json", summary)
    print(f"wrote {path}")
    return summary


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Time the chosen environments (and, with the guardians, the MPE peer, the memory and PPO),
    print their tables and the targets, write their JSON files and summary.json.

    Returns ``{"machine", "pursuit", "guardians", "mpe", "memory", "ppo", "np_curve", "rllib",
    "summary"}`` (the reports; None for parts not run with these ``--envs``).
    """
    args = parse_args(argv)
    machine = machine_info()
    print(f"machine: {machine['cpu_model']}, {machine['usable_cores']} usable cores "
          f"({machine['cpu_count']} total); Python {machine['python']}, numpy {machine['numpy']}")
    print("libraries: " + ", ".join(f"{name} {version or '(not installed)'}"
                                    for name, version in machine["libraries"].items()))
    out: dict[str, Any] = {"machine": machine, "pursuit": None, "guardians": None, "mpe": None,
                           "memory": None, "ppo": None, "np_curve": None, "rllib": None}
    face = None
    if "guardians" in args.envs:
        # The one-environment faces first, ours and the peer alike: after the large batches
        # (GiBs allocated and freed) the same B = 1 code ran up to 1.5x slower in one process.
        out["mpe"] = run_mpe(args)
        face = run_face(args)
        # Before the large batches too: after them the N_P curve's small batches ran slower.
        out["np_curve"] = run_np_curve(args)
    if "pursuit" in args.envs:
        out["pursuit"] = run_pursuit(args, machine)
    if "guardians" in args.envs:
        out["guardians"] = run_guardians(args, machine, face)
        out["rllib"] = run_rllib(args)
        out["memory"] = run_memory(args)
        out["ppo"] = run_ppo(args)
    out["summary"] = run_summary(args, out)
    return out


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
