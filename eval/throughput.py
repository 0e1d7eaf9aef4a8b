"""Steps per second of the batched pursuit and guardians tasks, with a batched peer for scale.

Usage::

    python -m eval.throughput [--out results] [--envs pursuit guardians] [--sizes 1 32 1024 8192]
                              [--steps 500] [--guardians-steps 100] [--repeats 5]
                              [--noise none|hovercraft] [--no-peer] [--no-face]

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
The PettingZoo face ``guardians_v0.parallel_env()`` (agent-name dictionaries, float32 arrays) is
timed at B = 1 the same way, unless ``--no-face``. Each repetition is ``--guardians-steps`` steps
(default: ``min(--steps, 100)``; one step at B = 8192 takes of the order of 0.1 s). Writes
``<out>/throughput/guardians.json``.

:func:`measure_throughput` and :class:`Bench` are the reusable part: any batched environment (or
face) becomes a benchmark by wrapping its reset and step.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from eval.io import write_json_atomic
from mozzie_envs.pursuit.batch import ACT_DIM
from mozzie_envs.pursuit.config import PursuitConfig

DEFAULT_SIZES = (1, 32, 1024, 8192)
ENVS = ("pursuit", "guardians")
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
                       repeats: int = 5, warmup: int = 1, seed: int = 0) -> list[dict[str, Any]]:
    """Median env-steps/s and agent-steps/s of ``make_bench(B).step`` for each B in ``sizes``."""
    rows = []
    for size in sizes:
        bench = make_bench(size)
        actions = bench.sample(np.random.default_rng(seed), steps)
        times = time_repeats(bench, actions, steps, repeats, warmup)
        median = statistics.median(times)
        env_steps = size * steps / median
        rows.append({
            "num_envs": size, "steps": steps, "repeats": repeats, "warmup": warmup,
            "seconds": times, "median_seconds": median,
            "step_us": median / steps * 1e6,
            "env_steps_per_s": env_steps,
            "agent_steps_per_s": env_steps * bench.agents_per_env,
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


def guardians_bench(config, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for ``GuardiansBatch`` (uniform actions in [−1, 1], cycled pool)."""
    from mozzie_envs.guardians.batch import GuardiansBatch

    def make(num_envs: int) -> Bench:
        batch = GuardiansBatch(config, num_envs)
        shape = (num_envs, config.n_guardians, batch.act_size)

        def sample(rng: np.random.Generator, steps: int) -> CyclicActions:
            pool = rng.uniform(-1.0, 1.0, (min(steps, ACTION_POOL),) + shape)
            return CyclicActions(pool, steps)

        return Bench(num_envs=num_envs, agents_per_env=config.n_guardians,
                     reset=lambda: batch.reset(seed=seed), step=batch.step, sample=sample)

    return make


