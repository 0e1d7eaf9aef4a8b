"""Evaluate a policy on a benchmark task under the task's protocol.

Usage::

    mozzie-evaluate --task guardians-gamma0.9 --policy VelocityAlignment
    mozzie-evaluate --task pursuit-noisy --policy runs/pursuit-noisy/ppo_seed0/model.zip
    mozzie-evaluate --task guardians-vs-intruders --team intruders --policy BreakAway \\
        --opponent RandomSwarming:k_r=0.2
        [--episodes N] [--seed S] [--quick] [--workers N | --ray ADDRESS] [--out results]

``--policy`` is a scripted spec or a saved SB3 model (see :mod:`mozzie_eval.benchmark.policies`);
``--team``
picks the side of a two-team task (default: the task's first side); ``--opponent`` plays the
other team where it learns too (default: the side's ``opponent``). Episode t is the environment
seeded ``task.seed + t`` (``--seed`` overrides the task's), the same for every policy, so two
policies' numbers are paired. ``--quick`` plays the task's ``quick_episodes``.

A model file is a pickle: loading it runs whatever code it holds, so pass only models you trust
(each one loaded is named in an ``UntrustedModelWarning``). A model whose observation or action
shape is not the side's (trained for another task) is refused before it plays.

Writes, atomically, ``<out>/evaluate/<task id>/<team>__<policy label>.json`` (everything) and
``.csv`` (one row per metric); a label too long for a file name (a long spec) is cut and ends
in a hash of the whole label. ``--out`` is checked writable before the episodes are played.
:func:`evaluate` is the same computation from Python: the CLI reproduces its numbers exactly.

Metrics by family (proportions with 95 % Wilson intervals, means with mean ± 1.96 s/√n):

- pursuit: ``p_cap`` (captured within the horizon), ``return`` (the pursuer's episode return),
  ``T_cap`` (over captured episodes), ``E_tot`` (∫‖u‖²dt of §4.2.4), ``J`` (∫r²dt of Fig. 4.7);
- guardians: ``p_cap``, ``p_enctr``, ``p_align`` (:mod:`mozzie_eval.common.sweep`),
  ``capture_time``;
- game: ``J_G``, ``J_I`` per episode; per intruder ``p_capture_before``, ``p_capture_after``,
  ``p_intrusion``, ``p_capture`` (:mod:`mozzie_eval.figures.payoff_matrix`);
- mating: ``p_couple`` (a learning male coupled), ``p_success`` (any male coupled),
  ``success_time`` (over the episodes with a coupling), ``pursuits`` (close encounters per
  episode), ``motion_camouflage`` (mean Λ_MC (3.1) at the close encounters).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import math
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.core.validation import check_memory, require_int
from mozzie_envs.tasks import METRICS, TASKS, Task, get_task
from mozzie_eval.benchmark.policies import is_model_path, policy_label, task_policy
from mozzie_eval.common.io import check_output_dir, write_json_atomic, write_text_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.rollout import rollout
from mozzie_eval.common.sweep import Proportion, capture_probability
from mozzie_eval.figures.payoff_matrix import (
    PROBABILITIES,
    guardian_payoff,
    mean_interval,
    run_cells,
)

#: Episodes per batch (and per worker job) for the guardian families.
CHUNK = 100


# ------------------------------------------------------------------------------------ metrics
def proportion(successes: int, trials: int) -> dict[str, Any]:
    """A proportion metric with its Wilson interval."""
    p = Proportion.of(int(successes), int(trials))
    return {"kind": "proportion", "estimate": p.estimate, "ci": list(p.ci), "n": p.trials,
            "successes": p.successes}


def mean(values: np.ndarray) -> dict[str, Any]:
    """A mean metric with its normal-approximation interval (NaNs dropped)."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    m = mean_interval(values)
    return {"kind": "mean", "estimate": m["mean"], "ci": [float(c) for c in m["ci"]],
            "n": m["n"], "sd": m["sd"]}


