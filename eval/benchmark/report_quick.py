"""The quick report's training run: a short PPO training of a few seeds side by side, and what
each seed reached on the test episodes (how many learned to intercept)."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mozzie_envs.tasks import Task, get_task
from mozzie_eval.benchmark.evaluate import format_interval
from mozzie_eval.common.io import read_json

QUICK_TRAIN_TIMESTEPS = 250_000
#: Seeds of the quick run, trained side by side (one per core).
QUICK_TRAIN_SEEDS = 2
#: A pursuit seed counts as having learned to intercept at this P_cap on the test episodes.
LEARNED_P_CAP = 0.9
DEFAULT_TRAIN_TASK = "pursuit-intercept"


def quick_train(task_name: str, timesteps: int, out: Path, settings: Sequence[str] = (),
                seeds: int = QUICK_TRAIN_SEEDS, workers: int = 1) -> list[Path]:
    """The quick run's short PPO training of seeds ``0 … seeds − 1`` (into ``<out>/runs``;
    ``settings``: ``key=value`` hyperparameter overrides as ``mozzie_train.sb3 --set``), up to
    ``workers`` seeds at once in processes of their own (one PyTorch thread each); returns the
    run folders. A finished or interrupted run there is resumed, so rerunning the report does not
    train again. Each seed's model is the same whether it trains alone or beside others."""
    jobs = [(task_name, timesteps, out, tuple(settings), seed) for seed in range(seeds)]
    if workers > 1 and seeds > 1:
        # spawn: a fresh interpreter per worker, so no PyTorch or numba state is forked.
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(min(workers, seeds), context) as pool:
            return list(pool.map(_quick_train_seed, *zip(*jobs, strict=True)))
    return [_quick_train_seed(*job) for job in jobs]


def _quick_train_seed(task_name: str, timesteps: int, out: Path, settings: Sequence[str],
                      seed: int) -> Path:
    """One seed of :func:`quick_train`."""
    from mozzie_train.sb3 import default_run_dir, set_dotted, train

    task = get_task(task_name)
    run_dir = out / "runs" / default_run_dir(task, "ppo", seed, task.team).relative_to("runs")
    meta = run_dir / "run.json"
    if (run_dir / "model.zip").is_file() and meta.is_file():
        done = read_json(meta).get("num_timesteps") or 0
        if done >= timesteps:  # finished already: keep the model (and its cached results)
            return run_dir
    resume = (run_dir / "checkpoint.zip").is_file()
    overrides: dict[str, Any] = {}
    for item in settings:
        set_dotted(overrides, item)
    train(task, "ppo", timesteps=timesteps, seed=seed, run_dir=run_dir, resume=resume,
          hyperparams=overrides or None, progress_bar=False)
    return run_dir


def quick_training(task: Task, run_dirs: Sequence[Path], sections: dict[str, Any],
                   seconds: float, workers: int) -> dict[str, Any]:
    """What the quick run's seeds reached on the test episodes: each seed's score and P_cap
    (pursuit) and how many seeds count as having learned (P_cap ≥ :data:`LEARNED_P_CAP`)."""
    side = task.side(task.team)
    rows = {row["run"]: row for row in sections.get(f"{task.id}/{side.team}", [])
            if row["kind"] == "learned"}
    seeds = []
    for folder in run_dirs:
        row = rows[str(folder)]
        p_cap = row["metrics"].get("p_cap", {}).get("estimate")
        seeds.append({"seed": int(read_json(folder / "run.json")["seed"]), "run": str(folder),
                      "score": row["score"], "p_cap": p_cap,
                      "learned": p_cap is not None and p_cap >= LEARNED_P_CAP})
    timesteps = read_json(run_dirs[0] / "run.json").get("timesteps") if run_dirs else None
    return {"task": task.id, "team": side.team, "metric": side.metric, "timesteps": timesteps,
            "seeds": seeds, "learned": sum(s["learned"] for s in seeds),
            "threshold": LEARNED_P_CAP, "seconds": seconds, "workers": workers}


def quick_training_lines(summary: dict[str, Any]) -> list[str]:
    """The report's paragraph on the quick run: how many seeds learned, and each seed."""
    n = len(summary["seeds"])
    lines = [f"PPO on {summary['task']} ({summary['team']}), {summary['timesteps']:,} timesteps "
             f"per seed, seeds 0–{n - 1}, up to {summary['workers']} at once: "
             f"**{summary['learned']} of {n} seeds learned to intercept** (P_cap ≥ "
             f"{summary['threshold']:g} on the test episodes; best validation checkpoint of "
             f"each). Training took {summary['seconds']:.0f} s.", ""]
    for s in summary["seeds"]:
        p_cap = "—" if s["p_cap"] is None else f"{s['p_cap']:.2f}"
        lines.append(f"- seed {s['seed']}: {summary['metric']} {format_interval(s['score'])}, "
                     f"P_cap {p_cap}")
    return lines
