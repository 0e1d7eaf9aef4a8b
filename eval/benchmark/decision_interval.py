"""What a decision interval costs the scripted guardian strategies: P_cap with the action held.

A learned guardian of a task decides every ``Task.action_repeat`` steps and its action is held
in between (zero-order hold). Whether that interval is a fair term of the task shows on the
scripted laws themselves: :class:`HeldPolicy` samples a scripted strategy's output every n
steps and holds it, the law itself running every step as it does unheld (so that its memory,
e.g. the heading of the random force (5.18), follows time as before). Optionally Gaussian noise
of standard deviation ``noise`` is added to the normalised action at each decision (the
exploration noise of a Gaussian policy, held with its action).

Usage::

    python -m mozzie_eval.benchmark.decision_interval --tasks guardians-gamma0.9 \\
        guardians-latency --holds 1 2 3 5 [--noise 0.2231] [--workers 2] [--out results]

Every cell (task, strategy spec, n, noise) plays the task's protocol (``task.episodes`` test
episodes, episode t seeded ``task.seed + t``, chunks of 100 as ``mozzie-evaluate`` plays them)
and is written atomically to ``<out>/decision_interval/<task id>/<cell>.json``; a rerun skips
the cells already written (resumable). The strategies are the task's mosquito-inspired
baselines (:data:`BIO_INSPIRED`: its default and tuned specs); ``--specs`` names others. The
table printed at the end has, per task, P_cap with its 95 % Wilson interval for every n, and the
cost P_cap(1) − P_cap(n).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.core.validation import require_int, require_nonnegative
from mozzie_envs.tasks import Task, get_task
from mozzie_eval.benchmark.evaluate import CHUNK, evaluate, output_stem, proportion
from mozzie_eval.benchmark.policies import make_policy, parse_spec
from mozzie_eval.common.io import check_output_dir, read_json, remove_stale_temps, write_json_atomic
from mozzie_eval.common.sweep import capture_probability

#: The mosquito-inspired strategies of Chapter 5 (random swarming, its elongation, velocity
#: alignment), as opposed to the geometric ones (static ring, orbiting, circling).
BIO_INSPIRED = ("RandomSwarming", "Elongated", "VelocityAlignment")
#: The full-control guardian tasks, whose learner commands the acceleration at every step.
FULL_CONTROL_TASKS = ("guardians-gamma0.9", "guardians-gamma0.5", "guardians-latency")
#: The holds measured by default (steps of the task's dt).
DEFAULT_HOLDS = (1, 2, 3, 5)


class HeldPolicy:
    """A batch policy whose output is sampled every ``hold`` calls and held in between.

    The wrapped ``policy`` is called at every step (its memory advances with time, as unheld);
    at a decision (call 0, hold, 2·hold, …) its action, plus N(0, ``noise``²) on every entry
    when ``noise`` > 0, becomes the held action. ``reset`` makes the next call a decision, so
    the batch's episodes must start together, as the evaluation's chunks do.
    """

    def __init__(self, policy: Any, hold: int, noise: float = 0.0):
        self.policy = policy
        self.hold = require_int("hold", hold, 1)
        self.noise = require_nonnegative("noise", noise)
        self._rng = np.random.default_rng()
        self._held: np.ndarray | None = None
        self._calls = 0

    def bind(self, config: Any) -> HeldPolicy:
        """Bind the wrapped policy (where it binds) to ``config``."""
        if hasattr(self.policy, "bind"):
            self.policy = self.policy.bind(config) or self.policy
        return self

    def reset(self, seed: int | None = None) -> HeldPolicy:
        """Reset the wrapped policy with ``seed`` and draw the noise from a stream of its own."""
        if hasattr(self.policy, "reset"):
            self.policy.reset(seed=seed)
        self._rng = np.random.default_rng(None if seed is None else [int(seed), 1])
        self._held, self._calls = None, 0
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        action = np.asarray(self.policy(obs), dtype=float)
        decide = (self._calls % self.hold == 0 or self._held is None
                  or self._held.shape != action.shape)
        self._calls += 1
        if decide:
            if self.noise > 0:
                action = action + self.noise * self._rng.standard_normal(action.shape)
            self._held = np.array(action)
        return self._held

    def __repr__(self) -> str:
        return f"HeldPolicy({self.policy!r}, hold={self.hold}, noise={self.noise:g})"


def bio_inspired_specs(task: Task) -> tuple[str, ...]:
    """The task's baseline specs (defaults and tuned) of the :data:`BIO_INSPIRED` strategies."""
    return tuple(spec for spec in task.side().baselines if parse_spec(spec)[0] in BIO_INSPIRED)


