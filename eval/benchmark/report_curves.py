"""The report's learning curves: each run's validation score against timesteps, read against
horizontal reference lines (the best bio-inspired strategy, the planner, the ceiling)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import TASKS, get_task, tuned_entries
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.report_tables import CEILING_BOUND, best, ceiling_of, task_of
from mozzie_eval.common.io import new_figure, save_figure_atomic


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
    (:func:`~mozzie_eval.benchmark.report_tables.ceiling_of`); without a report section, the
    best tuned scripted baseline's validation score (:func:`tuned_best`)."""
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
