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
with a 95 % bootstrap interval (:func:`~mozzie_eval.speed.timing.paired_ratio`): a round's sizes
run back to back under the same load, which on a shared machine moves a memory-bound step at
large B by ±15 % from one minute to the next. The target is that it does not fall (B = 8192
against B = 1024). The PettingZoo face ``guardians_v1.parallel_env()`` (agent-name dictionaries,
float32 arrays) is timed at B = 1 the same way, unless ``--no-face``. Each repetition is
``--guardians-steps`` steps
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
  SB3 PPO (:data:`~mozzie_eval.speed.ppo.PPO_HYPERPARAMETERS`, ``--ppo-timesteps`` a
  repetition, repetitions of the two backends interleaved) on the guardians task
  (:func:`~mozzie_eval.speed.ppo.ppo_config`) through our ``mozzie_envs.sb3.SharedVecEnv`` and
  through SuperSuit (``pettingzoo_env_to_vec_env_v1`` of
  ``black_death_v3(guardians_v1.parallel_env())`` — black death because a guardian that captures
  leaves the game — concatenated ``--ppo-envs`` times with ``concat_vec_envs_v1``), both B·N_P
  rows; samples/s of each, their ratio, and each VecEnv's own step rate on random actions.
  Torch runs ``--torch-threads`` intra-op threads (default 1: on this 2-core machine under load,
  two spinning OpenMP threads made the same PPO 100× slower, ~600 against ~56,000 samples/s).
Then the project's targets are checked on these numbers
(:func:`~mozzie_eval.speed.targets.evaluate_targets`; PASS, FAIL or SKIP per target, printed with
the numbers) and everything — machine, library versions, settings,
all rows, targets — goes to ``<out>/throughput/summary.json``. ``--quick`` shrinks the defaults
(sizes 1 1024, 100 steps, 3 repeats and rounds, 5,120 PPO timesteps × 2, 3,000 guardians a
batch on the N_P curve, 400 RLlib steps a row).

:func:`~mozzie_eval.speed.timing.measure_throughput` and :class:`~mozzie_eval.speed.timing.Bench`
are the reusable part: any batched environment (or face) becomes a benchmark by wrapping its reset
and step. This module is the run and its report; the parts are beside it in
:mod:`mozzie_eval.speed`: ``timing`` (the measurement core and tables), ``benches`` (our cores and
face), ``np_curve``, ``peers`` (CartPole, MPE), ``memory``, ``ppo`` and ``targets``.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import importlib.util
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_eval.common.io import write_json_atomic
from mozzie_eval.speed.benches import (
    guardians_bench,
    guardians_config,
    guardians_face_bench,
    pursuit_bench,
)
from mozzie_eval.speed.memory import run_memory
from mozzie_eval.speed.np_curve import NP_CURVE, NP_CURVE_AGENTS, format_np_curve, measure_np_curve
from mozzie_eval.speed.peers import cartpole_bench, run_mpe
from mozzie_eval.speed.ppo import run_ppo
from mozzie_eval.speed.targets import (
    BATCHED_MIN_ENVS,
    MEMORY_ENVS,
    evaluate_targets,
    format_targets,
    np_curve_target,
)
from mozzie_eval.speed.timing import format_rows, measure_throughput

DEFAULT_SIZES = (1, 32, 1024, 8192)
ENVS = ("pursuit", "guardians")
#: Options whose defaults ``--quick`` shrinks: name → (full default, quick default).
SIZED_DEFAULTS: dict[str, tuple[Any, Any]] = {
    "sizes": (list(DEFAULT_SIZES), [1, 1024]), "steps": (500, 100), "repeats": (5, 3),
    "ppo_timesteps": (20_000, 5_120), "ppo_repeats": (5, 2), "curve_rounds": (20, 3),
    "np_agents": (NP_CURVE_AGENTS, 3_000),
}
#: Distributions whose versions are recorded with the machine.
LIBRARIES = ("numpy", "gymnasium", "pettingzoo", "mpe2", "supersuit", "stable-baselines3",
             "torch")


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
    """Time the guardians' N_P curve (:func:`~mozzie_eval.speed.np_curve.measure_np_curve`),
    print it, write np_curve.json; None with ``--np-curve 0``."""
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
