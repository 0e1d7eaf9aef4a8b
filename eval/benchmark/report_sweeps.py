"""The report's P_cap sweeps: against K_r of random swarming and against Γ for the headline
baselines and the learned guardians of the Γ = 0.9 tasks (each in its own track), and their
plot."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.tasks import SUPERSEDED, Task, get_task
from mozzie_eval.benchmark.report_cache import Evaluator
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.report_tables import HEADLINE_BASELINES
from mozzie_eval.benchmark.seeds import recipe_name
from mozzie_eval.common.io import new_figure, save_figure_atomic

#: P_cap sweeps: K_r of random swarming at the Γ of guardians-gamma0.9, and Γ for every policy.
SWEEP_KR = (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
SWEEP_GAMMA = (0.5, 0.7, 0.9, 1.1)
QUICK_SWEEP_KR = (0.0, 0.2, 0.5, 0.9)
QUICK_SWEEP_GAMMA = (0.5, 0.9)
SWEEP_TASK = "guardians-gamma0.9"
#: The Γ = 0.9 tasks (one per track) whose learned swarms are swept over Γ (:func:`sweeps`) and
#: measured (:func:`~mozzie_eval.benchmark.report_swarms.swarm_behaviour`); a learned run of
#: another task is evaluated on its own.
GAMMA_0_9_TASKS = ("guardians-gamma0.9", "guardians-strategy-gamma0.9")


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
                     for run in first_seed_of_each_recipe(runs) if run.team == "guardians"
                     and run.task_name in GAMMA_0_9_TASKS})
    return policies


def first_seed_of_each_recipe(runs: list[Run]) -> list[Run]:
    """One run per task and recipe, its lowest seed: the sweeps over Γ show a recipe, not each
    of its seeds (a seed chosen by its score would flatter it); the tables report every seed."""
    first: dict[tuple[str, str], Run] = {}
    for run in sorted(runs, key=lambda r: r.seed):
        first.setdefault((run.task, recipe_name(run.folder)), run)
    kept = {id(run) for run in first.values()}
    return [run for run in runs if id(run) in kept]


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
