"""The fidelity report: every quantitative claim of Chapters 4–6, re-measured with the project.

Usage::

    mozzie-fidelity [--out results] [--quick] [--only CLAIM ...] [--trials N] [--workers N]
        [--seed 0] [--list]
    python -m mozzie_eval.figures.fidelity ...

Each claim of :data:`CLAIMS` pairs the dissertation's statement (with its section, figure or
equation) with a measurement made by the project's own tools — the closed forms of
:mod:`mozzie_envs.analysis`, :func:`mozzie_eval.common.sweep.capture_probability` on the
configurations of :mod:`mozzie_eval.figures.guardians_sweep` and
:mod:`mozzie_eval.figures.capture_regions`, the
rollouts of :mod:`mozzie_eval.figures.pursuit_table`, the speed runs of
:mod:`mozzie_eval.figures.swarm_speed` and
the cells of :mod:`mozzie_eval.figures.payoff_matrix` — and judges it "held" or "not held", with the
reason where not. Every environment is the environment's default configuration apart from what
the claim sets (Γ, α, N_P, the strategy), so the report follows the project's protocol; the one
thing a claim sets beyond those is the steady state of Figs. 5.9 and 5.11 (docs/model.md): their
cells use the warm-up :data:`~mozzie_eval.figures.fidelity_guardians.STEADY_WARMUP` instead of
the environment's 10 s. Where the text's sentence and its own table or figure disagree, the
claim follows what the table prints and says so (Table 4.2).

The rows are those of :mod:`~mozzie_eval.figures.fidelity_pursuit` (Chapter 4),
:mod:`~mozzie_eval.figures.fidelity_guardians` (Chapters 5–6) and
:mod:`~mozzie_eval.figures.fidelity_checks`; their budgets, statistics and cached simulations are
:mod:`~mozzie_eval.figures.fidelity_core`'s. This module assembles, renders and writes the report.

Resumable: every simulation (a P_cap cell, a pursuit rollout, a speed run, a game cell) and every
claim's measurement is cached in ``<out>/fidelity/cache.json`` under a key of everything it
depends on (configuration, policy, trials, seed, budget and a hash of the source of the modules
involved), rewritten atomically after each entry; a rerun reuses what did not change and an
interrupted one continues where it stopped. The verdicts are recomputed from the measurements at
every run. Writes ``fidelity.json`` and ``fidelity.md`` atomically under ``<out>/fidelity/``.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mozzie_envs
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.benchmark.report_cache import Cache
from mozzie_eval.common.io import remove_stale_temps, write_json_atomic, write_text_atomic
from mozzie_eval.figures import fidelity_checks, fidelity_guardians, fidelity_pursuit
from mozzie_eval.figures.fidelity_core import (
    BUDGETS,
    GUARDIANS_CODE,
    Budget,
    Claim,
    Context,
    _key,
    code_version,
)

CLAIMS: tuple[Claim, ...] = (*fidelity_pursuit.CLAIMS, *fidelity_guardians.CLAIMS,
                             *fidelity_checks.claims(GUARDIANS_CODE))
CLAIM_IDS = tuple(c.id for c in CLAIMS)
#: The modules this report's rows and machinery are written in (once one module, ``fidelity``).
REPORT_CODE = ("mozzie_eval.figures.fidelity", "mozzie_eval.figures.fidelity_core",
               "mozzie_eval.figures.fidelity_pursuit", "mozzie_eval.figures.fidelity_guardians")


# ------------------------------------------------------------------------------------- rows
def claim_key(claim: Claim, ctx: Context) -> str:
    """The cache key of a claim's measurement: its code, the budget, the seed, the defaults.

    The report's source (:data:`REPORT_CODE`) is part of it: a measurement also depends on the
    helpers and constants it names (``STEADY_WARMUP``, the cells); the simulations keep their own
    keys, so after an edit there a claim is reassembled from the cached simulations."""
    return _key("claim", claim.id, inspect.getsource(claim.measure),
                dataclasses.asdict(ctx.budget), ctx.seed, GuardiansConfig().to_dict(),
                code_version(claim.code), code_version(REPORT_CODE))


def evaluate_claim(claim: Claim, ctx: Context) -> dict[str, Any]:
    """The claim's row: id, source, statement, measured value, interval, held, reason."""
    start = time.perf_counter()
    data = ctx.cache.get_or_run(claim_key(claim, ctx), lambda: claim.measure(ctx))
    return {"id": claim.id, "source": claim.source, "statement": claim.statement,
            **claim.judge(data), "seconds": round(time.perf_counter() - start, 2), "data": data}


