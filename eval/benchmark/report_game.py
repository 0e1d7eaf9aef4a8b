"""The report's game (guardians vs intruders): the J_G matrix of every guardian policy against
every intruder policy, its Markdown table and its heat map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import Task
from mozzie_eval.benchmark.evaluate import format_interval
from mozzie_eval.benchmark.report_cache import Evaluator
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.report_tables import reference_specs
from mozzie_eval.common.io import new_figure, save_figure_atomic


def game_matrix(task: Task, runs: list[Run], evaluator: Evaluator) -> dict[str, Any]:
    """J_G of every guardian policy (scripted, the planner, the residual runs' bases, learned)
    against every intruder policy."""
    def policies(team: str) -> dict[str, Any]:
        side = task.side(team)
        references = reference_specs(task, team, runs)
        scripted = {spec: spec for spec in [*side.baselines, *references]}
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
