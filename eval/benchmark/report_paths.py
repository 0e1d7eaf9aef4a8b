"""The report's trajectory figures: episode 0 of pursuit-intercept and of guardians-gamma0.9
under every compared policy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import Task, get_task
from mozzie_eval.benchmark.policies import task_policy
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.report_sweeps import SWEEP_TASK
from mozzie_eval.benchmark.report_tables import HEADLINE_BASELINES
from mozzie_eval.common.io import new_figure, save_figure_atomic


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
