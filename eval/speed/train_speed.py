"""PPO training speed of a recipe: samples/s and where the time goes (``mozzie-train-speed``).

Usage::

    mozzie-train-speed [--task guardians-gamma0.9] [--timesteps 204800] [--repeats 3]
                       [--settings recipe recipe-2threads wide wide-2threads] [--out results]
                       [--set n_epochs=10 --set batch_size=1024 ...]

Each setting trains the task's PPO recipe (``train/hyperparams/ppo.yml``, the warm start off, no
validation until the end) with :func:`mozzie_train.sb3.train` for ``--timesteps`` timesteps in a
temporary run directory, and reads what the run logged itself: SB3's ``time/fps`` (samples/s:
SB3 timesteps, i.e. agent decisions, per second of ``learn``) and :class:`PhaseTimer`'s
``time/rollout_s`` and ``time/update_s``. The median over ``--repeats`` repetitions (settings
interleaved, so that a change in the machine's load hits them alike) is reported with the
speed-up over the first setting. The settings (:data:`SETTINGS`):

* ``recipe``: the recipe as ``mozzie-train`` runs it (1 PyTorch thread);
* ``recipe-2threads``: the same with 2 PyTorch threads (as `mozzie-train --torch-threads 2`);
* ``wide``: the same rollout (n_envs × agents × n_steps = 10,240 rows for the guardians) from 8×
  more environments and 8× fewer steps each (:func:`widen`), so that each policy call and each
  step of the batched core serves 8× more rows;
* ``wide-2threads``: both.

Where the time goes decides what helps: at 8 environments the guardians' rollouts are ~⅓ of
a flat MLP's time and ~⅙ of the slot encoder's, the rest is PPO's 10 epochs of minibatch
updates; ``wide`` shrinks the first, a second thread the second (on an otherwise idle
machine only: beside another job two threads are slower than one). Writes
``<out>/train_speed/<task id>.json`` atomically.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mozzie_envs.tasks import get_task
from mozzie_eval.common.io import write_json_atomic

#: Factor by which ``wide`` multiplies n_envs and divides n_steps.
WIDEN = 8

#: Setting name → (widen the rollout?, PyTorch threads).
SETTINGS: dict[str, tuple[bool, int]] = {
    "recipe": (False, 1), "recipe-2threads": (False, 2), "wide": (True, 1),
    "wide-2threads": (True, 2)}


def widen(hyperparams: dict[str, Any], factor: int = WIDEN) -> dict[str, Any]:
    """``n_envs`` × factor and ``n_steps`` ÷ factor: the same rollout size from more
    environments. ValueError when n_steps is not a multiple of the factor."""
    n_steps = int(hyperparams["n_steps"])
    if n_steps % factor:
        raise ValueError(f"n_steps={n_steps} must be a multiple of {factor} to widen the rollout")
    return {"n_envs": int(hyperparams["n_envs"]) * factor, "n_steps": n_steps // factor}


def last_logged(progress_csv: Path) -> dict[str, float]:
    """The last logged value of every column of a run's ``progress.csv``."""
    values: dict[str, float] = {}
    with open(progress_csv, newline="") as f:
        for row in csv.DictReader(f):
            values.update({k: float(v) for k, v in row.items() if v not in ("", None)})
    return values


def time_setting(task_name: str, setting: str, timesteps: int, seed: int = 0,
                 changes: dict[str, Any] | None = None) -> dict[str, Any]:
    """Train ``task_name``'s PPO recipe (with ``changes``, as ``mozzie-train --set``) under
    ``setting`` for ``timesteps``; its logged speed."""
    from mozzie_train.sb3 import load_hyperparams, train

    wide, threads = SETTINGS[setting]
    overrides: dict[str, Any] = {**(changes or {}), "warm_start": None}
    if wide:
        recipe = {**load_hyperparams("ppo", get_task(task_name).name), **(changes or {})}
        overrides.update(widen(recipe))
    with tempfile.TemporaryDirectory(prefix="train_speed_") as tmp:
        result = train(task_name, "ppo", timesteps=timesteps, seed=seed, run_dir=Path(tmp) / "run",
                       hyperparams=overrides, progress_bar=False, tensorboard=False,
                       eval_freq=0, eval_episodes=1, checkpoint_freq=0, torch_threads=threads)
        logged = last_logged(result.run_dir / "progress.csv")
    return {"setting": setting, "torch_threads": threads, **overrides,
            "timesteps": result.num_timesteps, "samples_per_s": logged["time/fps"],
            "rollout_s": logged["time/rollout_s"], "update_s": logged["time/update_s"]}


def measure(task_name: str, settings: Sequence[str], timesteps: int, repeats: int,
            changes: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Median samples/s and phase times per setting over ``repeats`` interleaved repetitions,
    with ``speedup`` over the first setting."""
    runs: dict[str, list[dict[str, Any]]] = {s: [] for s in settings}
    for _ in range(repeats):
        for setting in settings:
            runs[setting].append(time_setting(task_name, setting, timesteps, changes=changes))
    rows = []
    for results in runs.values():
        row = {k: v for k, v in results[0].items() if k not in ("samples_per_s", "rollout_s",
                                                                 "update_s")}
        for key in ("samples_per_s", "rollout_s", "update_s"):
            row[key] = statistics.median(r[key] for r in results)
        row["repeats"] = [r["samples_per_s"] for r in results]
        rows.append(row)
    for row in rows:
        row["speedup"] = row["samples_per_s"] / rows[0]["samples_per_s"]
    return rows


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-train-speed", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="guardians-gamma0.9")
    parser.add_argument("--timesteps", type=int, default=204_800)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="KEY=VALUE", help="change the recipe, as mozzie-train --set "
                        "(e.g. an earlier recipe, to measure before and after)")
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    for name in ("timesteps", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: measure, print the table, write the JSON."""
    args = parse_args(argv)
    from mozzie_train.sb3 import set_dotted

    task = get_task(args.task)
    changes: dict[str, Any] = {}
    for assignment in args.assignments:
        set_dotted(changes, assignment)
    rows = measure(task.name, args.settings, args.timesteps, args.repeats, changes)
    print(f"PPO on {task.id}, {args.timesteps} timesteps, median of {args.repeats}"
          + (f", with {changes}" if changes else "") + ":")
    print(f"{'setting':<16} {'samples/s':>10} {'rollout s':>10} {'update s':>9} {'speed-up':>9}")
    for row in rows:
        print(f"{row['setting']:<16} {row['samples_per_s']:>10,.0f} {row['rollout_s']:>10.1f} "
              f"{row['update_s']:>9.1f} {row['speedup']:>8.2f}x")
    report = {"task": task.id, "timesteps": args.timesteps, "repeats": args.repeats,
              "changes": changes, "rows": rows}
    path = write_json_atomic(args.out / "train_speed" / f"{task.id}.json", report)
    print(f"wrote {path}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
