"""Throughput of the guardians sampled through RLlib's env runner: plain face vs batched core.

Usage (RLlib's environment, ``pip install -e ".[rllib]"``)::

    python -m mozzie_eval.speed.rllib_throughput [--steps 4000] [--num-envs 1 8 32] [--seed 0]
        [--json F]

The task is :func:`mozzie_eval.speed.ppo.ppo_config` (N_P = 10, K = 10, one scripted intruder,
alert channel on; episodes end and autoreset) with the learners deciding every step
(``action_repeat`` 1, so an env step is one core step). Uniform random actions
(``env_runner.sample(num_timesteps=..., random_actions=True)``, no RLModule inference), after a
warm-up sample that also resets the environments. Rows, per number of environments B:

(a) ``rllib_plain``: RLlib's ``MultiAgentEnvRunner`` on B copies of the PettingZoo face
    (``ParallelPettingZooEnv``, RLlib's ``SyncVectorMultiAgentEnv``);
(b) ``rllib_batched``: :class:`mozzie_envs.rllib.BatchedEnvRunner`, one batched core for the B
    environments (:class:`~mozzie_envs.rllib.BatchedTaskVectorEnv`);
(c) ``shared_vec_env``: :class:`mozzie_envs.sb3.SharedVecEnv` stepped directly (no RLlib), the
    reference; where Stable-Baselines3 is not installed (RLlib's environment), the batched core
    it wraps (``GuardiansBatch`` with its autoreset), labelled ``core``.

Env-steps/s count environment steps (B per vector step); agent-steps/s count the guardians that
acted. A row whose library is missing is reported with ``skipped`` and its reason.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from mozzie_envs.tasks import Task, get_task
from mozzie_eval.speed.ppo import ppo_config

#: The RLlib env name of the timed task (registered in this process).
ENV_NAME = "mozzie_throughput_guardians"


def throughput_task() -> Task:
    """The timed task: the guardians task with :func:`ppo_config` and no action repeat."""
    return dataclasses.replace(get_task("guardians-gamma0.9"), config=ppo_config(),
                               action_repeat=1)


def _runner(batched: bool, num_envs: int, seed: int) -> Any:
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.multi_agent_env_runner import MultiAgentEnvRunner
    from ray.tune.registry import register_env

    from mozzie_envs.rllib import BatchedEnvRunner, make_plain_env, policy_mapping_fn

    register_env(ENV_NAME, make_plain_env)
    config = (PPOConfig()
              .environment(ENV_NAME, env_config={"task": throughput_task()},
                           disable_env_checking=True)
              .multi_agent(policies={"guardians"}, policy_mapping_fn=policy_mapping_fn)
              .env_runners(num_env_runners=0, num_envs_per_env_runner=num_envs)
              .rl_module(model_config={"fcnet_hiddens": [16]})
              .debugging(seed=seed))
    cls = BatchedEnvRunner if batched else MultiAgentEnvRunner
    return cls(config=config)


def _time_runner(runner: Any, steps: int) -> tuple[float, int, int]:
    runner.sample(num_timesteps=max(runner.num_envs, steps // 10), random_actions=True,
                  force_reset=True)  # warm-up: the reset and the first steps
    start = time.perf_counter()
    episodes = runner.sample(num_timesteps=steps, random_actions=True)
    seconds = time.perf_counter() - start
    env_steps = sum(e.env_steps() for e in episodes)
    agent_steps = sum(e.agent_steps() for e in episodes)
    return seconds, env_steps, agent_steps


def _time_direct(num_envs: int, steps: int, seed: int) -> tuple[str, float, int, int]:
    """(c): SharedVecEnv if SB3 is installed, else the batched core with its autoreset."""
    rng = np.random.default_rng(seed)
    calls = max(1, steps // num_envs)
    try:
        from mozzie_envs.sb3 import SharedVecEnv
    except ImportError:
        SharedVecEnv = None
    if SharedVecEnv is not None:
        env = SharedVecEnv(ppo_config(), num_envs, team="guardians", seed=seed)
        env.reset()
        pool = rng.uniform(-1, 1, (16, env.num_envs, env.action_space.shape[0]))
        for k in range(10):
            env.step(pool[k % 16])
        agents = 0
        start = time.perf_counter()
        for k in range(calls):
            _, _, _, infos = env.step(pool[k % 16])
        seconds = time.perf_counter() - start
        agents = calls * env.num_envs
        return "shared_vec_env", seconds, calls * num_envs, agents
    from mozzie_envs.guardians.batch import GuardiansBatch

    core = GuardiansBatch(ppo_config(), num_envs, copy=False)
    core.reset(seed=seed)
    pool = rng.uniform(-1, 1, (16, num_envs, core.n_guardians, core.act_size))
    agents = 0
    start = time.perf_counter()
    for k in range(calls):
        agents += int((~core.retired).sum())
        r = core.step(pool[k % 16])
        done = r.terminated | r.truncated
        if done.any():
            core.reset(None, envs=done)
    seconds = time.perf_counter() - start
    return "core", seconds, calls * num_envs, agents


def _row(name: str, num_envs: int, seconds: float, env_steps: int,
         agent_steps: int) -> dict[str, Any]:
    return {"name": name, "num_envs": num_envs, "env_steps": env_steps,
            "agent_steps": agent_steps, "seconds": seconds,
            "env_steps_per_s": env_steps / seconds, "agent_steps_per_s": agent_steps / seconds}


def run_rllib(steps: int, num_envs: int, seed: int = 0) -> dict[str, Any]:
    """Rows (a) ``rllib_plain``, (b) ``rllib_batched`` and (c) ``shared_vec_env``/``core``
    (see the module docstring) for ``steps`` env steps at B = ``num_envs``: a dict of name ->
    row (``env_steps_per_s``, ``agent_steps_per_s``, …, or ``skipped`` with the reason)."""
    for name, value, minimum in (("steps", steps, 1), ("num_envs", num_envs, 1),
                                 ("seed", seed, 0)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
                or value < minimum:
            raise ValueError(f"{name}={value!r} must be an integer >= {minimum}")
    rows: dict[str, Any] = {}
    try:
        import ray.rllib  # noqa: F401
        have_ray = True
    except ImportError:
        have_ray = False
    for name, batched in (("rllib_plain", False), ("rllib_batched", True)):
        if not have_ray:
            rows[name] = {"name": name, "num_envs": num_envs,
                          "skipped": "ray[rllib] is not installed (pip install -e '.[rllib]')"}
            continue
        runner = _runner(batched, num_envs, seed)
        try:
            rows[name] = _row(name, num_envs, *_time_runner(runner, steps))
        finally:
            runner.stop()
    label, *timing = _time_direct(num_envs, steps, seed)
    rows["shared_vec_env"] = _row(label, num_envs, *timing)
    return rows


def format_rows(rows: Sequence[dict[str, Any]]) -> str:
    """A plain-text table of the rows."""
    lines = [f"{'row':<16} {'B':>4} {'env-steps/s':>12} {'agent-steps/s':>14}"]
    for row in rows:
        if "skipped" in row:
            lines.append(f"{row['name']:<16} {row['num_envs']:>4} skipped: {row['skipped']}")
        else:
            lines.append(f"{row['name']:<16} {row['num_envs']:>4} "
                         f"{row['env_steps_per_s']:>12,.0f} {row['agent_steps_per_s']:>14,.0f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> dict[int, dict[str, Any]]:
    """CLI: measure each B and print the table (``--json`` also writes the rows)."""
    p = argparse.ArgumentParser(prog="python -m eval.rllib_throughput", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=4000, help="timed env steps per row")
    p.add_argument("--num-envs", type=int, nargs="+", default=[1, 8, 32])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None, help="write the rows to this file")
    args = p.parse_args(argv)
    results = {b: run_rllib(args.steps, b, args.seed) for b in args.num_envs}
    print(format_rows([row for rows in results.values() for row in rows.values()]))
    if args.json:
        from mozzie_eval.common.io import write_json_atomic

        write_json_atomic(args.json, {str(b): rows for b, rows in results.items()})
    return results


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
