"""Our environments as benchmarks (:class:`~mozzie_eval.speed.timing.Bench` factories): the
batched pursuit and guardians cores, the guardians' PettingZoo face, and the timed guardians
configuration."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from mozzie_envs.pursuit.batch import ACT_DIM
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_eval.speed.timing import ACTION_POOL, Bench, CyclicActions


def pursuit_bench(config: PursuitConfig, seed: int = 0) -> Callable[[int], Bench]:
    """Benchmark factory for ``PursuitBatch`` (uniform actions in [−1, 1], scripted target)."""
    from mozzie_envs.pursuit.batch import PursuitBatch

    def make(num_envs: int) -> Bench:
        batch = PursuitBatch(config, num_envs)
        return Bench(num_envs=num_envs, agents_per_env=2,
                     reset=lambda: batch.reset(seed=seed), step=batch.step,
                     sample=lambda rng, steps: rng.uniform(-1.0, 1.0, (steps, num_envs, ACT_DIM)))

    return make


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