def _pursuit_metrics(task: Task, policy: Any, episodes: int,
                     seed: int) -> tuple[dict[str, Any], int]:
    result = rollout(task.config, policy, num_envs=episodes, seed=seed)
    m = result.metrics
    captured = m["captured"].astype(bool)
    return {"p_cap": proportion(int(captured.sum()), episodes),
            "return": mean(result.returns),
            "T_cap": mean(m["T_cap"][captured]),
            "E_tot": mean(m["E_tot"]),
            "J": mean(m["J"])}, int(result.steps.sum())


def _guardian_metrics(task: Task, policy: Any, episodes: int, seed: int, workers: int,
                      executor: Executor | None) -> tuple[dict[str, Any], int]:
    result = capture_probability(task.config, policy, episodes, seed=seed, workers=workers,
                                 chunk=CHUNK, executor=executor)
    out = {name: proportion(getattr(result, name).successes, getattr(result, name).trials)
           for name in ("p_cap", "p_enctr", "p_align")}
    out["capture_time"] = mean(result.outcomes["capture_time"])
    return out, result.env_steps


def play_mating(cfg: Any, policy: Any, episodes: int, seed: int) -> tuple[Any, int]:
    """All episodes of a mating swarm in one batch (episode t seeded ``seed + t``), the policy
    flying the learners, until every female has coupled or ``max_time``; the swarm at the end
    and the steps taken."""
    from mozzie_envs.mosquito import MatingSwarm
    from mozzie_eval.common.sweep import prepare_policy

    swarm = MatingSwarm(cfg, episodes, seed)
    pol = prepare_policy(policy, cfg, seed)
    steps = 0
    while steps < cfg.max_steps and not swarm.all_coupled.all():
        swarm.step(pol(swarm.observations()))
        steps += 1
    return swarm, steps


def _mating_metrics(task: Task, policy: Any, episodes: int,
                    seed: int) -> tuple[dict[str, Any], int]:
    """The mating task's metrics over all episodes in one batch (:func:`play_mating`)."""
    cfg = task.config
    swarm, steps = play_mating(cfg, policy, episodes, seed)
    records = swarm.metrics()
    learner = swarm.male_coupled[:, :cfg.n_learners].any(axis=1)
    return {"p_couple": proportion(int(learner.sum()), episodes),
            "p_success": proportion(int(records["success"].sum()), episodes),
            "success_time": mean(records["success_time"]),
            "pursuits": mean(records["pursuits"].astype(float)),
            "motion_camouflage": mean(records["motion_camouflage"])}, steps * episodes


def _game_metrics(task: Task, guardians: Any, intruders: Any, episodes: int, seed: int,
                  workers: int, executor: Executor | None) -> tuple[dict[str, Any], int]:
    records = run_cells({("g", "i"): (task.config, guardians, intruders)}, episodes, seed,
                        CHUNK, workers, executor=executor)["g", "i"]
    j_g = guardian_payoff(records)
    out = {"J_G": mean(j_g), "J_I": mean(-j_g)}
    trials = int(records["payoff"].size)
    for name, (_, mask) in PROBABILITIES.items():
        out[name] = proportion(int(mask(records).sum()), trials)
    return out, int(records["steps"].sum())


#: Bytes kept per episode of the guardian families (its records: captures, times, payoffs of
#: each intruder), whose episodes are played in chunks but all recorded.
EPISODE_RECORD_BYTES = 512


def check_episodes_fit(task: Task, episodes: int) -> None:
    """Refuse ``episodes`` whose arrays would not fit in memory, naming ``episodes``: the
    pursuit and mating families play every episode in one batch; the guardian families keep
    every episode's records."""
    if task.family == "pursuit":
        from mozzie_envs.pursuit.batch import bytes_per_env

        per_episode = bytes_per_env(task.config)
    elif task.family == "mating":
        from mozzie_envs.mosquito.mating import bytes_per_swarm

        per_episode = bytes_per_swarm(task.config)
    else:
        per_episode = EPISODE_RECORD_BYTES * task.config.n_intruders
    check_memory(episodes * per_episode, f"episodes={episodes} of task {task.id!r}")


