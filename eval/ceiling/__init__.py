"""Every task's ceiling: what the best possible policy could do with what it knows.

``mozzie-ceiling --task T`` (:mod:`mozzie_eval.ceiling.cli`); the guardian bounds in
:mod:`mozzie_eval.ceiling.guardians`, the pursuit bounds in :mod:`mozzie_eval.ceiling.pursuit`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mozzie_envs.tasks import Task


def planner_specs(task: Task, team: str) -> list[str]:
    """The side's model-based reference policies (not bio-inspired): the guardians' Planner on
    the task's tuned formation (in the game with its options for several intruders), the
    pursuer's Replanner; none for the other sides."""
    if task.family in ("guardians", "game") and team == "guardians":
        from mozzie_eval.ceiling.guardians import planner_spec

        return [planner_spec(task)]
    if task.family == "pursuit" and team == "pursuer":
        return ["Replanner"]
    return []


def planner_teacher(task: Task, team: str) -> str:
    """The side's planner as a teacher: the Planner replanning at every step (a feedback law,
    so that it labels the states a student reaches, not only its own), the Replanner as it is.
    ValueError where the side has no planner."""
    specs = planner_specs(task, team)
    if not specs:
        raise ValueError(f"warm_start.teacher='planner': {task.id} has no planner for team "
                         f"{team!r} (the guardians and the pursuer have one)")
    spec = specs[0]
    if spec.startswith("Planner"):
        spec += ("," if ":" in spec else ":") + f"replan_interval={task.config.dt:g}"
    return spec
