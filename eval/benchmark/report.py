"""The benchmark report: every task's scripted baselines and trained models, side by side.

Usage::

    mozzie-report --quick                 # minutes: baselines + a short PPO run
    mozzie-report --runs runs --out docs/benchmark   # the full protocol
        [--tasks pursuit-noisy guardians-gamma0.9 ...] [--episodes N] [--workers N]
        [--no-train] [--train-task pursuit-intercept] [--train-timesteps N]
        [--train-set key=value ...] [--no-plots]

For every task of :mod:`mozzie_envs.tasks` (or ``--tasks``) and each of its learning sides, the
side's scripted baselines and every trained model found under ``--runs`` (a folder holding
``<task id>/<run>/model.zip`` beside the ``run.json`` that :mod:`mozzie_train.sb3` writes) are
evaluated with :func:`mozzie_eval.benchmark.evaluate.evaluate` on the task's protocol (the same
seeds for
every
policy). In the game (guardians vs intruders) every guardian policy meets every intruder policy
(scripted and trained) in a J_G matrix. ``--episodes`` caps the protocol's episode count.

Plots (PNG): learning curves of the runs (validation score against timesteps, 95 % band);
P_cap against K_r (random swarming, Γ of guardians-gamma0.9) and against Γ (the baselines and
the learned guardian policies, each task's configuration at other Γ); the trajectories of
episode 0 of pursuit-intercept and of guardians-gamma0.9; the game's J_G heat map.
``report.md`` collects the tables, the plots and a short summary (the best scripted baseline
of each task with its interval, the learned policies against it, and the headline: learned
guardians' P_cap next to velocity alignment and random swarming at Γ = 0.9 and 0.5);
``report.json`` holds every number.

``--quick`` (the README's main job) plays each task's ``quick_episodes``, a coarse sweep grid,
and first trains PPO on ``--train-task`` (default pursuit-intercept) for ``--train-timesteps``
(default 250,000) on ``--train-seeds`` seeds (default 2, side by side on ``--workers`` cores)
into ``<out>/runs``, so that the report has learned policies and learning curves to show, and
says how many of the seeds learned to intercept (P_cap ≥ 0.9 on the test episodes). Default
``--out``: ``results/report`` (``results/report_quick`` with --quick).

Resumable: each evaluation is cached in ``<out>/cache.json`` under a key of everything it
depends on (task id, team, policy, the model file's SHA-256, opponent, episodes, seed), rewritten
atomically after each one; a rerun reuses finished evaluations, so an interrupted report
continues where it stopped; a damaged ``cache.json`` is warned about and its evaluations are
recomputed. Every file is written atomically.

Loading a model runs code (an SB3 zip holds pickles): the report prints every model file it will
load before loading any, and each one loaded is named in an ``UntrustedModelWarning``. Point
``--runs`` only at folders whose models you trust.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mozzie_envs.tasks import TASKS, get_task
from mozzie_eval.benchmark import seeds
from mozzie_eval.benchmark.report_cache import Cache, Evaluator
from mozzie_eval.benchmark.report_curves import plot_learning_curves
from mozzie_eval.benchmark.report_game import game_matrix, game_table, plot_game
from mozzie_eval.benchmark.report_paths import plot_guardian_paths, plot_pursuit_paths
from mozzie_eval.benchmark.report_quick import (
    DEFAULT_TRAIN_TASK,
    QUICK_TRAIN_SEEDS,
    QUICK_TRAIN_TIMESTEPS,
    quick_train,
    quick_training,
    quick_training_lines,
)
from mozzie_eval.benchmark.report_runs import find_runs, reproduce_commands
from mozzie_eval.benchmark.report_swarms import (
    mosquito_alignment,
    mosquito_alignment_table,
    plot_mosquito_alignment,
    plot_swarm_behaviour,
    swarm_behaviour,
    swarm_behaviour_table,
)
from mozzie_eval.benchmark.report_sweeps import SWEEP_TASK, plot_sweeps, sweeps
from mozzie_eval.benchmark.report_tables import (
    best,
    ceiling_lines,
    ceiling_of,
    load_ceilings,
    side_rows,
    side_table,
    summary_lines,
    tasks_page,
)
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import (
    check_output_dir,
    remove_stale_temps,
    write_json_atomic,
    write_text_atomic,
)
from mozzie_eval.common.sweep import default_workers
from mozzie_eval.figures.swarm_behaviour import summary as swarm_summary


def build_report(args: argparse.Namespace, argv: Sequence[str] = ()) -> dict[str, Any]:
    """Evaluate, plot and write the report; returns everything written to report.json."""
    start = time.perf_counter()
    # What the run's times depend on: the cores, and how busy the machine was as it began.
    machine = {"cpus": default_workers(),
               "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None}
    out: Path = args.out
    tasks = [get_task(name) for name in (args.tasks or list(TASKS))]
    remove_stale_temps(out)  # of a write that a killed report left unfinished
    evaluator = Evaluator(Cache(out / "cache.json"), args.quick, args.episodes, args.workers)
    folders = [Path(f) for f in args.runs]
    train_seconds, trained = None, []
    if args.quick and not args.no_train:
        t0 = time.perf_counter()
        print(f"training PPO on {args.train_task} for {args.train_timesteps} timesteps, "
              f"{args.train_seeds} seed(s) …", flush=True)
        trained = quick_train(args.train_task, args.train_timesteps, out, args.train_set,
                              args.train_seeds, args.workers)
        train_seconds = time.perf_counter() - t0
        folders.append(out / "runs")
    runs = find_runs(folders)
    if runs:  # loading a model runs its pickles: say which files before loading any
        print(f"loading {len(runs)} trained model(s) (pickles: only files you trust):",
              *(f"  {run.model}" for run in runs), sep="\n", flush=True)
    ceilings = load_ceilings(args.ceilings or out / "ceiling" / "ceilings.json")
    sections: dict[str, Any] = {}
    recipes: dict[str, Any] = {}
    lines = [f"# mozzie benchmark report{' (quick)' if args.quick else ''}", ""]
    body: list[str] = []
    for task in tasks:
        print(f"evaluating {task.id} …", flush=True)
        body += [f"## {task.id}", "", task.description, ""]
        if task.family == "game":
            matrix = game_matrix(task, runs, evaluator)
            sections[f"{task.id}/game"] = matrix
            body += [f"J_G (6.1) per episode, {evaluator.episodes_for(task)} episodes per cell "
                     f"(seeds {task.seed} …), mean [95 % interval]:", "", *game_table(matrix), ""]
            if not args.no_plots:
                plot_game(matrix, out / f"{task.name}_jg.png")
                body += [f"![J_G matrix]({task.name}_jg.png)", ""]
            continue
        for side in task.sides:
            rows = side_rows(task, side.team, runs, evaluator)
            sections[f"{task.id}/{side.team}"] = rows
            scripted = best(rows, "scripted")
            recipes[f"{task.id}/{side.team}"] = summaries = seeds.recipe_rows(
                rows, scripted, ceiling_of(task, ceilings))
            body += [f"{side.team}: {evaluator.episodes_for(task)} episodes (seeds {task.seed} "
                     f"…), metric [95 % interval]; bold: the best of each kind "
                     f"(bio-inspired, planner, learned); normalised: (metric − best "
                     f"bio-inspired) / (ceiling − best bio-inspired).", "",
                     *side_table(task, rows, ceiling_of(task, ceilings)), "",
                     *seeds.recipe_table(summaries, scripted), "",
                     *ceiling_lines(task, ceilings)]
    report: dict[str, Any] = {"quick": args.quick, "tasks": [t.to_dict() for t in tasks],
                              "runs": [str(r.folder) for r in runs], "sections": sections,
                              "recipes": recipes,
                              "workers": args.workers, "machine": machine,
                              "ceilings": {t.id: ceilings[t.id] for t in tasks if t.id in ceilings}}
    if trained and any(t.name == get_task(args.train_task).name for t in tasks):
        report["quick_training"] = quick = quick_training(
            get_task(args.train_task), trained, sections, train_seconds, args.workers)
        body = ["## The quick run", "", *quick_training_lines(quick), "", *body]
    plots = []
    if not args.no_plots:
        curves = plot_learning_curves(runs, out / "learning_curves.png", sections,
                                      ceilings)
        if curves:
            plots.append(("Learning curves (validation seeds)", curves.name))
        if any(t.family == "guardians" for t in tasks):
            print("sweeping P_cap against K_r and Γ …", flush=True)
            report["sweeps"] = sweep = sweeps(runs, evaluator, args.quick)
            plots.append(("P_cap against K_r and Γ", plot_sweeps(sweep, out / "pcap.png").name))
        if any(t.name == SWEEP_TASK for t in tasks):
            plots.append(("Guardians, episode 0",
                          plot_guardian_paths(runs, out / "guardian_paths.png").name))
            print("measuring the swarms' speeds …", flush=True)
            behaviour = swarm_behaviour(runs, args.quick)
            report["swarm_behaviour"] = {name: swarm_summary(stats)
                                         for name, stats in behaviour.items()}
            body += ["## What the swarms do at Γ = 0.9", "",
                     "Guardian speeds after the warm-up and the relative speed of each "
                     "intruder's first close encounter (< ρ_p), against the capture ball v0 of "
                     "(5.6); P_align: an intruder met aligned (‖v_T/P‖ ≤ v0) by some guardian "
                     "(§5.3.1). Learned runs on their own task (strategy or full control).", "",
                     *swarm_behaviour_table(behaviour), ""]
            plots.append(("Guardian and encounter speeds at Γ = 0.9", plot_swarm_behaviour(
                behaviour, out / "swarm_speeds.png").name))
            print("correlating the swarms (Chapter 2) …", flush=True)
            aligned = mosquito_alignment(runs, args.quick)
            report["mosquito_alignment"] = {
                name: {k: stats[k] for k in ("above_r_star", "mean_subgroup_size", "swarms")}
                for name, stats in aligned.items()}
            body += ["## Do the guardian swarms align like mosquitoes?", "",
                     "Chapter 2's analysis (`mozzie_envs.swarm_analysis`) of the guardians in "
                     "the last 5 s of the warm-up (the formed swarm, before any intruder), "
                     "sampled every 0.04 s like the tracking data: the share of pair "
                     "correlations C_ij (2.3) above r* = 0.75 (one sample per episode or swarm) "
                     "and the mean size of the subgroups of two or more, beside the §2.3 "
                     "mosquito models (3-D; the guardians fly in 2-D, where two random "
                     "directions are more often close to parallel or antiparallel). The figure "
                     "adds one instantaneous interaction graph per swarm (leader → follower, "
                     "Fig. 2.4-a's kind).", "",
                     *mosquito_alignment_table(aligned), ""]
            plots.append(("Pair correlations of the swarms (Chapter 2)", plot_mosquito_alignment(
                aligned, out / "swarm_correlation.png").name))
        if any(t.name == "pursuit-intercept" for t in tasks):
            plots.append(("Pursuit, episode 0",
                          plot_pursuit_paths(runs, out / "pursuit_paths.png").name))
    seconds = time.perf_counter() - start
    report.update(seconds=seconds, train_seconds=train_seconds)
    lines += ["## Summary", "", *summary_lines(sections, ceilings), "",
              f"Generated by `mozzie-report{' --quick' if args.quick else ''}` in "
              f"{seconds:.0f} s" + (f" (of which training {train_seconds:.0f} s)"
                                    if train_seconds else "") + f"; {len(runs)} trained "
              f"model(s) found; {evaluator.cache.computed} evaluations computed, "
              f"{evaluator.cache.reused} reused from cache.json.", ""]
    lines += body
    for title, name in plots:
        lines += [f"## {title}", "", f"![{title}]({name})", ""]
    lines += ["## Reproduce", "", "```bash", *reproduce_commands(runs, argv), "```", ""]
    write_text_atomic(out / "report.md", "\n".join(lines))
    write_text_atomic(out / "tasks.md", tasks_page(tasks, sections, evaluator, ceilings))
    write_json_atomic(out / "report.json", report)
    return report


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="quick episodes + a short run")
    parser.add_argument("--tasks", nargs="+", default=None, help="task names (default: all)")
    parser.add_argument("--runs", nargs="*", default=["runs"], type=Path,
                        help="folders searched for trained models (default: runs); their "
                        "model.zip files are pickles and are loaded: point only at trusted ones")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--episodes", type=int, default=None, help="cap on episodes per cell")
    parser.add_argument("--workers", type=int, default=default_workers())
    parser.add_argument("--no-train", action="store_true", help="--quick without training")
    parser.add_argument("--train-task", default=DEFAULT_TRAIN_TASK)
    parser.add_argument("--train-timesteps", type=int, default=QUICK_TRAIN_TIMESTEPS)
    parser.add_argument("--train-seeds", type=int, default=QUICK_TRAIN_SEEDS,
                        help="seeds of the quick run, up to --workers at once (default "
                        f"{QUICK_TRAIN_SEEDS})")
    parser.add_argument("--train-set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="hyperparameter overrides of the quick run (as mozzie-train --set)")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--ceilings", type=Path, default=None,
                        help="ceilings.json of mozzie-ceiling (default: <out>/ceiling/"
                        "ceilings.json where it exists)")
    args = parser.parse_args(argv)
    for name in ("episodes", "workers", "train_timesteps", "train_seeds"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, not {value}")
    if args.out is None:
        args.out = Path("results") / ("report_quick" if args.quick else "report")
    check_output_dir(args.out)
    if not args.no_plots:  # the figures, drawn after the evaluations
        require_extra("matplotlib", "plot", "mozzie-report", "pass --no-plots")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: build the report and print its summary."""
    args = parse_args(argv)
    report = build_report(args, sys.argv[1:] if argv is None else argv)
    print("\n".join(summary_lines(report["sections"])))
    print(f"wrote {args.out / 'report.md'} ({report['seconds']:.0f} s)")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