def _md_cell(text: Any) -> str:
    return "—" if text in (None, "") else str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a Markdown table (claim, source, statement, project, interval, verdict)."""
    lines = ["| claim | source | dissertation | project | 95 % interval | verdict |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        word = "held" if r["held"] else f"**not held**: {r['reason']}"
        lines.append("| " + " | ".join(_md_cell(x) for x in (
            r["id"], r["source"], r["statement"], r["measured"], r["interval"], word)) + " |")
    return "\n".join(lines)


def markdown_report(report: dict[str, Any]) -> str:
    """``fidelity.md``: the budget, the table, the held count."""
    b = report["budget"]
    held = sum(r["held"] for r in report["rows"])
    return (f"# Fidelity to the dissertation (Chapters 4–6)\n\n"
            f"Budget `{b['name']}`: {b['trials']} trials per P_cap cell "
            f"({b['map_trials']} per capture-map point), Chapter 4 at dt = {b['pursuit_dt']:g} s "
            f"({b['pursuit_seeds']} noisy seeds), {b['game_episodes']} episodes per game cell; "
            f"seed {report['seed']}; mozzie {report['version']}.\n\n"
            f"{held} of {len(report['rows'])} claims held.\n\n"
            + markdown_table(report["rows"]) + "\n")


# ------------------------------------------------------------------------------------- main
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Command-line options (see the module docstring)."""
    p = argparse.ArgumentParser(prog="mozzie-fidelity", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("results"))
    p.add_argument("--quick", action="store_true", help="small trials: a fast check only")
    p.add_argument("--only", nargs="+", metavar="CLAIM", choices=CLAIM_IDS, default=None)
    p.add_argument("--trials", type=int, default=None,
                   help="trials per P_cap cell, map point and game cell (overrides the budget)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--list", action="store_true", help="print the claim ids and exit")
    args = p.parse_args(argv)
    if args.trials is not None and args.trials < 1:
        p.error("--trials must be >= 1")
    return args


def budget_of(args: argparse.Namespace) -> Budget:
    """The budget chosen by ``--quick`` and ``--trials``."""
    budget = BUDGETS["quick" if args.quick else "default"]
    if args.trials is not None:
        budget = dataclasses.replace(budget, trials=args.trials, map_trials=args.trials,
                                     game_episodes=args.trials)
    return budget


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Measure the claims (cached), print and write the table; returns the report."""
    args = parse_args(argv)
    if args.list:
        for c in CLAIMS:
            print(f"{c.id:22s} {c.source}")
        return {"claims": list(CLAIM_IDS)}
    out = args.out / "fidelity"
    remove_stale_temps(out)
    ctx = Context(budget_of(args), args.seed, args.workers, Cache(out / "cache.json"))
    rows = []
    for claim in CLAIMS:
        if args.only and claim.id not in args.only:
            continue
        row = evaluate_claim(claim, ctx)
        rows.append(row)
        print(f"{row['id']:22s} {'held' if row['held'] else 'NOT HELD':8s} "
              f"{row['measured']}  ({row['seconds']:.1f} s)"
              + ("" if row["held"] else f"\n{'':31s}{row['reason']}"), flush=True)
    report = {"script": "mozzie_eval.figures.fidelity", "version": mozzie_envs.__version__,
              "budget": dataclasses.asdict(ctx.budget), "seed": args.seed, "rows": rows,
              "cache": {"computed": ctx.cache.computed, "reused": ctx.cache.reused}}
    paths = [write_json_atomic(out / "fidelity.json", report),
             write_text_atomic(out / "fidelity.md", markdown_report(report))]
    print(f"{sum(r['held'] for r in rows)}/{len(rows)} held; wrote "
          + ", ".join(str(p) for p in paths), file=sys.stderr)
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