def game_task_names() -> list[str]:
    """The tasks whose evaluation plays an opponent (``--opponent``)."""
    return [name for name, task in TASKS.items() if task.family == "game"]


# ------------------------------------------------------------------------------------- public
def evaluate(task: Task | str, policy: Any, team: str | None = None, opponent: Any = None,
             episodes: int | None = None, seed: int | None = None, workers: int = 1,
             quick: bool = False, executor: Executor | None = None) -> dict[str, Any]:
    """Play ``policy`` for ``team`` on ``task``'s protocol; returns metrics with intervals.

    ``policy``/``opponent``: a spec string, a model path, or a policy object (batch obs →
    batch actions). ``episodes`` defaults to the task's (``quick_episodes`` with ``quick``);
    ``seed`` to ``task.seed``. Learned policies are played in this process (``workers``, or
    ``executor``, e.g. a :class:`~mozzie_eval.common.ray_backend.RayExecutor`, only spread the
    episodes of scripted policies, guardians and game). The result's ``score`` is the side's
    metric; it does not depend on ``workers`` or ``executor``.
    """
    task = get_task(task) if isinstance(task, str) else task
    side = task.side(team)
    if episodes is None:
        episodes = task.quick_episodes if quick else task.episodes
    if isinstance(episodes, bool) or not float(episodes).is_integer() or episodes < 1:
        raise ValueError(f"episodes={episodes!r} must be an integer >= 1")
    episodes = int(episodes)
    require_int("workers", workers, 1)
    if opponent is not None and task.family != "game":
        raise ValueError(f"opponent={opponent!r}: task {task.id!r} has no opponent to play (its "
                         "other team, if any, is scripted inside the environment); only the "
                         f"game tasks take one ({', '.join(game_task_names())})")
    check_episodes_fit(task, episodes)
    seed = task.seed if seed is None else int(seed)
    start = time.perf_counter()
    own = task_policy(policy, side.team, task)
    opponent_spec = side.opponent if opponent is None else opponent
    if not (_picklable(policy) and _picklable(opponent_spec)):
        workers, executor = 1, None
    if task.family == "pursuit":
        metrics, steps = _pursuit_metrics(task, own, episodes, seed)
    elif task.family == "guardians":
        metrics, steps = _guardian_metrics(task, own, episodes, seed, workers, executor)
    elif task.family == "mating":
        metrics, steps = _mating_metrics(task, own, episodes, seed)
    else:
        other = "intruders" if side.team == "guardians" else "guardians"
        theirs = task_policy(opponent_spec, other, task)
        guardians, intruders = (own, theirs) if side.team == "guardians" else (theirs, own)
        metrics, steps = _game_metrics(task, guardians, intruders, episodes, seed, workers,
                                       executor)
    return {
        "task": task.id, "team": side.team, "policy": policy_label(policy),
        "opponent": None if task.family != "game" else policy_label(opponent_spec),
        "episodes": episodes, "seed": seed, "metric": side.metric,
        "higher_is_better": METRICS[side.metric][1], "score": metrics[side.metric],
        "metrics": metrics, "env_steps": steps, "seconds": time.perf_counter() - start,
    }


def _picklable(spec: Any) -> bool:
    """Scripted specs run in worker processes; models and objects stay in this one."""
    return spec is None or (isinstance(spec, str) and not is_model_path(spec))


def format_interval(metric: dict[str, Any], digits: int = 3) -> str:
    """``estimate [low, high]``."""
    def f(x: float) -> str:
        return "nan" if not math.isfinite(x) else f"{x:.{digits}f}"

    return f"{f(metric['estimate'])} [{f(metric['ci'][0])}, {f(metric['ci'][1])}]"


