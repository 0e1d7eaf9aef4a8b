"""``mozzie-ceiling``: the ceilings of the benchmark's tasks, on their test episodes.

Usage::

    mozzie-ceiling --task guardians-gamma0.5 [--task ...] [--bounds own-sight shared]
        [--episodes N | --quick] [--chunk 50] [--workers N] [--ray ADDRESS] [--out results]

For each task and bound (guardians: :data:`~mozzie_eval.ceiling.guardians.GUARDIAN_BOUNDS`;
pursuit: :data:`~mozzie_eval.ceiling.pursuit.PURSUIT_BOUNDS`) it plays the task's test episodes
(episode t seeded ``task.seed + t``, the protocol's) in chunks of ``--chunk`` episodes, each a
pure function of (task, bound, seeds) run inline, on ``--workers`` processes or on a Ray
cluster. Each chunk's answers are written atomically to
``<out>/ceiling/cache/<code>/<task id>/<bound>/<first seed>-<count>.json`` (``<code>`` a hash
of the modules' source), so a rerun reuses them and an interrupted one continues. The summary,
``<out>/ceiling/ceilings.json`` and ``ceilings.md``, gives per task and bound the upper bound
(a proportion with its Wilson interval for P_cap, a mean with its normal interval for a
return or J), the episodes no certificate decided, the solver's tolerance, and what executing
the plan in the environment achieved. The game and the mating swarm have no ceiling here (their
opponents adapt, or the model is stochastic, so no plan is exact): they are listed as such.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import TASKS, Task, get_task
from mozzie_eval.common.io import check_output_dir, read_json, write_json_atomic, write_text_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.sweep import Z_95, default_workers, wilson_interval

#: The modules whose source the cached answers depend on.
CODE = ("mozzie_envs.core", "mozzie_envs.guardians", "mozzie_envs.pursuit",
        "mozzie_baselines.guardians", "mozzie_baselines.pursuit_planner",
        "mozzie_eval.ceiling.guardians", "mozzie_eval.ceiling.pursuit")
#: Why a family has no ceiling.
NO_CEILING = {
    "game": "the intruders adapt to the guardians (a game, not a control problem)",
    "mating": "the other males and the female follow a stochastic model (no exact plan)",
}


def bounds_of(task: Task) -> tuple[str, ...]:
    """The bounds of a task's family (empty for the families without a ceiling)."""
    if task.family == "guardians":
        from mozzie_eval.ceiling.guardians import GUARDIAN_BOUNDS

        return GUARDIAN_BOUNDS
    if task.family == "pursuit":
        from mozzie_eval.ceiling.pursuit import PURSUIT_BOUNDS

        return PURSUIT_BOUNDS
    return ()


def run_chunk(task_id: str, bound: str, seeds: list[int]) -> dict[str, list]:
    """One chunk of one bound (a top-level function: picklable for workers and Ray)."""
    if get_task(task_id).family == "guardians":
        from mozzie_eval.ceiling.guardians import guardian_chunk

        return guardian_chunk(task_id, bound, seeds)
    from mozzie_eval.ceiling.pursuit import pursuit_chunk

    return pursuit_chunk(task_id, bound, seeds)


def _chunk_path(root: Path, task: Task, bound: str, seeds: list[int]) -> Path:
    return root / task.id / bound / f"{seeds[0]}-{len(seeds)}.json"


def compute(tasks: Sequence[Task], bounds: Sequence[str] | None, episodes: int | None,
            quick: bool, chunk: int, workers: int, ray: str | None, out: Path
            ) -> dict[str, Any]:
    """Compute (or read from the cache) every chunk, then summarise; returns ceilings.json."""
    from mozzie_eval.figures.fidelity_core import code_version

    root = out / "ceiling" / "cache" / code_version(CODE)
    jobs = []
    for task in tasks:
        n = episodes or (task.quick_episodes if quick else task.episodes)
        for bound in bounds_of(task):
            if bounds and bound not in bounds:
                continue
            for start in range(0, n, chunk):
                seeds = list(range(task.seed + start, task.seed + min(start + chunk, n)))
                jobs.append((task, bound, seeds))
    todo = [job for job in jobs if not _chunk_path(root, *job).is_file()]
    print(f"{len(jobs)} chunks, {len(jobs) - len(todo)} cached", flush=True)
    with open_executor(workers, ray) as executor:
        if executor is None:
            for task, bound, seeds in todo:
                write_json_atomic(_chunk_path(root, task, bound, seeds),
                                  run_chunk(task.id, bound, seeds))
        else:
            futures = {executor.submit(run_chunk, t.id, b, s): (t, b, s) for t, b, s in todo}
            for future, (task, bound, seeds) in futures.items():
                write_json_atomic(_chunk_path(root, task, bound, seeds), future.result())
    summary: dict[str, Any] = {"tasks": {}}
    for task in tasks:
        entry: dict[str, Any] = {"family": task.family, "metric": task.metric, "bounds": {}}
        if task.family in NO_CEILING:
            entry["none"] = NO_CEILING[task.family]
        for bound in bounds_of(task):
            parts = [read_json(_chunk_path(root, t, b, s)) for t, b, s in jobs
                     if t.id == task.id and b == bound]
            if parts:
                entry["bounds"][bound] = summarise(task, parts)
        summary["tasks"][task.id] = entry
    return summary


