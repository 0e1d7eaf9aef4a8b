"""The report's tables of each task side: its rows (scripted, planner, learned), their scores
against the best bio-inspired strategy and the ceiling, and the Markdown written from them (the
side tables, the summary with its headline, the task suite's page)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mozzie_envs.tasks import SUPERSEDED, Task, get_task
from mozzie_eval.benchmark.evaluate import format_interval
from mozzie_eval.benchmark.report_cache import Evaluator
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.seeds import residual_base_of
from mozzie_eval.ceiling import planner_specs
from mozzie_eval.common.io import read_json

#: The headline: learned guardians against these two at Γ = 0.9 and 0.5.
HEADLINE_TASKS = ("guardians-gamma0.9", "guardians-gamma0.5")
HEADLINE_BASELINES = ("VelocityAlignment", "RandomSwarming:k_r=0.2")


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


def reference_specs(task: Task, team: str, runs: list[Run]) -> list[str]:
    """The side's planner, then each of its residual runs' bases (e.g. the planner replanning
    at every step), once each: evaluated on the same episodes, so that what a learned
    correction adds can be read off."""
    specs = planner_specs(task, team)
    bases = (residual_base_of(run.folder) for run in runs
             if run.task_name == task.name and run.team == team)
    return specs + [b for b in dict.fromkeys(bases) if b is not None and b not in specs]


def side_rows(task: Task, team: str, runs: list[Run], evaluator: Evaluator
              ) -> list[dict[str, Any]]:
    """Evaluations of the side's scripted baselines, its planner, then its trained models."""
    side = task.side(team)
    rows = [{**evaluator(task, spec, team), "kind": "scripted"} for spec in side.baselines]
    rows += [{**evaluator(task, spec, team), "kind": "planner"}
             for spec in reference_specs(task, team, runs)]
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
        # Fenced as text: an infinite τ is written Infinity, which JSON lexers refuse.
        lines += ["", "<details><summary>configuration</summary>", "", "```text", config,
                  "```", "", "</details>", ""]
    return "\n".join(lines)