def held_result(task: Task, spec: str, hold: int, noise: float = 0.0, workers: int = 1,
                episodes: int | None = None, team: str | None = None) -> dict[str, Any]:
    """The task's metric (and, for a guardian task, P_cap, P_enctr, P_align) of ``spec`` held
    for ``hold`` steps with ``noise``, on the task's test episodes (or the first ``episodes``).
    """
    side = task.side(team)
    episodes = task.episodes if episodes is None else require_int("episodes", episodes, 1)
    policy = HeldPolicy(make_policy(spec, side.team, task.config), hold, noise)
    if task.family == "guardians":
        result = capture_probability(task.config, policy, episodes, seed=task.seed,
                                     workers=workers, chunk=CHUNK)
        metrics = {name: proportion(getattr(result, name).successes,
                                    getattr(result, name).trials)
                   for name in ("p_cap", "p_enctr", "p_align")}
    else:
        metrics = evaluate(task, policy, team=side.team, episodes=episodes)["metrics"]
    return {"task": task.id, "team": side.team, "policy": spec, "hold": hold, "noise": noise,
            "hold_seconds": hold * task.config.dt, "episodes": episodes, "seed": task.seed,
            "metric": side.metric, "score": metrics[side.metric], "metrics": metrics}


def cell_path(out: Path, task: Task, team: str, spec: str, hold: int, noise: float) -> Path:
    """Where the cell's result is kept (a file-safe name, see :func:`output_stem`)."""
    label = f"{spec}__hold{hold}" + (f"__noise{noise:g}" if noise else "")
    stem = output_stem({"team": team, "policy": label, "opponent": None})
    return Path(out) / "decision_interval" / task.id / f"{stem}.json"


def measure(task_names: Sequence[str], holds: Sequence[int], noises: Sequence[float],
            out: Path, specs: Sequence[str] | None = None, workers: int = 1,
            episodes: int | None = None, team: str | None = None) -> list[dict[str, Any]]:
    """Every (task, spec, hold, noise) cell, read where written already, else played and
    written atomically; returns them in order."""
    rows = []
    for name in task_names:
        task = get_task(name)
        side = task.side(team)
        folder = Path(out) / "decision_interval" / task.id
        remove_stale_temps(folder)
        for spec in specs or bio_inspired_specs(task):
            for noise in noises:
                for hold in holds:
                    path = cell_path(out, task, side.team, spec, hold, noise)
                    if path.is_file():
                        row = read_json(path)
                    else:
                        row = held_result(task, spec, hold, noise, workers, episodes, side.team)
                        write_json_atomic(path, row)
                    print(f"{task.id} {spec} n={hold} noise={noise:g}: "
                          f"{row['metric']} = {row['score']['estimate']:.3f}", flush=True)
                    rows.append(row)
    return rows


def table(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table: one line per (task, spec, noise), the metric for every hold."""
    holds = sorted({row["hold"] for row in rows})
    groups: dict[tuple, dict[int, dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["task"], row["policy"], row["noise"]), {})[row["hold"]] = row
    head = "| task | strategy | noise σ | " + " | ".join(f"n = {n}" for n in holds) + \
        " | cost at the largest n |"
    lines = [head, "|" + "---|" * (len(holds) + 4)]
    for (task, spec, noise), cells in groups.items():
        values = [_fmt(cells[n]["score"]) if n in cells else "" for n in holds]
        first, last = cells.get(holds[0]), cells.get(holds[-1])
        cost = ("" if first is None or last is None
                else f"{first['score']['estimate'] - last['score']['estimate']:+.3f}")
        lines.append(f"| {task} | `{spec}` | {noise:g} | " + " | ".join(values) + f" | {cost} |")
    return "\n".join(lines)


def _fmt(score: dict[str, Any]) -> str:
    low, high = score["ci"]
    return f"{score['estimate']:.3f} [{low:.3f}, {high:.3f}]"


def largest_free_hold(rows: Sequence[dict[str, Any]], tolerance: float = 0.01) -> int:
    """The largest n whose cost P(1) − P(n) is at most ``tolerance`` for every (task, spec,
    noise) group of ``rows`` (the holds are taken in order: the first one that costs more
    ends the search)."""
    holds = sorted({row["hold"] for row in rows})
    best = holds[0]
    for n in holds[1:]:
        for key in {(r["task"], r["policy"], r["noise"]) for r in rows}:
            group = {r["hold"]: r["score"]["estimate"] for r in rows
                     if (r["task"], r["policy"], r["noise"]) == key}
            if n in group and holds[0] in group and group[holds[0]] - group[n] > tolerance:
                return best
        best = n
    return best


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m mozzie_eval.benchmark.decision_interval",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=list(FULL_CONTROL_TASKS))
    parser.add_argument("--holds", nargs="+", type=int, default=list(DEFAULT_HOLDS))
    parser.add_argument("--noise", nargs="+", type=float, default=[0.0],
                        help="σ of the Gaussian noise on the normalised actions (0: none)")
    parser.add_argument("--specs", nargs="+", default=None,
                        help="strategy specs (default: the task's mosquito-inspired baselines)")
    parser.add_argument("--team", default=None, help="side of a two-team task")
    parser.add_argument("--episodes", type=int, default=None, help="default: the protocol's")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results"))
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """CLI entry point: measure the cells, print the table."""
    args = parse_args(argv)
    check_output_dir(args.out)
    rows = measure(args.tasks, args.holds, args.noise, args.out, args.specs, args.workers,
                   args.episodes, args.team)
    print(table(rows))
    print(f"largest n costing <= 0.01: {largest_free_hold(rows)}")
    return rows


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
