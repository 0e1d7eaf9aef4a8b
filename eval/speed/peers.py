"""The peer simulators timed beside ours: Gymnasium's vectorised CartPole (against the pursuit
batch) and PettingZoo MPE ``simple_tag`` of ``mpe2`` (against the guardians)."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import importlib.util
from collections.abc import Callable
from typing import Any

import numpy as np

from mozzie_eval.speed.timing import Bench, format_rows, measure_throughput

#: The peer: MPE simple_tag with 10 adversaries chasing 1 good agent, no obstacles.
MPE_TAG = {"num_adversaries": 10, "num_good": 1, "num_obstacles": 0}


def cartpole_bench(seed: int = 0) -> Callable[[int], Bench]:
    """Peer benchmark: Gymnasium's numpy-vectorised CartPole (one agent, autoreset inside)."""
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    def make(num_envs: int) -> Bench:
        env = CartPoleVectorEnv(num_envs=num_envs)
        return Bench(num_envs=num_envs, agents_per_env=1,
                     reset=lambda: env.reset(seed=seed), step=env.step,
                     sample=lambda rng, steps: rng.integers(0, 2, (steps, num_envs)))

    return make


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
