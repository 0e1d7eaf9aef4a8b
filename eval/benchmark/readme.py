"""The README's generated sections, written from the published reports (no hand-copied figures).

Usage::

    python -m mozzie_eval.benchmark.readme            # rewrite README.md's generated sections
    python -m mozzie_eval.benchmark.readme --check    # exit 2 if they differ from the reports

README.md marks each generated section with ``<!-- NAME:begin -->`` … ``<!-- NAME:end -->``:

- ``quick-report``: what ``mozzie-report --quick --out docs/benchmark/quick`` measured — its
  time, the quick run's seeds and how many learned — read from
  ``docs/benchmark/quick/report.json``;
- ``results``: the summary of the full benchmark (``docs/benchmark/report.json``), the lines
  ``mozzie-report`` prints.

``tests/test_readme.py`` checks that the README's sections equal what this module renders from
the committed reports, so a figure in them cannot go stale: regenerate a report, then run this.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mozzie_eval.benchmark.evaluate import format_interval
from mozzie_eval.benchmark.report_quick import quick_training_lines
from mozzie_eval.benchmark.report_tables import best, ceiling_of, task_of
from mozzie_eval.common.io import read_json, write_text_atomic

#: The published reports, relative to the repository's root.
BENCHMARK = Path("docs/benchmark")
QUICK = BENCHMARK / "quick"


def quick_section(report: dict[str, Any], folder: Path) -> list[str]:
    """What the committed quick report measured: time, machine, the quick run's seeds."""
    machine = report.get("machine") or {}
    load = machine.get("load_average")
    load = f", load average {load:.2f} at its start" if load is not None else ""
    lines = [f"What it wrote on a machine of {machine.get('cpus', '?')} cores{load} is "
             f"[`{folder.as_posix()}/report.md`]({folder.as_posix()}/report.md) (`mozzie-report "
             f"--quick --out {folder.as_posix()}`, {report['seconds']:.0f} s in all)."]
    quick = report.get("quick_training")
    if quick:
        lines += ["", *quick_training_lines(quick)]
        rows = report["sections"].get(f"{quick['task']}/{quick['team']}", [])
        top = best(rows, "scripted")
        if top is not None:
            lines += ["", f"The best scripted law there: {top['policy']}, {top['metric']} "
                      f"{format_interval(top['score'])} on the same {top['episodes']} episodes "
                      "(a tenth of the protocol's, so the intervals are wide)."]
    return lines


def short_policy(policy: str) -> str:
    """A spec without its parameters: ``Orbiting:r_min=…`` → ``Orbiting (tuned)``."""
    name, params = policy.partition(":")[::2]
    return f"{name} (tuned)" if params and not name.endswith("Planner") else name


def best_recipe(summaries: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The recipe to show: the most training seeds (up to 3), then the best IQM."""
    if not summaries:
        return None
    return max(summaries, key=lambda s: (min(s["seeds"], 3),
                                         s["iqm"] if s["higher_is_better"] else -s["iqm"]))


def is_residual(recipe: dict[str, Any]) -> bool:
    """Whether a recipe learned a correction on a scripted base (``residual on …``)."""
    return any(w.startswith("residual on ") for w in recipe["warm_start"])


def recipe_cell(recipe: dict[str, Any] | None) -> str:
    """A recipe's README cell: IQM [95 % over seeds] (or one seed's interval), how many seeds'
    lower bounds clear the best bio-inspired estimate, and how it began (a residual: what its
    base alone scores and the IQM minus that)."""
    if recipe is None:
        return "—"
    if recipe["seeds"] > 1:
        low, high = recipe["iqm_ci"]
        text = (f"{recipe['recipe']}: {recipe['iqm']:.3f} [{low:.3f}, {high:.3f}], "
                f"{recipe['seeds']} seeds")
    else:  # one seed: its own interval over test episodes, not one over seeds
        text = f"{recipe['recipe']}: {format_interval(recipe['scores'][0])}, 1 seed"
    trained_on = re.search(r"trained on ([\w.-]+)", recipe["policies"][0])
    if trained_on:
        text += f" (trained on {trained_on.group(1)})"
    if "clear" in recipe:
        text += f"; {recipe['clear']} of {recipe['seeds']} above"
    if "base" in recipe:
        text += (f"; base alone {recipe['base']['score']['estimate']:.3f}, "
                 f"IQM − base {recipe['base']['gain']:+.3f}")
    else:
        text += "; " + "; ".join(short_policy(w) for w in recipe["warm_start"])
    return text


def results_table(report: dict[str, Any]) -> list[str]:
    """Per task side: the best bio-inspired strategy, the planner and the ceiling on the test
    episodes, then two learned recipes over their training seeds (IQM with its 95 % stratified
    bootstrap interval over seeds, how many seeds' lower bounds clear the best bio-inspired
    estimate): the best whole policy (with its warm start) and the best residual on a scripted
    base (with what the base alone scores)."""
    ceilings = report.get("ceilings", {})
    lines = ["| task (metric) | best bio-inspired | planner | ceiling | learned policy: IQM "
             "[95 % over seeds]; seeds above the best bio-inspired; warm start | residual on "
             "the planner: IQM [95 % over seeds]; seeds above; base alone |",
             "|---|---|---|---|---|---|"]
    for key, rows in report["sections"].items():
        scripted = best(rows, "scripted") if not key.endswith("/game") else None
        if scripted is None:
            continue
        planner = best(rows, "planner")
        task = task_of(key.split("/")[0])
        ceiling = ceiling_of(task, ceilings) if task is not None else None
        recipes = report.get("recipes", {}).get(key, [])
        whole = best_recipe([r for r in recipes if not is_residual(r)])
        residual = best_recipe([r for r in recipes if is_residual(r)])
        lines.append(
            f"| {key} ({scripted['metric']}) | {short_policy(scripted['policy'])} "
            f"{format_interval(scripted['score'])} | "
            f"{format_interval(planner['score']) if planner else '—'} | "
            f"{format_interval(ceiling) if ceiling else '—'} | {recipe_cell(whole)} | "
            f"{recipe_cell(residual)} |")
    return lines


def _game_kind(name: str) -> str:
    """A game matrix entry's kind: a trained model's label names its run in parentheses, the
    planner's spec starts with ``Planner``; every other entry is a scripted spec."""
    if "(" in name:
        return "learned"
    return "planner" if name.startswith("Planner") else "scripted"


