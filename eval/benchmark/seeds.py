"""Learned results over training seeds: every seed, the interquartile mean with a stratified
bootstrap interval over seeds, the probability of improvement over the best bio-inspired
strategy and the normalised score, as the field reports them (Agarwal et al. 2021, the
``rliable`` package).

A *recipe* is a set of runs of one task and team that differ only in their training seed: run
folders named ``<recipe>_seed<S>`` (``mozzie-train``'s default ``<algo>_<team>_seed<S>``, or
any ``--run-dir`` ending so). Each seed's score is its test-episode estimate (the report's
evaluation of its model); the interval over seeds says how much the recipe, not one run, can be
trusted. With one task, rliable's stratified bootstrap resamples the seeds.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

#: Bootstrap resamples of the interval over seeds (rliable's default is 50,000).
BOOTSTRAP_REPS = 20_000
_SEED_SUFFIX = re.compile(r"_seed\d+$")


def recipe_name(folder: str | Path) -> str:
    """The recipe of a run folder: its name without the ``_seed<S>`` suffix."""
    return _SEED_SUFFIX.sub("", Path(folder).name)


def _run_meta(folder: str | Path) -> dict[str, Any] | None:
    """A run folder's ``run.json`` (None where it is missing or unreadable)."""
    try:
        return json.loads((Path(folder) / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _residual_base(meta: dict[str, Any]) -> str | None:
    residual = meta.get("residual")
    return str(residual["base"]) if isinstance(residual, dict) and "base" in residual else None


def residual_base_of(folder: str | Path) -> str | None:
    """The scripted base of a run trained as a residual (its ``run.json``), else None."""
    meta = _run_meta(folder)
    return None if meta is None else _residual_base(meta)


def warm_start_of(folder: str | Path) -> str:
    """How the run began: ``residual on <base>`` (a correction learned on a scripted base),
    ``DAgger from <teacher>`` (its ``run.json``'s warm start), else ``from scratch``."""
    meta = _run_meta(folder)
    if meta is None:
        return "unknown (no run.json)"
    base = _residual_base(meta)
    if base is not None:
        return f"residual on {base}"
    warm = meta.get("warm_start") or (meta.get("hyperparams") or {}).get("warm_start")
    if not warm:
        return "from scratch"
    teacher = warm.get("teacher")
    return f"DAgger from {teacher}" if isinstance(teacher, str) else f"DAgger from {teacher!r}"


def iqm_interval(scores: np.ndarray, seed: int = 0) -> tuple[float, list[float]]:
    """The interquartile mean of per-seed ``scores`` and its 95 % stratified bootstrap
    interval over seeds (rliable)."""
    from rliable import library, metrics

    matrix = np.asarray(scores, float).reshape(-1, 1)  # (seeds, 1 task)
    # rliable 1.2 draws its resamples from NumPy's global generator (whatever random_state
    # says): seed it for a reproducible interval, and give it back as it was.
    saved = np.random.get_state()  # noqa: NPY002 (rliable uses the legacy global state)
    np.random.seed(seed)  # noqa: NPY002
    try:
        estimate, interval = library.get_interval_estimates(
            {"x": matrix}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=BOOTSTRAP_REPS)
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    return float(estimate["x"][0]), [float(interval["x"][0, 0]), float(interval["x"][1, 0])]


def probability_of_improvement(scores: np.ndarray, reference: float,
                               higher_is_better: bool) -> float:
    """P(a seed's score beats ``reference``) (ties count ½), rliable's probability of
    improvement against a scripted strategy's single, deterministic score."""
    from rliable import metrics

    sign = 1.0 if higher_is_better else -1.0
    x = sign * np.asarray(scores, float).reshape(-1, 1)
    y = np.array([[sign * reference]])
    return float(metrics.probability_of_improvement(x, y))


def recipe_rows(rows: list[dict[str, Any]], scripted: dict[str, Any] | None,
                ceiling: dict[str, Any] | None) -> list[dict[str, Any]]:
    """One summary per recipe among the learned ``rows`` (the report's rows of a side):
    its seeds' scores and intervals, IQM [95 %], the probability of improvement over the best
    bio-inspired row (``scripted``), how many seeds' lower bounds clear that row's estimate,
    the IQM normalised against ``ceiling`` and the warm start."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        if row["kind"] == "learned" and row.get("run"):
            groups.setdefault(recipe_name(row["run"]), []).append(row)
    out = []
    for name, members in sorted(groups.items()):
        higher = members[0]["higher_is_better"]
        scores = np.array([m["score"]["estimate"] for m in members])
        iqm, interval = iqm_interval(scores)
        summary: dict[str, Any] = {
            "recipe": name, "seeds": len(members), "higher_is_better": higher,
            "scores": [m["score"] for m in members], "policies": [m["policy"] for m in members],
            "iqm": iqm, "iqm_ci": interval,
            "warm_start": sorted({warm_start_of(m["run"]) for m in members})}
        bases = {residual_base_of(m["run"]) for m in members} - {None}
        base_rows = [r for r in rows if r["kind"] != "learned" and r["policy"] in bases]
        if base_rows:  # a residual recipe: what its base alone scores on the same episodes
            summary["base"] = {"policy": base_rows[0]["policy"],
                               "score": base_rows[0]["score"],
                               "gain": iqm - base_rows[0]["score"]["estimate"]}
        if scripted is not None:
            best = scripted["score"]["estimate"]
            summary["poi"] = probability_of_improvement(scores, best, higher)
            summary["clear"] = sum(
                (m["score"]["ci"][0] > best) if higher else (m["score"]["ci"][1] < best)
                for m in members)
            if ceiling is not None and abs(ceiling["estimate"] - best) > 1e-12:
                summary["normalised_iqm"] = (iqm - best) / (ceiling["estimate"] - best)
        out.append(summary)
    return out


def recipe_table(summaries: list[dict[str, Any]], scripted: dict[str, Any] | None) -> list[str]:
    """Markdown table of :func:`recipe_rows` (empty when no recipe has runs)."""
    if not summaries:
        return []
    versus = scripted["policy"] if scripted else "—"
    lines = [f"Learned recipes over training seeds (IQM and its 95 % stratified bootstrap "
             f"interval over seeds, rliable; P(improvement) and 'clear' against the best "
             f"bio-inspired {versus}):", "",
             "| recipe | warm start | seeds | per seed [95 %] | IQM [95 % over seeds] | "
             "P(improvement) | seeds whose lower bound clears it | normalised IQM |",
             "|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        per_seed = "; ".join(f"{e['estimate']:.3f} [{e['ci'][0]:.3f}, {e['ci'][1]:.3f}]"
                             for e in s["scores"])
        poi = f"{s['poi']:.2f}" if "poi" in s else "—"
        clear = f"{s['clear']} of {s['seeds']}" if "clear" in s else "—"
        norm = f"{s['normalised_iqm']:.2f}" if "normalised_iqm" in s else "—"
        warm = ", ".join(s["warm_start"])
        if "base" in s:
            base = s["base"]["score"]
            warm += (f" (base alone {base['estimate']:.3f} [{base['ci'][0]:.3f}, "
                     f"{base['ci'][1]:.3f}]; IQM − base {s['base']['gain']:+.3f})")
        lines.append(f"| {s['recipe']} | {warm} | {s['seeds']} | "
                     f"{per_seed} | {s['iqm']:.3f} [{s['iqm_ci'][0]:.3f}, {s['iqm_ci'][1]:.3f}] "
                     f"| {poi} | {clear} | {norm} |")
    return lines
