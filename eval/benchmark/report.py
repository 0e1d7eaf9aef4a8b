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
import concurrent.futures
import dataclasses
import functools
import hashlib
import json
import math
import multiprocessing
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.swarm_analysis import R_STAR
from mozzie_envs.tasks import SUPERSEDED, TASKS, Task, get_task, tuned_entries
from mozzie_eval.benchmark import seeds
from mozzie_eval.benchmark.evaluate import evaluate, format_interval
from mozzie_eval.benchmark.policies import is_model_path, task_policy
from mozzie_eval.ceiling import planner_specs
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import (
    check_output_dir,
    new_figure,
    read_json,
    read_json_cache,
    remove_stale_temps,
    save_figure_atomic,
    write_json_atomic,
    write_text_atomic,
)
from mozzie_eval.common.sweep import default_workers
from mozzie_eval.figures.swarm_behaviour import summary as swarm_summary

QUICK_TRAIN_TIMESTEPS = 250_000
#: Seeds of the quick run, trained side by side (one per core).
QUICK_TRAIN_SEEDS = 2
#: A pursuit seed counts as having learned to intercept at this P_cap on the test episodes.
LEARNED_P_CAP = 0.9
DEFAULT_TRAIN_TASK = "pursuit-intercept"
#: P_cap sweeps: K_r of random swarming at the Γ of guardians-gamma0.9, and Γ for every policy.
SWEEP_KR = (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
SWEEP_GAMMA = (0.5, 0.7, 0.9, 1.1)
QUICK_SWEEP_KR = (0.0, 0.2, 0.5, 0.9)
QUICK_SWEEP_GAMMA = (0.5, 0.9)
SWEEP_TASK = "guardians-gamma0.9"
#: The Γ = 0.9 tasks (one per track) whose learned swarms are swept over Γ (:func:`sweeps`) and
#: measured (:func:`swarm_behaviour`); a learned run of another task is evaluated on its own.
GAMMA_0_9_TASKS = ("guardians-gamma0.9", "guardians-strategy-gamma0.9")
#: The headline: learned guardians against these two at Γ = 0.9 and 0.5.
HEADLINE_TASKS = ("guardians-gamma0.9", "guardians-gamma0.5")
HEADLINE_BASELINES = ("VelocityAlignment", "RandomSwarming:k_r=0.2")


# ------------------------------------------------------------------------------------- runs
@dataclasses.dataclass(frozen=True)
class Run:
    """A trained model found on disk: its task, team, algorithm, seed and files."""

    task: str
    team: str
    algo: str
    seed: int
    model: Path
    folder: Path
    timesteps: int | None

    @property
    def task_name(self) -> str:
        """The run's task without its version (``guardians-gamma0.9``)."""
        return self.task.rsplit("-v", 1)[0]

    @property
    def stale(self) -> bool:
        """Whether the run was trained on an older version of its task than the suite's."""
        return self.task_name in TASKS and TASKS[self.task_name].id != self.task

    @property
    def label(self) -> str:
        """The policy's name in tables: ``<algo> seed<S> (<run folder>)``, with the task it was
        trained on when that is an older version (the report evaluates it on that version where
        the suite keeps it, :data:`~mozzie_envs.tasks.SUPERSEDED`, else on the current one)."""
        trained = f", trained on {self.task}" if self.stale else ""
        return f"{self.algo.upper()} seed{self.seed} ({self.folder.name}{trained})"

    def evaluations(self) -> list[dict[str, Any]]:
        """The run's learning curve (``evaluations.json``), [] if it has none."""
        from mozzie_train.callbacks import read_evaluations

        return read_evaluations(self.folder, up_to=sys.maxsize)


def find_runs(folders: Sequence[Path]) -> list[Run]:
    """Every ``model.zip`` with a ``run.json`` beside it under ``folders``, sorted by path, and
    every ``train.rllib`` run (a ``run.json`` beside a ``checkpoint.json``), one per team.

    The model evaluated is the run's ``best_model.zip`` where it has one (the checkpoint with the
    best validation score: model selection on the validation episodes, which the test episodes
    never meet), else its final ``model.zip``; an RLlib run's, its latest checkpoint's actor."""
    runs = []
    for folder in folders:
        for meta in sorted(Path(folder).glob("**/run.json")):
            if not (meta.parent / "model.zip").is_file():
                runs += _rllib_runs(meta)
                continue
            best = meta.parent / "best_model.zip"
            model = best if best.is_file() else meta.parent / "model.zip"
            info = read_json(meta)
            task = info.get("task", {})
            task_id = task.get("id") if isinstance(task, dict) else str(task)
            runs.append(Run(task=str(task_id), team=str(info.get("team")),
                            algo=str(info.get("algo", "?")), seed=int(info.get("seed", 0)),
                            model=model, folder=meta.parent,
                            timesteps=info.get("num_timesteps") or info.get("timesteps")))
    return runs


def _rllib_runs(meta: Path) -> list[Run]:
    """The runs of a ``train.rllib`` run directory, one per learning team (its latest
    checkpoint's actor, which :func:`~mozzie_eval.benchmark.policies.make_policy` loads from the
    folder)."""
    if not (meta.parent / "checkpoint.json").is_file():
        return []
    info = read_json(meta)
    if info.get("library") != "rllib":
        return []
    task = info.get("task", {})
    task_id = task.get("id") if isinstance(task, dict) else str(task)
    return [Run(task=str(task_id), team=str(team), algo=f"rllib-{info.get('algo', 'ppo')}",
                seed=int(info.get("seed", 0)), model=meta.parent, folder=meta.parent,
                timesteps=info.get("env_steps"))
            for team in info.get("teams", [])]


# ------------------------------------------------------------------------------------ cache
class Cache:
    """Finished evaluations by key, persisted atomically after each one (resumable reports)."""

    def __init__(self, path: Path):
        self.path = path
        self.entries: dict[str, Any] = read_json_cache(path)
        self.computed = self.reused = 0

    def get_or_run(self, key: str, compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        """The cached result of ``key``, else ``compute()`` stored under it."""
        if key in self.entries:
            self.reused += 1
        else:
            self.computed += 1
            self.entries[key] = json.loads(json.dumps(compute(), default=_jsonable))
            # Plain json keeps NaN (a mean over no episodes) as NaN, so a cached result reads
            # back exactly as computed.
            write_text_atomic(self.path, json.dumps(self.entries))
        return self.entries[key]


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def _fingerprint(spec: Any) -> str:
    """A spec's identity for the cache: the file's SHA-256 for a model, else the spec."""
    if isinstance(spec, (str, Path)) and is_model_path(spec) and Path(spec).is_file():
        stat = Path(spec).stat()
        return _file_digest(str(Path(spec).resolve()), stat.st_mtime_ns, stat.st_size)
    return str(spec)


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    """SHA-256 prefix of a file, hashed once per (path, mtime, size): sweeps ask repeatedly."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


class Evaluator:
    """:func:`mozzie_eval.benchmark.evaluate.evaluate` through the cache, with the report's episode
    budget."""

    def __init__(self, cache: Cache, quick: bool, episodes: int | None, workers: int):
        self.cache, self.quick, self.episodes, self.workers = cache, quick, episodes, workers

    def episodes_for(self, task: Task) -> int:
        """The protocol's episodes (quick ones with --quick), capped by --episodes."""
        n = task.quick_episodes if self.quick else task.episodes
        return min(n, self.episodes) if self.episodes else n

    def __call__(self, task: Task, spec: Any, team: str, opponent: Any = None,
                 label: str | None = None) -> dict[str, Any]:
        episodes = self.episodes_for(task)
        key = json.dumps([task.id, team, _fingerprint(spec), _fingerprint(opponent), episodes,
                          task.seed, _config_key(task)])
        result = self.cache.get_or_run(key, lambda: evaluate(
            task, spec, team=team, opponent=opponent, episodes=episodes,
            workers=self.workers))
        return {**result, "policy": label or result["policy"]}


def _config_key(task: Task) -> str:
    """A short hash of the task's configuration (sweeps evaluate tasks at other Γ, K_r)."""
    text = json.dumps(task.to_dict()["config"], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


# ---------------------------------------------------------------------------------- sections
#: The bound of each family that every policy is under (the ceiling of the normalised score).
CEILING_BOUND = {"guardians": "omniscient", "pursuit": "known-manoeuvre"}


def load_ceilings(path: Path | None) -> dict[str, Any]:
    """``ceilings.json`` of ``mozzie-ceiling`` (task id -> its bounds), {} where there is none."""
    if path is None or not Path(path).is_file():
        return {}
    return read_json(path).get("tasks", {})


def ceiling_of(task: Task, ceilings: dict[str, Any]) -> dict[str, Any] | None:
    """The task's ceiling (its family's :data:`CEILING_BOUND`), None if not computed."""
    row = ceilings.get(task.id, {}).get("bounds", {}).get(CEILING_BOUND.get(task.family, ""))
    return None if row is None else row.get("bound")


def normalised_score(row: dict[str, Any], scripted: dict[str, Any] | None,
                     ceiling: dict[str, Any] | None) -> float | None:
    """(metric − best bio-inspired) / (ceiling − best bio-inspired); None where undefined
    (no ceiling, or the best bio-inspired strategy at it)."""
    if scripted is None or ceiling is None:
        return None
    room = ceiling["estimate"] - scripted["score"]["estimate"]
    if abs(room) < 1e-12:
        return None
    return (row["score"]["estimate"] - scripted["score"]["estimate"]) / room


def ceiling_lines(task: Task, ceilings: dict[str, Any]) -> list[str]:
    """What ``mozzie-ceiling`` found for the task: each bound and what its plan achieved."""
    entry = ceilings.get(task.id)
    if not entry:
        return []
    if entry.get("none"):
        return [f"Ceiling: none ({entry['none']}).", ""]
    parts = []
    for bound, row in entry["bounds"].items():
        upper = f"bound {format_interval(row['bound'])}" if row.get("bound") else "no bound"
        parts.append(f"{bound}: {upper}, achieved {format_interval(row['achieved'])}"
                     + (f", {row['undecided']} undecided" if row["undecided"] else ""))
    return ["Ceilings (`mozzie-ceiling`, the same test episodes): " + "; ".join(parts)
            + f". The normalised score uses the {CEILING_BOUND[task.family]} bound.", ""]


def side_rows(task: Task, team: str, runs: list[Run], evaluator: Evaluator
              ) -> list[dict[str, Any]]:
    """Evaluations of the side's scripted baselines, its planner, then its trained models."""
    side = task.side(team)
    rows = [{**evaluator(task, spec, team), "kind": "scripted"} for spec in side.baselines]
    rows += [{**evaluator(task, spec, team), "kind": "planner"}
             for spec in planner_specs(task, team)]
    for run in runs:
        if run.task_name == task.name and run.team == team:
            # A superseded version is still defined: its runs play the task they learned.
            own = SUPERSEDED.get(run.task, task)
            rows.append({**evaluator(own, str(run.model), team, label=run.label),
                         "kind": "learned", "run": str(run.folder)})
    return rows


def best(rows: list[dict[str, Any]], kind: str) -> dict[str, Any] | None:
    """The row of ``kind`` with the best score (by the metric's direction), None if none."""
    candidates = [r for r in rows if r["kind"] == kind and math.isfinite(r["score"]["estimate"])]
    if not candidates:
        return None
    sign = 1 if candidates[0]["higher_is_better"] else -1
    return max(candidates, key=lambda r: sign * r["score"]["estimate"])


#: How each kind of row is named in the tables.
KIND_LABELS = {"scripted": "bio-inspired", "planner": "planner", "learned": "learned"}


def side_table(task: Task, rows: list[dict[str, Any]],
               ceiling: dict[str, Any] | None = None) -> list[str]:
    """Markdown table: policy, kind, the side's metric (bold: the best of each kind), the
    normalised score against ``ceiling`` (learned and planner rows), then the other metrics."""
    if not rows:
        return []
    metric = rows[0]["metric"]
    others = [m for m in rows[0]["metrics"] if m != metric]
    arrow = "↑" if rows[0]["higher_is_better"] else "↓"
    lines = ["| policy | kind | " + f"**{metric}** {arrow} | normalised | "
             + " | ".join(others) + " |", "|---" * (len(others) + 4) + "|"]
    top = {id(best(rows, kind)) for kind in KIND_LABELS}
    scripted = best(rows, "scripted")
    for row in rows:
        score = format_interval(row["score"])
        score = f"**{score}**" if id(row) in top else score
        norm = (normalised_score(row, scripted, ceiling) if row["kind"] != "scripted"
                else None)
        cells = [format_interval(row["metrics"][m]) for m in others]
        lines.append(f"| {row['policy']} | {KIND_LABELS.get(row['kind'], row['kind'])} | "
                     f"{score} | {'—' if norm is None else f'{norm:.2f}'} | "
                     + " | ".join(cells) + " |")
    return lines


def game_matrix(task: Task, runs: list[Run], evaluator: Evaluator) -> dict[str, Any]:
    """J_G of every guardian policy (scripted + learned) against every intruder policy."""
    def policies(team: str) -> dict[str, Any]:
        side = task.side(team)
        scripted = {spec: spec for spec in side.baselines}
        learned = {run.label: str(run.model) for run in runs
                   if run.task_name == task.name and run.team == team}
        return {**scripted, **learned}

    guardians, intruders = policies("guardians"), policies("intruders")
    cells = {g: {i: evaluator(task, gspec, "guardians", opponent=ispec)
                 for i, ispec in intruders.items()} for g, gspec in guardians.items()}
    return {"guardians": list(guardians), "intruders": list(intruders), "cells": cells}


def game_table(matrix: dict[str, Any]) -> list[str]:
    """Markdown J_G matrix; each row's best response (lowest J_G) in bold, maximin row named."""
    g_names, i_names, cells = matrix["guardians"], matrix["intruders"], matrix["cells"]
    lines = ["| guardians \\ intruders | " + " | ".join(i_names) + " | worst case |",
             "|---" * (len(i_names) + 2) + "|"]
    worst = {}
    for g in g_names:
        means = [cells[g][i]["score"]["estimate"] for i in i_names]
        low = min(means)
        worst[g] = low
        row = [(f"**{format_interval(cells[g][i]['score'])}**" if m == low
                else format_interval(cells[g][i]["score"])) for i, m in zip(i_names, means,
                                                                             strict=True)]
        lines.append(f"| {g} | " + " | ".join(row) + f" | {low:.3f} |")
    maximin = max(worst, key=worst.get)
    lines += ["", f"Guardians' maximin policy among these: **{maximin}** (worst case "
              f"J_G = {worst[maximin]:.3f}); bold: each row's best response of the intruders."]
    return lines


# ------------------------------------------------------------------------------------ sweeps
def task_at(task: Task, gamma: float | None = None) -> Task:
    """The task's configuration at another Γ (v_T solved from (5.2) with the guardians, α and
    the rest kept, §5.3.3); not a benchmark task any more, so only for sweeps."""
    if gamma is None:
        return task
    config = task.config
    speed, _ = analysis.speed_from_nondimensional(gamma, config.alpha, config.accel_limit,
                                                  config.rho_s)
    return dataclasses.replace(task, config=GuardiansConfig.from_kwargs(
        config, intruder_speed=float(speed)))


def _sweep_base(run: Run, sweep_task: Task) -> Task:
    """The task a learned guardian run is swept on: the sweep task in the run's control track,
    with the decision interval of the version it was trained on (a superseded one's, if so)."""
    own = SUPERSEDED.get(run.task) or get_task(run.task_name)
    base = dataclasses.replace(sweep_task, action_repeat=own.action_repeat)
    control = own.config.control
    if control == sweep_task.config.control:
        return base
    return dataclasses.replace(base, config=GuardiansConfig.from_kwargs(
        sweep_task.config, control=control))


def gamma_0_9_policies(runs: list[Run]) -> dict[str, tuple[Any, Task]]:
    """The guardian policies compared at Γ = 0.9, each with the task it plays: the headline
    baselines on the sweep task, and the learned runs of the Γ = 0.9 tasks on the sweep task in
    their own track (:func:`_sweep_base`). The scripted strategies score the same in both tracks
    (tests/test_strategy_control.py); a strategy-track model sets only the swarming force."""
    task = get_task(SWEEP_TASK)
    policies: dict[str, tuple[Any, Task]] = {spec: (spec, task) for spec in HEADLINE_BASELINES}
    policies.update({f"{run.label} [{run.task}]": (str(run.model), _sweep_base(run, task))
                     for run in runs if run.team == "guardians"
                     and run.task_name in GAMMA_0_9_TASKS})
    return policies


def sweeps(runs: list[Run], evaluator: Evaluator, quick: bool) -> dict[str, Any]:
    """P_cap against K_r (random swarming) and against Γ (the headline baselines and the learned
    guardians of the Γ = 0.9 tasks, each in its own track)."""
    task = get_task(SWEEP_TASK)
    krs = QUICK_SWEEP_KR if quick else SWEEP_KR
    gammas = QUICK_SWEEP_GAMMA if quick else SWEEP_GAMMA
    kr = [evaluator(task, f"RandomSwarming:k_r={k}", "guardians") for k in krs]
    by_gamma = {name: [evaluator(task_at(base, g), spec, "guardians") for g in gammas]
                for name, (spec, base) in gamma_0_9_policies(runs).items()}
    return {"k_r": list(krs), "k_r_results": kr, "gamma": list(gammas),
            "gamma_results": by_gamma, "task": task.id}


# ------------------------------------------------------------------------------------- plots
def _band(ax, x, results, label, **style):
    est = np.array([r["score"]["estimate"] for r in results])
    lo = np.array([r["score"]["ci"][0] for r in results])
    hi = np.array([r["score"]["ci"][1] for r in results])
    line, = ax.plot(x, est, marker="o", label=label, **style)
    ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)


def plot_sweeps(data: dict[str, Any], path: Path) -> Path:
    """(a) P_cap against K_r of random swarming; (b) P_cap against Γ for every policy."""
    fig = new_figure(figsize=(11, 4.2), layout="constrained")
    ax_kr, ax_g = fig.subplots(1, 2, sharey=True)
    _band(ax_kr, data["k_r"], data["k_r_results"], "RandomSwarming")
    ax_kr.set_xlabel("K_r")
    ax_kr.set_ylabel("P_cap (95 % Wilson band)")
    ax_kr.set_title(f"(a) random swarming, {data['task']}")
    for name, results in data["gamma_results"].items():
        _band(ax_g, data["gamma"], results, name)
    ax_g.set_xlabel("Γ (5.2)")
    ax_g.set_title("(b) P_cap against Γ (α = 0.5, N_P = 10)")
    ax_g.legend(fontsize=7)
    for ax in (ax_kr, ax_g):
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    return save_figure_atomic(fig, path, dpi=120)


def tuned_best(task_id: str, team: str) -> dict[str, Any] | None:
    """The best tuned scripted baseline of ``team`` on ``task_id`` by its validation score
    (``mozzie_envs/tuned_baselines.json``: the learning curves' validation episodes), or None."""
    name = task_id.rsplit("-v", 1)[0]
    if name not in TASKS or TASKS[name].id != task_id:
        return None  # an older version's tuned baselines solved another problem
    side = TASKS[name].side(team)
    entries = [e for e in tuned_entries(task_id) if e.get("team", team) == team]
    if not entries:
        return None
    sign = 1.0 if side.higher_is_better else -1.0
    return max(entries, key=lambda e: sign * e["validation"]["estimate"])


#: The horizontal lines of a learning curve: (row kind, label, line style).
REFERENCE_LINES = (("scripted", "best bio-inspired", ":"), ("planner", "planner", "--"))


def reference_lines(task_id: str, team: str, sections: dict[str, Any] | None,
                    ceilings: dict[str, Any] | None) -> list[tuple[str, float, str]]:
    """(label, value, line style) of the scale a learning curve is read against: the best
    bio-inspired strategy and the planner on the report's test episodes, and the task's ceiling
    (:func:`ceiling_of`); without a report section, the best tuned scripted baseline's
    validation score (:func:`tuned_best`)."""
    rows = (sections or {}).get(f"{task_id}/{team}")
    lines = []
    if rows:
        for kind, label, style in REFERENCE_LINES:
            top = best(rows, kind)
            if top is not None:
                name, tuned = top["policy"].partition(":")[::2]
                name += " (tuned)" if tuned and kind == "scripted" else ""
                lines.append((f"{label} (test): {name} {top['score']['estimate']:.3f}",
                              top["score"]["estimate"], style))
    else:
        scripted = tuned_best(task_id, team)
        if scripted is not None:
            lines.append((f"best tuned scripted: {scripted['strategy']} "
                          f"{scripted['validation']['estimate']:.3f}",
                          scripted["validation"]["estimate"], ":"))
    task = task_of(task_id)
    ceiling = ceiling_of(task, ceilings or {}) if task is not None else None
    if ceiling is not None:
        bound = CEILING_BOUND.get(task.family, "ceiling")
        lines.append((f"ceiling ({bound} bound): {ceiling['estimate']:.3f}",
                      ceiling["estimate"], "-."))
    return lines


def plot_learning_curves(runs: list[Run], path: Path, sections: dict[str, Any] | None = None,
                         ceilings: dict[str, Any] | None = None) -> Path | None:
    """Validation score against timesteps for every run with evaluations, one panel per task,
    with the scale it is read against as horizontal lines (:func:`reference_lines`): the best
    bio-inspired strategy, the planner and the ceiling."""
    curves = [(run, run.evaluations()) for run in runs]
    curves = [(run, ev) for run, ev in curves if ev]
    if not curves:
        return None
    keys = sorted({(run.task, run.team) for run, _ in curves})
    cols = min(3, len(keys))
    rows = -(-len(keys) // cols)
    fig = new_figure(figsize=(5.2 * cols, 4 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[len(keys):]:
        ax.set_visible(False)
    for ax, (task_id, team) in zip(axes, keys, strict=False):
        for run, ev in curves:
            if (run.task, run.team) != (task_id, team):
                continue
            x = np.array([e["timesteps"] for e in ev], float)
            y = np.array([e["score"] for e in ev], float)
            lo = np.array([e.get("ci_low", np.nan) for e in ev], float)
            hi = np.array([e.get("ci_high", np.nan) for e in ev], float)
            line, = ax.plot(x, y, marker=".", label=run.label)
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)
            if "p_enctr" in ev[0]:  # P_cap can stay 0 while the swarm learns to meet intruders
                enc = np.array([np.nan if e.get("p_enctr") is None else e["p_enctr"]
                                for e in ev], float)
                ax.plot(x, enc, ls="--", color=line.get_color(), label=f"{run.label}: P_enctr")
        for label, value, style in reference_lines(task_id, team, sections, ceilings):
            ax.axhline(value, color="k", ls=style, lw=1.2, label=label)
        metric = get_task(task_id.rsplit("-v", 1)[0]).side(team).metric
        if metric == "return":  # early returns are thousands below the final ones
            ax.set_yscale("symlog", linthresh=10.0)
        elif metric.startswith("p_"):  # a probability: the whole scale, up to the ceiling
            ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"{task_id} ({team})", fontsize=9)
        ax.set_xlabel("timesteps (SB3 rows × steps)")
        ax.set_ylabel(f"validation {metric}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    return save_figure_atomic(fig, path, dpi=120)


def plot_pursuit_paths(runs: list[Run], path: Path) -> Path:
    """Episode 0 of pursuit-intercept (the protocol's first seed): every policy's path."""
    from mozzie_eval.common.rollout import rollout
    from mozzie_eval.figures.pursuit_table import _law_colors, plot_pursuer_paths

    task = get_task("pursuit-intercept")
    specs = {spec: spec for spec in task.side().baselines}
    specs.update({run.label: str(run.model) for run in runs if run.task_name == task.name})
    by_policy = {name: rollout(task.config, task_policy(spec, "pursuer", task),
                               num_envs=1, seed=task.seed, record=True)
                 for name, spec in specs.items()}
    fig = new_figure(figsize=(6, 6), layout="constrained")
    ax = fig.subplots()
    plot_pursuer_paths(ax, by_policy, _law_colors(list(by_policy)))
    ax.set_title(f"{task.id}, episode 0 (seed {task.seed})")
    ax.legend(fontsize=7)
    return save_figure_atomic(fig, path, dpi=120)


def guardian_paths(task: Task, spec: Any, max_steps: int | None = None) -> dict[str, np.ndarray]:
    """Episode 0 of ``task`` (seed ``task.seed``) under a guardian policy: positions over time
    of the guardians (T, N_P, 2) and intruders (T, N_T, 2), until the episode ends."""
    from mozzie_envs.guardians.batch import GuardiansBatch
    from mozzie_eval.common.sweep import chunk_policy_seed, prepare_policy

    batch = GuardiansBatch(task.config, 1)
    obs = batch.reset(seed=task.seed)
    policy = prepare_policy(task_policy(spec, "guardians", task), task.config,
                            chunk_policy_seed(task.seed, 0))
    n = batch.n_guardians
    frames = [batch.pos[0].copy()]
    present = [batch.present[0].copy()]
    for _ in range(max_steps or task.config.max_steps):
        result = batch.step(policy(obs))
        obs = result.obs
        frames.append(batch.pos[0].copy())
        present.append(batch.present[0].copy())
        if result.terminated[0] or result.truncated[0]:
            break
    pos = np.stack(frames)
    intruders = np.where(np.stack(present)[..., None], pos[:, n:], np.nan)
    return {"guardians": pos[:, :n], "intruders": intruders}


def swarm_behaviour(runs: list[Run], quick: bool) -> dict[str, dict[str, Any]]:
    """:func:`mozzie_eval.figures.swarm_behaviour.encounter_statistics` of
    :func:`gamma_0_9_policies`
    over the protocol's first 100 episodes (10 with ``quick``)."""
    from mozzie_eval.figures.swarm_behaviour import encounter_statistics

    episodes = 10 if quick else 100
    return {name: encounter_statistics(on, spec, episodes) for name, (spec, on) in
            gamma_0_9_policies(runs).items()}


def swarm_behaviour_table(data: dict[str, dict[str, Any]]) -> list[str]:
    """The Markdown table of :func:`swarm_behaviour` (medians, fractions)."""
    lines = ["| policy | median guardian speed (m/s) | median encounter speed (m/s) | "
             "encounters within v0 | P_align |", "|---|---|---|---|---|"]
    for name, stats in data.items():
        s = swarm_summary(stats)
        lines.append(f"| {name} | {s['median_speed']:.2f} | {s['median_encounter_speed']:.2f} | "
                     f"{s['encounters_within_v0']:.2f} | {s['p_align']:.2f} |")
    return lines


def plot_swarm_behaviour(data: dict[str, dict[str, Any]], path: Path) -> Path:
    """Histograms of the guardians' speeds and of the encounter speeds, with v0 (5.6)."""
    fig = new_figure(figsize=(11, 4), layout="constrained")
    speed_ax, enc_ax = fig.subplots(1, 2)
    for name, stats in data.items():
        speed_ax.hist(stats["speed"], bins=40, range=(0, 3), density=True, histtype="step",
                      label=name)
        enc_ax.hist(stats["encounter_speed"], bins=30, range=(0, 6), density=True,
                    histtype="step", label=name)
    v0 = next(iter(data.values()))["v0"] if data else float("nan")
    enc_ax.axvline(v0, color="k", ls=":", label=f"v0 (5.6) = {v0:.2f} m/s")
    speed_ax.set_xlabel("guardian speed after the warm-up (m/s)")
    enc_ax.set_xlabel("relative speed at the first close encounter (m/s)")
    for ax in (speed_ax, enc_ax):
        ax.set_ylabel("density")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    return save_figure_atomic(fig, path, dpi=120)


def mosquito_alignment(runs: list[Run], quick: bool) -> dict[str, dict[str, Any]]:
    """Chapter 2's correlation analysis
    (:func:`mozzie_eval.figures.swarm_behaviour.alignment_statistics`)
    of the guardian swarms of :func:`gamma_0_9_policies` in the swarming phase (50 episodes, 5
    with ``quick``), beside the §2.3 mosquito models (8 swarms, 2 with ``quick``)."""
    from mozzie_eval.figures.mosquito_swarms import MODELS
    from mozzie_eval.figures.swarm_behaviour import alignment_statistics, swarm_trajectories

    episodes, swarms = (5, 2) if quick else (50, 8)
    data = {name: alignment_statistics(swarm_trajectories(on, spec, episodes))
            for name, (spec, on) in gamma_0_9_policies(runs).items()}
    for label, make in MODELS.items():
        if label != "random walk":
            data[f"mosquito model {label}"] = alignment_statistics(
                [make(10, 2000, s) for s in range(swarms)])
    return data


def mosquito_alignment_table(data: dict[str, dict[str, Any]]) -> list[str]:
    """The Markdown table of :func:`mosquito_alignment`."""
    lines = ["| swarm | pairs above r* = 0.75 | mean subgroup size (≥ 2) | swarms |",
             "|---|---|---|---|"]
    for name, stats in data.items():
        share, size = stats["above_r_star"], stats["mean_subgroup_size"]
        lines.append(f"| {name} | {format_interval(share)} | {size['estimate']:.2f} | "
                     f"{stats['swarms']} |")
    return lines


def plot_mosquito_alignment(data: dict[str, dict[str, Any]], path: Path) -> Path:
    """Top: densities of the pair correlation C_ij (2.3) of each swarm, r* dashed. Bottom: one
    instantaneous interaction graph per swarm (Fig. 2.4-a's kind: an arrow from each leader to
    its follower, at the agents' positions, x–y plane)."""
    fig = new_figure(figsize=(max(7.0, 2.4 * len(data)), 7.0), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.3, 1.0])
    ax = top.subplots()
    for name, stats in data.items():
        ax.hist(stats["values"], bins=40, range=(-1, 1), density=True, histtype="step",
                label=name)
    ax.axvline(R_STAR, color="k", ls="--", lw=1, label="r* = 0.75")
    ax.set(xlabel="pair correlation C_ij (2.3)", ylabel="density")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    graphs = bottom.subplots(1, max(len(data), 1), squeeze=False)[0]
    for gax, (name, stats) in zip(graphs, data.items(), strict=False):
        positions = np.asarray(stats["snapshot"]["positions"])
        gax.plot(positions[:, 0], positions[:, 1], "o", ms=4, color="0.3")
        for leader, follower in stats["snapshot"]["edges"]:
            gax.annotate("", xy=positions[follower], xytext=positions[leader],
                         arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 0.8})
        gax.set_aspect("equal", adjustable="datalim")
        gax.set_title(f"{name[:28]}\n{len(stats['snapshot']['edges'])} edges", fontsize=6)
        gax.tick_params(labelsize=5)
    bottom.suptitle("Interaction graphs at one frame (leader → follower)", fontsize=8)
    return save_figure_atomic(fig, path, dpi=120)


def plot_guardian_paths(runs: list[Run], path: Path) -> Path:
    """Episode 0 of guardians-gamma0.9: the paths of the guardians (colour) and of the
    intruder (black) under the headline baselines and each learned guardian policy."""
    task = get_task(SWEEP_TASK)
    specs = {spec: spec for spec in HEADLINE_BASELINES}
    specs.update({run.label: str(run.model) for run in runs
                  if run.task_name == task.name and run.team == "guardians"})
    fig = new_figure(figsize=(4.6 * len(specs), 5.0), layout="constrained")
    axes = fig.subplots(1, len(specs), squeeze=False)[0]
    for ax, (name, spec) in zip(axes, specs.items(), strict=True):
        paths = guardian_paths(task, spec)
        for i in range(paths["guardians"].shape[1]):
            ax.plot(*paths["guardians"][:, i].T, lw=0.8)
        for j in range(paths["intruders"].shape[1]):
            ax.plot(*paths["intruders"][:, j].T, color="black", lw=1.5)
        ax.plot(0, 0, "s", color="gray", ms=4)
        ax.set_xlim(-3, 3)
        ax.set_ylim(-3, 3)
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    fig.supxlabel(f"{task.id}, episode 0 (seed {task.seed}); guardians in colour, the intruder "
                  "in black", fontsize=9)
    return save_figure_atomic(fig, path, dpi=110)


def plot_game(matrix: dict[str, Any], path: Path) -> Path:
    """Heat map of the game's mean J_G (rows: guardians, columns: intruders)."""
    g_names, i_names, cells = matrix["guardians"], matrix["intruders"], matrix["cells"]
    mean = np.array([[cells[g][i]["score"]["estimate"] for i in i_names] for g in g_names])
    fig = new_figure(figsize=(2.2 * len(i_names) + 3.5, 0.7 * len(g_names) + 2.2),
                     layout="constrained")
    ax = fig.subplots()
    image = ax.imshow(mean, cmap="RdYlGn", aspect="auto")
    for r in range(len(g_names)):
        for c in range(len(i_names)):
            ax.text(c, r, f"{mean[r, c]:.2f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(i_names)), i_names, fontsize=7, rotation=15)
    ax.set_yticks(range(len(g_names)), g_names, fontsize=7)
    ax.set_xlabel("intruder policy")
    ax.set_ylabel("guardian policy")
    fig.colorbar(image, ax=ax, label="mean J_G")
    return save_figure_atomic(fig, path, dpi=120)


# ----------------------------------------------------------------------------------- summary
def summary_lines(sections: dict[str, Any], ceilings: dict[str, Any] | None = None
                  ) -> list[str]:
    """The text summary: per task side the best bio-inspired strategy, the planner, the
    ceiling and the best learned policy; and the headline."""
    lines = []
    for key, rows in sections.items():
        if key.endswith("/game"):
            continue
        scripted, learned = best(rows, "scripted"), best(rows, "learned")
        if scripted is None:
            continue
        text = (f"- **{key}** ({scripted['metric']}): best bio-inspired {scripted['policy']} "
                f"{format_interval(scripted['score'])}")
        planner = best(rows, "planner")
        if planner is not None:
            text += f"; planner {format_interval(planner['score'])}"
        task_id = key.split("/")[0]
        ceiling = ceiling_of(task_of(task_id), ceilings or {}) if task_of(task_id) else None
        if ceiling is not None:
            text += f"; ceiling {format_interval(ceiling)}"
        if learned is not None:
            verdict = _compare(learned, scripted)
            text += f"; best learned {learned['policy']} {format_interval(learned['score'])} "
            norm = normalised_score(learned, scripted, ceiling)
            text += f"({verdict}{'' if norm is None else f', normalised {norm:.2f}'})"
        else:
            text += "; no trained model found"
        lines.append(text)
    head = []
    for task_id in HEADLINE_TASKS:
        rows = _guardian_section(sections, task_id)
        named = {r["policy"]: r for r in rows}
        parts = [f"{name} {format_interval(named[name]['score'])}" for name in HEADLINE_BASELINES
                 if name in named]
        learned = [r for r in rows if r["kind"] == "learned"]
        parts += [f"{r['policy']} {format_interval(r['score'])}" for r in learned]
        if parts:
            head.append(f"- Γ = {get_task(task_id).config.gamma:.1f} ({task_id}): "
                        + "; ".join(parts) + ("" if learned else "; no learned guardians yet"))
    if head:
        lines = ["Headline — P_cap of the guardian policies:", *head, "", *lines]
    return lines


def task_of(task_id: str) -> Task | None:
    """The suite's task (current or superseded) of an id, None if it has none."""
    try:
        return SUPERSEDED.get(task_id) or get_task(task_id)
    except ValueError:
        return None


def _guardian_section(sections: dict[str, Any], name: str) -> list[dict[str, Any]]:
    """The guardians' rows of task ``name`` in ``sections``: its current version's, else (a
    report written for a version since superseded) those of the newest version there."""
    current = sections.get(f"{get_task(name).id}/guardians")
    if current is not None:
        return current
    versions = {int(key.split("/")[0].rsplit("-v", 1)[1]): rows for key, rows in sections.items()
                if key.endswith("/guardians") and key.split("/")[0].rsplit("-v", 1)[0] == name}
    return versions[max(versions)] if versions else []


def _compare(a: dict[str, Any], b: dict[str, Any]) -> str:
    """Whether a's interval lies above, below or overlaps b's, in the metric's direction."""
    (alo, ahi), (blo, bhi) = a["score"]["ci"], b["score"]["ci"]
    if alo > bhi:
        better = a["higher_is_better"]
    elif ahi < blo:
        better = not a["higher_is_better"]
    else:
        return "intervals overlap"
    return "better than the best scripted" if better else "worse than the best scripted"


def tasks_page(tasks: list[Task], sections: dict[str, Any], evaluator: Evaluator,
               ceilings: dict[str, Any] | None = None) -> str:
    """The task suite's reference page: each task's id, configuration, protocol, metric, best
    bio-inspired baseline, planner and best learned policy (computed by this report, with
    their 95 % intervals) and its ceilings (``mozzie-ceiling``)."""
    lines = ["# The mozzie task suite", "",
             "Generated by `mozzie-report`; the scores are this report's, on the "
             "protocol below (episode t is the environment seeded `seed + t`).", ""]
    for task in tasks:
        lines += [f"## {task.id}", "", task.description, "",
                  f"- family: {task.family}; protocol: {task.episodes} episodes from seed "
                  f"{task.seed} (quick: {task.quick_episodes}); this report played "
                  f"{evaluator.episodes_for(task)}"]
        for side in task.sides:
            arrow = "higher" if side.higher_is_better else "lower"
            rows = sections.get(f"{task.id}/{side.team}")
            top = best(rows, "scripted") if rows else None
            score = (f"; best bio-inspired baseline: {top['policy']} "
                     f"{format_interval(top['score'])}" if top else "")
            for kind in ("planner", "learned"):
                other = best(rows, kind) if rows else None
                if other is not None:
                    norm = normalised_score(other, top, ceiling_of(task, ceilings or {}))
                    score += (f"; {kind}: {other['policy']} {format_interval(other['score'])}"
                              + ("" if norm is None else f" (normalised {norm:.2f})"))
            vs = f" against {side.opponent}" if side.opponent else ""
            lines.append(f"- learner `{side.team}`: metric `{side.metric}` ({arrow} is "
                         f"better){vs}; baselines {', '.join(side.baselines)}{score}")
        lines += ["", *ceiling_lines(task, ceilings or {})]
        config = json.dumps(task.to_dict()["config"], default=str, indent=1, sort_keys=True)
        lines += ["", "<details><summary>configuration</summary>", "", "```json", config,
                  "```", "", "</details>", ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ main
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


#: The console script that trained a run, by the name of the program in its recorded argv.
TRAINERS = {"sb3.py": "mozzie-train", "mozzie-train": "mozzie-train",
            "game.py": "mozzie-game", "mozzie-game": "mozzie-game",
            "rllib.py": "mozzie-train-rllib", "mozzie-train-rllib": "mozzie-train-rllib"}


def reproduce_command(run: Run) -> str:
    """A shell command that trains ``run`` again.

    A run trained by ``mozzie-train`` or ``mozzie-game`` (however invoked: console script or
    ``python -m``) gets that script with its recorded arguments. A run trained from Python (as the
    quick report's) gets the equivalent ``mozzie-train`` command: its task, algorithm, team, seed
    and budget, and its own ``hyperparams.yml``. A phase of a game trained from Python has none.
    """
    meta = read_json(run.folder / "run.json")
    argv = [str(a) for a in meta.get("argv") or []]
    script = TRAINERS.get(Path(argv[0]).name) if argv else None
    if script is not None:
        return shlex.join([script, *argv[1:]])
    hyperparams = run.folder / "hyperparams.yml"
    if (run.folder.parent / "game.json").is_file() or not hyperparams.is_file():
        return f"# {run.folder}: trained from Python (see its run.json)"
    return shlex.join(["mozzie-train", "--task", run.task, "--algo", run.algo, "--team", run.team,
                       "--seed", str(run.seed), "--timesteps", str(meta["timesteps"]),
                       "--hyperparams", str(hyperparams)])


def reproduce_commands(runs: list[Run], argv: Sequence[str]) -> list[str]:
    """The training command of every run (:func:`reproduce_command`), then this report's."""
    commands = [reproduce_command(run) for run in runs]
    commands.append(shlex.join(["mozzie-report", *argv]))
    return list(dict.fromkeys(commands))  # the phases of one game share its command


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