def summarise(task: Task, parts: list[dict[str, list]]) -> dict[str, Any]:
    """One bound's summary over its chunks: the bound and the achieved value with intervals."""
    values = {key: np.concatenate([np.asarray(p[key], dtype=float) for p in parts])
              for key in ("bound", "achieved", "undecided", "tolerance")}
    out: dict[str, Any] = {"episodes": int(len(values["achieved"])),
                           "undecided": int(values["undecided"].sum()),
                           "tolerance": float(np.nanmax(values["tolerance"], initial=0.0))}
    for key in ("bound", "achieved"):
        v = values[key]
        if not np.isfinite(v).any():
            continue
        if task.family == "guardians":  # a proportion: capturable / captured
            hits = int(np.nansum(v) + (values["undecided"].sum() if key == "bound" else 0))
            lo, hi = wilson_interval(hits, len(v))
            out[key] = {"estimate": hits / len(v), "ci": [lo, hi]}
        else:
            half = Z_95 * float(np.std(v, ddof=1)) / math.sqrt(len(v)) if len(v) > 1 else 0.0
            mean = float(np.mean(v))
            out[key] = {"estimate": mean, "ci": [mean - half, mean + half]}
    if task.family == "guardians" and parts and "planner" in parts[0]:
        out["planner"] = parts[0]["planner"][0]
    return out


def markdown(summary: dict[str, Any], command: str) -> str:
    """The summary as a Markdown page."""
    lines = ["# Ceilings", "", f"Generated by `{command}`.", "",
             "| task | bound | metric | best possible [95 %] | undecided | achieved [95 %] |",
             "|---|---|---|---|---|---|"]
    for task_id, entry in summary["tasks"].items():
        if "none" in entry:
            lines.append(f"| {task_id} | — | {entry['metric']} | none: {entry['none']} | | |")
        for bound, row in entry["bounds"].items():
            cells = [_interval(row.get(k)) for k in ("bound", "achieved")]
            lines.append(f"| {task_id} | {bound} | {entry['metric']} | {cells[0]} | "
                         f"{row['undecided']} of {row['episodes']} | {cells[1]} |")
    return "\n".join(lines) + "\n"


def _interval(value: dict[str, Any] | None) -> str:
    if not value:
        return "—"
    lo, hi = value["ci"]
    return f"{value['estimate']:.3f} [{lo:.3f}, {hi:.3f}]"


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-ceiling", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", action="append", dest="tasks", metavar="TASK",
                        help="a task name or id (repeat; default: every task)")
    parser.add_argument("--bounds", nargs="+", default=None,
                        help="only these bounds (default: every bound of each task's family)")
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--episodes", type=int, default=None,
                      help="test episodes per task (default: the protocol's)")
    size.add_argument("--quick", action="store_true", help="the tasks' quick episodes")
    parser.add_argument("--chunk", type=int, default=50, help="episodes per chunk (default 50)")
    parser.add_argument("--workers", type=int, default=default_workers(),
                        help="worker processes (default: the cores)")
    add_ray_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="output folder (default results/)")
    args = parser.parse_args(argv)
    for name in ("episodes", "chunk", "workers"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name}={value} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run ``mozzie-ceiling``; returns what ceilings.json holds."""
    args = parse_args(argv)
    tasks = [get_task(name) for name in (args.tasks or list(TASKS))]
    known = {b for task in tasks for b in bounds_of(task)}
    for bound in args.bounds or ():
        if bound not in known:
            raise ValueError(f"--bounds {bound!r} must be one of {sorted(known)} for these tasks")
    out = check_output_dir(args.out)
    summary = compute(tasks, args.bounds, args.episodes, args.quick, args.chunk, args.workers,
                      args.ray, out)
    command = "mozzie-ceiling " + " ".join(f"--task {t.name}" for t in tasks)
    if args.episodes or args.quick:
        command += f" --episodes {args.episodes}" if args.episodes else " --quick"
    previous = out / "ceiling" / "ceilings.json"
    merged = read_json(previous) if previous.is_file() else {"tasks": {}}
    merged["tasks"].update(summary["tasks"])  # other tasks' rows from earlier runs stay
    write_json_atomic(previous, merged)
    write_text_atomic(out / "ceiling" / "ceilings.md", markdown(merged, command))
    for line in markdown(summary, command).splitlines()[4:]:
        print(line)
    return merged


if __name__ == "__main__":  # pragma: no cover
    main()
