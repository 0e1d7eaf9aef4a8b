"""Seconds per P_cap cell of the scripted strategies, at the default warm-up and a longer one.

Usage::

    mozzie-cell-speed [--strategies random alignment] [--warmups default 40] [--trials 1000]
                      [--workers 2] [--gamma 0.9] [--np 10] [--repeats 1] [--seed 0]
                      [--out results]

A cell is what ``mozzie-guardians-sweep`` computes for one (K_r, Γ, N_P): the configuration
:func:`mozzie_eval.figures.guardians_sweep.make_config` (Γ through v_T, α = 0.5; the alert channel
for alignment) and its policy, ``RandomSwarming(k_r=0.5)`` (Table 5.3) or
``VelocityAlignment(k_r=0)`` (§5.3.5), run by :func:`mozzie_eval.common.sweep.capture_probability`
with ``--trials`` trials on ``--workers`` processes (a pool of its own, as a single call makes
it). ``--warmups`` lists the warm-ups (s) to time: ``default`` is the configuration's own, a
number is passed explicitly (a later intruder means more steps per trial). One small untimed
cell comes first, so that compiling the kernels is not timed. Each cell is timed ``--repeats``
times (the minimum is reported: on a shared machine the others only add noise); its
env-steps are the trials' steps, as ``CaptureResult.env_steps`` counts them. Writes
``<out>/cell_speed/cell_speed.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mozzie_envs
from mozzie_eval.common.io import write_json_atomic
from mozzie_eval.common.sweep import capture_probability
from mozzie_eval.figures.guardians_sweep import STRATEGIES, make_config, make_policy

#: K_r of each strategy's cell: Table 5.3's default, and §5.3.5's crystallised formation.
CELL_KR = {"random": 0.5, "alignment": 0.0}
DEFAULT_WARMUPS = ("default", "40")


def time_cell(strategy: str, warmup: float | None, trials: int = 1000, workers: int = 2,
              gamma: float = 0.9, n_guardians: int = 10, repeats: int = 1,
              seed: int = 0) -> dict[str, Any]:
    """Time one P_cap cell (see the module docstring); ``warmup=None`` keeps the default.

    Returns the cell (strategy, K_r, Γ, N_P, warm-up, trials, workers), its P_cap, the seconds
    of each repetition, their minimum, the trials' env-steps and env-steps/s at the minimum.
    """
    env = {} if warmup is None else {"warmup": float(warmup)}
    config = make_config(strategy, gamma, 0.5, n_guardians, env)
    policy = make_policy(strategy, CELL_KR[strategy])
    seconds, result = [], None
    for _ in range(repeats):
        result = capture_probability(config, policy, trials, seed=seed, workers=workers)
        seconds.append(result.seconds)
    best = min(seconds)
    return {"strategy": strategy, "k_r": CELL_KR[strategy], "gamma": gamma,
            "n_guardians": n_guardians, "warmup": config.warmup, "trials": trials,
            "workers": workers, "p_cap": result.p_cap.estimate, "seconds": seconds,
            "best_seconds": best, "env_steps": result.env_steps,
            "env_steps_per_s": result.env_steps / best}


def format_cells(rows: list[dict[str, Any]]) -> str:
    """One line per cell: strategy, warm-up, P_cap, seconds, env-steps and env-steps/s."""
    lines = [f"{'strategy':>9}  {'warm-up':>7}  {'P_cap':>5}  {'s/cell':>6}  {'env-steps':>9}  "
             f"{'env-steps/s':>11}"]
    for row in rows:
        lines.append(f"{row['strategy']:>9}  {row['warmup']:>6g}s  {row['p_cap']:>5.3f}  "
                     f"{row['best_seconds']:>6.2f}  {row['env_steps']:>9,}  "
                     f"{row['env_steps_per_s']:>11,.0f}")
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-cell-speed",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--strategies", nargs="+", choices=STRATEGIES, default=list(STRATEGIES))
    parser.add_argument("--warmups", nargs="+", default=list(DEFAULT_WARMUPS),
                        help="warm-ups (s) to time; 'default' keeps the configuration's "
                             "(default: default 40)")
    parser.add_argument("--trials", type=int, default=1000, help="trials per cell")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument("--gamma", type=float, default=0.9, help="Γ of (5.2)")
    parser.add_argument("--np", dest="n_guardians", type=int, default=10, help="N_P")
    parser.add_argument("--repeats", type=int, default=1, help="timings per cell (minimum)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="results folder; writes <out>/cell_speed/cell_speed.json")
    args = parser.parse_args(argv)
    for name in ("trials", "workers", "n_guardians", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}={getattr(args, name)} must be >= 1")
    try:
        args.warmups = [None if w == "default" else float(w) for w in args.warmups]
    except ValueError:
        parser.error(f"--warmups {args.warmups}: each must be 'default' or a number of seconds")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Time the cells, print them and write ``cell_speed.json``; returns the report."""
    args = parse_args(argv)
    for strategy in args.strategies:  # untimed: compiles (or loads) the kernels
        time_cell(strategy, None, trials=4, workers=1, gamma=args.gamma,
                  n_guardians=args.n_guardians)
    rows = [time_cell(strategy, warmup, args.trials, args.workers, args.gamma,
                      args.n_guardians, args.repeats, args.seed)
            for strategy in args.strategies for warmup in args.warmups]
    print(f"P_cap cells, Γ = {args.gamma:g}, N_P = {args.n_guardians}, {args.trials} trials, "
          f"{args.workers} workers, best of {args.repeats}")
    print(format_cells(rows))
    report = {"script": "mozzie_eval.speed.cell_speed", "version": mozzie_envs.__version__,
              "settings": {k: v for k, v in vars(args).items() if k != "out"}, "cells": rows}
    path = write_json_atomic(args.out / "cell_speed" / "cell_speed.json", report)
    print(f"wrote {path}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