def _game_name(spec: str) -> str:
    """A short spec as it is, a tuned one by its strategy (:func:`short_policy`), the planner
    by whether it replans."""
    if spec.startswith("Planner"):
        return "Planner, replanning" if "replan_interval" in spec else "Planner"
    return spec if len(spec) <= 24 else short_policy(spec)


def game_line(task_id: str, matrix: dict[str, Any]) -> str:
    """One game's two comparisons: the guardians' worst case over the scripted intruders (the
    best scripted swarm's, the planner's, each learned swarm's), and the intruders' worst case
    over the scripted swarms (the largest J_G they are held to)."""
    cells = matrix["cells"]
    scripted_i = [i for i in matrix["intruders"] if _game_kind(i) == "scripted"]
    scripted_g = [g for g in matrix["guardians"] if _game_kind(g) == "scripted"]

    def worst(g: str) -> dict[str, Any]:
        return min((cells[g][i]["score"] for i in scripted_i), key=lambda s: s["estimate"])

    def conceded(i: str) -> dict[str, Any]:
        return max((cells[g][i]["score"] for g in scripted_g), key=lambda s: s["estimate"])

    def listing(names: list[str], value) -> str:
        return "; ".join(f"{_game_name(n)} {format_interval(value(n))}" for n in names)

    swarm = max(scripted_g, key=lambda g: worst(g)["estimate"])
    intruder = min(scripted_i, key=lambda i: conceded(i)["estimate"])
    others_g = [g for g in matrix["guardians"] if _game_kind(g) != "scripted"]
    learned_i = [i for i in matrix["intruders"] if _game_kind(i) == "learned"]
    return (f"{task_id}, J_G (6.1), {cells[swarm][intruder]['episodes']} episodes per cell: "
            f"the guardians' worst case over the scripted intruders, best scripted swarm "
            f"{_game_name(swarm)} {format_interval(worst(swarm))}; "
            + (listing(others_g, worst) or "no other swarm") + ". The intruders' worst case "
            "(the largest J_G a scripted swarm holds them to), best scripted intruder "
            f"{_game_name(intruder)} {format_interval(conceded(intruder))}; "
            + (listing(learned_i, conceded) or "no learned intruder") + ".")


def game_lines(report: dict[str, Any]) -> list[str]:
    """:func:`game_line` of every game in the report, each after a blank line."""
    lines = []
    for key, matrix in report["sections"].items():
        if key.endswith("/game"):
            lines += ["", game_line(key.split("/")[0], matrix)]
    return lines


def results_section(report: dict[str, Any]) -> list[str]:
    """The full benchmark's results per task side (:func:`results_table`), then each game's
    (:func:`game_lines`)."""
    return ["From [`docs/benchmark/report.md`](docs/benchmark/report.md) (the full protocol, "
            "every policy on the same test episodes; intervals are 95 %; a learned recipe's "
            "interval is over its training seeds, rliable's stratified bootstrap):", "",
            *results_table(report), *game_lines(report)]


def sections(root: Path) -> dict[str, list[str]]:
    """Every generated section's lines, from the reports under ``root``."""
    return {"quick-report": quick_section(read_json(root / QUICK / "report.json"), QUICK),
            "results": results_section(read_json(root / BENCHMARK / "report.json"))}


def render(text: str, generated: dict[str, list[str]]) -> str:
    """``text`` with each marked section replaced by its generated lines; ValueError names a
    section whose markers are missing."""
    for name, lines in generated.items():
        pattern = re.compile(rf"(<!-- {re.escape(name)}:begin -->\n).*?(<!-- "
                             rf"{re.escape(name)}:end -->)", flags=re.DOTALL)
        if not pattern.search(text):
            raise ValueError(f"README: no '<!-- {name}:begin -->' … '<!-- {name}:end -->' "
                             "markers")
        body = "\n".join(lines) + "\n"
        text = pattern.sub(lambda m, body=body: m.group(1) + body + m.group(2), text, count=1)
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point: rewrite (or with ``--check`` compare) the README's generated sections."""
    parser = argparse.ArgumentParser(prog="python -m mozzie_eval.benchmark.readme",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path("."),
                        help="the repository's root (default: .)")
    parser.add_argument("--check", action="store_true",
                        help="only compare: exit 2 if the README is stale")
    args = parser.parse_args(argv)
    readme = args.root / "README.md"
    if not readme.is_file():
        raise FileNotFoundError(f"{readme}: no README.md there (pass --root)")
    text = readme.read_text(encoding="utf-8")
    new = render(text, sections(args.root))
    if args.check:
        if new != text:
            raise ValueError(f"{readme}: its generated sections are stale: run "
                             "python -m mozzie_eval.benchmark.readme")
        return 0
    if new != text:
        write_text_atomic(readme, new)
    print(f"{readme}: generated sections {'rewritten' if new != text else 'up to date'}")
    return 0


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