def csv_text(result: dict[str, Any]) -> str:
    """One row per metric: task, team, policy, opponent, metric, kind, estimate, CI, n."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["task", "team", "policy", "opponent", "metric", "kind", "estimate",
                     "ci_low", "ci_high", "n"])
    for name, m in result["metrics"].items():
        writer.writerow([result["task"], result["team"], result["policy"], result["opponent"] or "",
                         name, m["kind"], repr(float(m["estimate"])), repr(float(m["ci"][0])),
                         repr(float(m["ci"][1])), m["n"]])
    return buffer.getvalue()


#: Longest file-name stem :func:`output_stem` gives: well under the 255 bytes most file systems
#: allow a name, leaving room for a suffix and the atomic writers' temporary ``.<name>.<random>``.
MAX_STEM = 120


def output_stem(result: dict[str, Any]) -> str:
    """``<team>__<policy label>`` with path separators and keyword syntax made file-safe.

    A stem longer than :data:`MAX_STEM` (a long scripted spec) is cut and ends in a hash of
    the whole label instead, so that its file can be written ("File name too long" otherwise,
    after the evaluation) and two long specs that differ only at the end do not collide.
    """
    label = result["policy"]
    if result["opponent"]:
        label += f"__vs__{result['opponent']}"
    # ASCII only: a non-ASCII letter takes several bytes of the name's limit.
    safe = "".join(c if (c.isascii() and c.isalnum()) or c in "-_.=" else "_" for c in label)
    stem = f"{result['team']}__{safe}"
    if len(stem) <= MAX_STEM:
        return stem
    digest = hashlib.sha256(label.encode("utf-8")).hexdigest()[:16]
    return f"{stem[:MAX_STEM - len(digest) - 2]}__{digest}"


def write_result(result: dict[str, Any], out: Path) -> list[Path]:
    """Write the JSON and CSV of ``result`` under ``<out>/evaluate/<task>/``, atomically."""
    folder = Path(out) / "evaluate" / result["task"]
    stem = output_stem(result)
    return [write_json_atomic(folder / f"{stem}.json", result),
            write_text_atomic(folder / f"{stem}.csv", csv_text(result))]


def add_policy_arguments(parser: argparse.ArgumentParser) -> None:
    """``--task``, ``--policy``, ``--team``, ``--opponent``: what the policy CLIs share."""
    parser.add_argument("--task", required=True, help="task name or id (mozzie_envs.tasks)")
    parser.add_argument("--policy", required=True,
                        help="scripted spec or SB3 model path (a pickle: load only trusted files)")
    parser.add_argument("--team", default=None, help="side of the task (default: its first)")
    parser.add_argument("--opponent", default=None, help="the other team's policy (game)")


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-evaluate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_policy_arguments(parser)
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes to play, >= 1 (default: the task's protocol)")
    parser.add_argument("--seed", type=int, default=None, help="seed of episode 0")
    parser.add_argument("--quick", action="store_true", help="the task's quick_episodes")
    parser.add_argument("--workers", type=int, default=1,
                        help="processes for the episodes of scripted policies, >= 1")
    add_ray_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="results folder (checked writable before the episodes)")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: evaluate, print the metrics, write JSON and CSV."""
    args = parse_args(argv)
    check_output_dir(args.out)  # before the episodes, whose result it would then lose
    with open_executor(args.workers, args.ray) as executor:
        result = evaluate(args.task, args.policy, team=args.team, opponent=args.opponent,
                          episodes=args.episodes, seed=args.seed, workers=args.workers,
                          quick=args.quick, executor=executor)
    vs = f" vs {result['opponent']}" if result["opponent"] else ""
    print(f"{result['task']} — {result['team']}: {result['policy']}{vs}, "
          f"{result['episodes']} episodes from seed {result['seed']} "
          f"({result['seconds']:.1f} s)")
    for name, metric in result["metrics"].items():
        star = " *" if name == result["metric"] else ""
        print(f"  {name:>18}: {format_interval(metric)}{star}")
    for path in write_result(result, args.out):
        print(f"wrote {path}")
    return result


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
