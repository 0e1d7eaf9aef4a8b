"""PPO training throughput: the same SB3 PPO on the guardians through our ``SharedVecEnv`` and
through SuperSuit, samples/s of each and each VecEnv's own step rate."""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from mozzie_eval.speed.timing import (
    ACTION_POOL,
    Bench,
    CyclicActions,
    format_table,
    measure_throughput,
)

#: The PPO of the training-throughput comparison (the same for both VecEnvs).
PPO_HYPERPARAMETERS = {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 256, "n_epochs": 1,
                       "device": "cpu"}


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