def guardians_face_bench(config, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for the PettingZoo face ``guardians_v0.parallel_env`` (B = 1 only),
    stepped with agent-name dictionaries of float32 actions."""
    from mozzie_envs import guardians_v0

    def make(num_envs: int) -> Bench:
        if num_envs != 1:
            raise ValueError(f"the parallel_env face is one environment, not {num_envs}")
        env = guardians_v0.parallel_env(config=config)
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


def machine_info() -> dict[str, Any]:
    """Where the numbers come from: cores, CPU model, Python and numpy versions."""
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
            "numpy": np.__version__, "mozzie_envs": mozzie_envs.__version__}


def format_rows(rows: list[dict[str, Any]], peer: list[dict[str, Any]] | None) -> str:
    """Fixed-width table, with the peer's env-steps/s and the ratio when measured."""
    header = ["B", "µs/step", "env-steps/s", "agent-steps/s"]
    if peer:
        header += ["CartPole env-steps/s", "ratio"]
    lines = [header]
    for i, row in enumerate(rows):
        cells = [str(row["num_envs"]), f"{row['step_us']:.1f}", f"{row['env_steps_per_s']:,.0f}",
                 f"{row['agent_steps_per_s']:,.0f}"]
        if peer:
            other = peer[i]["env_steps_per_s"]
            cells += [f"{other:,.0f}", f"{row['env_steps_per_s'] / other:.2f}"]
        lines.append(cells)
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(text)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m eval.throughput",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="results folder; writes <out>/throughput/<env>.json")
    parser.add_argument("--envs", nargs="+", choices=ENVS, default=list(ENVS),
                        help="environments to time (default: pursuit guardians)")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES),
                        help="batch sizes B (default: 1 32 1024 8192)")
    parser.add_argument("--steps", type=int, default=500,
                        help="steps per repetition (default: 500)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repetitions (median)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed repetitions first")
    parser.add_argument("--noise", default="none", choices=("none", "hovercraft"),
                        help="measurement noise of the timed configuration")
    parser.add_argument("--no-peer", action="store_true", help="skip the CartPole peer")
    parser.add_argument("--guardians-steps", type=int, default=None,
                        help="steps per guardians repetition (default: min(--steps, 100))")
    parser.add_argument("--no-face", action="store_true",
                        help="skip the guardians PettingZoo parallel_env at B = 1")
    args = parser.parse_args(argv)
    if args.guardians_steps is None:
        args.guardians_steps = min(args.steps, 100)
    for name in ("steps", "repeats", "guardians_steps"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}={getattr(args, name)} must be >= 1")
    if args.warmup < 0 or min(args.sizes) < 1:
        parser.error("--warmup must be >= 0 and every --sizes value >= 1")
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
        "script": "eval.throughput",
        "version": mozzie_envs.__version__,
        "machine": machine,
        "config": config.to_dict(),
        "pursuit": rows,
        "peer": None if peer is None else {"name": "gymnasium CartPoleVectorEnv", "rows": peer},
    }
    path = write_json_atomic(args.out / "throughput" / "pursuit.json", report)
    print(f"wrote {path}")
    return report


def run_guardians(args: argparse.Namespace, machine: dict[str, Any]) -> dict[str, Any]:
    """Time the guardians batch and its PettingZoo face, print the table, write guardians.json."""
    steps = args.guardians_steps
    config = guardians_config(steps)
    timing = {"steps": steps, "repeats": args.repeats, "warmup": args.warmup}
    rows = measure_throughput(guardians_bench(config), args.sizes, **timing)
    face = None if args.no_face else measure_throughput(guardians_face_bench(config), [1],
                                                        **timing)
    print(f"GuardiansBatch.step, N_P={config.n_guardians}, K={config.k_neighbors}, "
          f"N_T={config.n_intruders}, alert on, {steps} steps × {args.repeats} repeats (median), "
          "random actions; agent-steps count the guardians")
    print(format_rows(rows, None))
    if face:
        print("guardians_v0.parallel_env (PettingZoo, dictionaries), B = 1:")
        print(format_rows(face, None))
    report = {
        "script": "eval.throughput",
        "version": mozzie_envs.__version__,
        "machine": machine,
        "config": config.to_dict(),
        "guardians": rows,
        "parallel_env": face,
    }
    path = write_json_atomic(args.out / "throughput" / "guardians.json", report)
    print(f"wrote {path}")
    return report


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Time the chosen environments, print their tables, write their JSON files.

    Returns ``{"machine": ..., "pursuit": report or None, "guardians": report or None}``.
    """
    args = parse_args(argv)
    machine = machine_info()
    print(f"machine: {machine['cpu_model']}, {machine['usable_cores']} usable cores "
          f"({machine['cpu_count']} total); Python {machine['python']}, numpy {machine['numpy']}")
    out: dict[str, Any] = {"machine": machine, "pursuit": None, "guardians": None}
    if "pursuit" in args.envs:
        out["pursuit"] = run_pursuit(args, machine)
    if "guardians" in args.envs:
        out["guardians"] = run_guardians(args, machine)
    return out


if __name__ == "__main__":
    main()
