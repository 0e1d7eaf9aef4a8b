"""P_cap of random swarming (Fig. 5.9) or velocity alignment (Fig. 5.11) over K_r × Γ × N_P.

Usage::

    mozzie-guardians-sweep [--strategy random|alignment] [--kr 0 0.1 ... 0.9]
        [--gamma 0.5 0.7 0.9 1.1] [--np 6 8 10 12 14] [--alpha 0.5]
        [--layout figure|product] [--ref-gamma G] [--ref-np 10]
        [--trials 1000] [--chunk 100] [--workers N | --ray ADDRESS] [--seed 0] [--out results]
        [--quick] [--no-plot] [--initial-layout disc|ring] [--warmup S]

Each cell is a configuration ``GuardiansConfig.from_nondimensional(Γ, α, N_P)`` (α = 0.5, Γ set
through the intruder speed v_T with the guardians of Table 5.1 fixed, §5.3.3; ``alert=True``
for alignment) and a policy: ``RandomSwarming(k_r=K_r)`` with the speed-maximising W of
``mozzie_baselines.guardians.SPEED_MAXIMISING_W``, or ``VelocityAlignment(k_r=K_r)``.
:func:`mozzie_eval.common.sweep.capture_probability` estimates P_cap with its 95 % Wilson interval
(and
P_enctr, P_align) from ``--trials`` episodes.

The figures have two panels: (a) Γ varied at N_P = ``--ref-np``; (b) N_P varied at
Γ = ``--ref-gamma`` (0.9 for random swarming as in Fig. 5.9-b, 0.7 for alignment as in
Fig. 5.11-b). ``--layout figure`` (default) runs exactly those two slices, K_r × Γ × {ref N_P} ∪
K_r × {ref Γ} × N_P; ``--layout product`` runs the full product.

Resumable: ``<out>/guardians_sweep/<strategy>.json`` keeps every finished cell under a key made
of everything its result depends on (strategy, K_r, W, Γ, α, N_P, trials, seed, chunk and any
environment overrides), and is rewritten atomically after each cell; a rerun skips the cells it
already has, so an interrupted sweep continues where it stopped and sweeps with other grids
accumulate in the same file. The file counts its runs, and each cell records the run that
computed it. The figure ``fig5_9_random.png`` / ``fig5_11_alignment.png`` shows the cells of the
current grid. ``--quick`` is a smoke test: a 2 × 1 × 1 grid of 8 trials on shortened episodes.
``--initial-layout`` and ``--warmup`` change the protocol's start (the guardians at rest in the
disc or on the ring, and the time before the first intruder arrives), to compare a swarm still
forming with one in steady state; they are environment overrides, part of each cell's key.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mozzie_envs
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import (
    check_output_dir,
    read_json,
    remove_stale_temps,
    save_figure_atomic,
    write_json_atomic,
)
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.sweep import CaptureResult, capture_probability, default_workers

STRATEGIES = ("random", "alignment")
DEFAULT_KR = tuple(round(0.1 * i, 1) for i in range(10))
DEFAULT_GAMMA = {"random": (0.5, 0.7, 0.9, 1.1), "alignment": (0.5, 0.6, 0.7, 0.8, 0.9)}
DEFAULT_NP = (6, 8, 10, 12, 14)
#: Γ of panel (b): Fig. 5.9-b uses 0.9, Fig. 5.11-b uses 0.7 (its caption says so).
REF_GAMMA = {"random": 0.9, "alignment": 0.7}
FIGURE_NAME = {"random": "fig5_9_random.png", "alignment": "fig5_11_alignment.png"}
#: --quick: shortened episodes (the intruder appears sooner and the area is smaller).
QUICK_ENV = {"warmup": 3.0, "intruder_distance": 3.0, "arrival_spread": 1.0}


# ------------------------------------------------------------------------------------ cells
def make_policy(strategy: str, k_r: float):
    """The guardian policy of a cell (unbound)."""
    from mozzie_baselines.guardians import RandomSwarming, VelocityAlignment

    if strategy == "random":
        return RandomSwarming(k_r=k_r)
    if strategy == "alignment":
        return VelocityAlignment(k_r=k_r)
    raise ValueError(f"strategy={strategy!r} must be one of {STRATEGIES}")


def make_config(strategy: str, gamma: float, alpha: float, n_guardians: int,
                env: dict[str, Any]) -> GuardiansConfig:
    """The configuration of a cell: Γ, α, N_P of (5.2) (Γ through v_T) and Table 5.1 for the
    rest."""
    return GuardiansConfig.from_nondimensional(gamma, alpha, n_guardians,
                                               alert=strategy == "alignment", **env)


def grid(kr: Sequence[float], gammas: Sequence[float], nps: Sequence[int], layout: str,
         ref_gamma: float, ref_np: int) -> list[tuple[float, float, int]]:
    """The (K_r, Γ, N_P) cells, in run order, without duplicates."""
    if layout == "product":
        cells = itertools.product(gammas, nps, kr)
    else:  # the two panels of Figs. 5.9 / 5.11
        cells = itertools.chain(itertools.product(gammas, [ref_np], kr),
                                itertools.product([ref_gamma], nps, kr))
    seen: dict[tuple[float, float, int], None] = {}
    for gamma, n, k in cells:
        seen.setdefault((float(k), float(gamma), int(n)), None)
    return list(seen)


def cell_params(strategy: str, k_r: float, gamma: float, n_guardians: int, alpha: float,
                w: float, trials: int, seed: int, chunk: int,
                env: dict[str, Any]) -> dict[str, Any]:
    """Everything a cell's result depends on (W included: the table it comes from may change)."""
    return {"strategy": strategy, "k_r": k_r, "w": None if w is None else round(float(w), 6),
            "gamma": gamma,
            "alpha": alpha, "n_guardians": n_guardians, "trials": trials, "seed": seed,
            "chunk": chunk, "env": dict(sorted(env.items()))}


def cell_key(params: dict[str, Any]) -> str:
    """A stable text key for a cell (canonical JSON of its parameters)."""
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


# ------------------------------------------------------------------------------------ store
def load_store(path: Path, strategy: str) -> dict[str, Any]:
    """The results file, or a new empty one."""
    if not path.exists():
        return {"script": "mozzie_eval.figures.guardians_sweep", "strategy": strategy, "runs": 0,
                "cells": {}}
    store = read_json(path)  # ValueError naming the file if truncated or not a mapping
    if not isinstance(store.get("cells"), dict) or not all(
            isinstance(cell, dict) and "p_cap" in cell for cell in store["cells"].values()):
        raise ValueError(f"{path}: 'cells' must map cell keys to finished cells; not a sweep "
                         "file of this program (move it away to start afresh)")
    if store.get("strategy") != strategy:
        raise ValueError(f"{path} holds strategy {store.get('strategy')!r}, not {strategy!r}")
    return store


def cell_record(params: dict[str, Any], config: GuardiansConfig, policy: Any,
                result: CaptureResult, run: int) -> dict[str, Any]:
    """What the results file keeps for a finished cell."""
    summary = result.to_dict()
    return {
        "params": params,
        "p_cap": summary["p_cap"]["estimate"], "p_cap_ci": summary["p_cap"]["ci"],
        "p_enctr": summary["p_enctr"]["estimate"], "p_align": summary["p_align"]["estimate"],
        "result": summary,
        "policy": repr(policy),
        "config": config.to_dict(),
        "run": run,
        "seconds": result.seconds,
    }


def format_cell(index: int, total: int, params: dict[str, Any], record: dict[str, Any] | None,
                skipped: bool) -> str:
    """One progress line: parameters, P_cap with its interval, timing (or 'skipped')."""
    head = (f"[{index}/{total}] {params['strategy']} K_r={params['k_r']:g} "
            f"Γ={params['gamma']:g} N_P={params['n_guardians']}")
    if record is None:
        return head
    lo, hi = record["p_cap_ci"]
    body = (f"P_cap={record['p_cap']:.3f} [{lo:.3f}, {hi:.3f}]  P_enctr={record['p_enctr']:.3f}"
            f"  P_align={record['p_align']:.3f}")
    tail = "skipped (finished earlier)" if skipped else f"{record['seconds']:.1f} s"
    return f"{head}: {body}  {tail}"


# ------------------------------------------------------------------------------------- plot
def plot_sweep(records: list[dict[str, Any]], strategy: str, ref_gamma: float, ref_np: int,
               path: Path) -> Path:
    """Figs. 5.9 / 5.11 style: P_cap vs K_r with 95 % intervals; (a) lines per Γ at N_P = ref,
    (b) lines per N_P at Γ = ref; the best K_r of each line circled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    panels = [("gamma", lambda r: r["params"]["n_guardians"] == ref_np, "Γ = {:g}",
               f"(a) N_P = {ref_np}"),
              ("n_guardians", lambda r: r["params"]["gamma"] == ref_gamma, "N_P = {:g}",
               f"(b) Γ = {ref_gamma:g}")]
    for ax, (line_key, keep, label, title) in zip(axes, panels, strict=True):
        chosen = [r for r in records if keep(r)]
        for value in sorted({r["params"][line_key] for r in chosen}):
            line = sorted((r for r in chosen if r["params"][line_key] == value),
                          key=lambda r: r["params"]["k_r"])
            kr = [r["params"]["k_r"] for r in line]
            p = [r["p_cap"] for r in line]
            err = [[r["p_cap"] - r["p_cap_ci"][0] for r in line],
                   [r["p_cap_ci"][1] - r["p_cap"] for r in line]]
            bars = ax.errorbar(kr, p, yerr=err, marker=".", capsize=2, label=label.format(value))
            best = max(range(len(p)), key=p.__getitem__)
            ax.plot(kr[best], p[best], "o", mfc="none", ms=11, color=bars[0].get_color())
        ax.set(title=title, xlabel="K_r (strength of random forcing)", ylim=(-0.02, 1.02))
        ax.grid(alpha=0.3)
        if chosen:
            ax.legend(fontsize=8)
    axes[0].set_ylabel("P_cap (95 % Wilson interval)")
    name = {"random": "random swarming (Fig. 5.9)",
            "alignment": "velocity alignment (Fig. 5.11)"}[strategy]
    alpha = f", α = {records[0]['params']['alpha']:g}" if records else ""
    fig.suptitle(f"Probability of target capture, {name}{alpha}")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)
    plt.close(fig)
    return path


# -------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-guardians-sweep",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--strategy", choices=STRATEGIES, default="random")
    parser.add_argument("--kr", type=float, nargs="+", help="K_r values (default 0 … 0.9)")
    parser.add_argument("--gamma", type=float, nargs="+",
                        help="Γ values (default 0.5 0.7 0.9 1.1; alignment 0.5 … 0.9)")
    parser.add_argument("--np", dest="n_guardians", type=int, nargs="+",
                        help="N_P values (default 6 8 10 12 14)")
    parser.add_argument("--alpha", type=float, default=0.5, help="α (default 0.5)")
    parser.add_argument("--layout", choices=("figure", "product"), default="figure",
                        help="figure: the two panels' slices; product: every combination")
    parser.add_argument("--ref-gamma", type=float, help="Γ of panel (b) (0.9 / 0.7)")
    parser.add_argument("--ref-np", type=int, default=10, help="N_P of panel (a) (default 10)")
    parser.add_argument("--trials", type=int, default=1000, help="episodes per cell")
    parser.add_argument("--chunk", type=int, default=100, help="episodes per batch")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: usable cores)")
    add_ray_argument(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: K_r 0 0.5, Γ 0.9, N_P 4, 8 trials, short episodes")
    parser.add_argument("--no-plot", action="store_true", help="skip the figure")
    parser.add_argument("--initial-layout", choices=("disc", "ring"),
                        help="the guardians' start (default: the environment's, the disc)")
    parser.add_argument("--warmup", type=float,
                        help="seconds before the first intruder can arrive (default: the "
                             "environment's, 10 s)")
    args = parser.parse_args(argv)
    if args.quick:
        args.kr = args.kr or [0.0, 0.5]
        args.gamma = args.gamma or [0.9]
        args.n_guardians = args.n_guardians or [4]
        args.ref_np = args.n_guardians[0] if args.ref_np == 10 else args.ref_np
        args.trials, args.chunk = min(args.trials, 8), min(args.chunk, 4)
    args.kr = list(args.kr or DEFAULT_KR)
    args.gamma = list(args.gamma or DEFAULT_GAMMA[args.strategy])
    args.n_guardians = list(args.n_guardians or DEFAULT_NP)
    if args.ref_gamma is None:
        args.ref_gamma = args.gamma[0] if args.quick else REF_GAMMA[args.strategy]
    args.workers = default_workers() if args.workers is None else args.workers
    for name in ("trials", "chunk", "workers", "ref_np"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")
    if any(not 0 <= k < 1 for k in args.kr):
        parser.error("every --kr must be in [0, 1) (5.17)")
    if min(args.n_guardians) < 1 or min(args.gamma) <= 0:
        parser.error("--np values must be >= 1 and --gamma values > 0")
    if args.warmup is not None and not args.warmup >= 0:
        parser.error(f"--warmup {args.warmup} must be >= 0 s")
    return args


def protocol_env(args: argparse.Namespace) -> dict[str, Any]:
    """The environment settings the command line changes (part of every cell's key)."""
    env = dict(QUICK_ENV) if args.quick else {}
    if args.initial_layout is not None:
        env["initial_layout"] = args.initial_layout
    if args.warmup is not None:
        env["warmup"] = args.warmup
    return env


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run (or resume) the sweep, print one line per cell, write JSON and the figure."""
    args = parse_args(argv)
    if not args.no_plot:  # before the cells, not after minutes of them
        require_extra("matplotlib", "plot", "mozzie-guardians-sweep", "pass --no-plot")
    check_output_dir(args.out)
    env = protocol_env(args)
    cells = grid(args.kr, args.gamma, args.n_guardians, args.layout, args.ref_gamma, args.ref_np)
    path = args.out / "guardians_sweep" / f"{args.strategy}.json"
    remove_stale_temps(path.parent)  # of a write that a killed sweep left unfinished
    store = load_store(path, args.strategy)
    store["runs"] = run = int(store.get("runs", 0)) + 1
    store["version"] = mozzie_envs.__version__
    computed, skipped, records = [], [], []
    where = f"Ray ({args.ray})" if args.ray else f"{args.workers} workers"
    print(f"{args.strategy}: {len(cells)} cells × {args.trials} trials, {where}, "
          f"results in {path}")
    start = time.perf_counter()
    with open_executor(args.workers, args.ray) as executor:
        for i, (k_r, gamma, n) in enumerate(cells, 1):
            policy = make_policy(args.strategy, k_r)
            w = getattr(policy, "w", None)  # W of (5.18), part of the key
            params = cell_params(args.strategy, k_r, gamma, n, args.alpha, w, args.trials,
                                 args.seed, args.chunk, env)
            key = cell_key(params)
            if key in store["cells"]:
                skipped.append(key)
                records.append(store["cells"][key])
                print(format_cell(i, len(cells), params, store["cells"][key], skipped=True))
                continue
            config = make_config(args.strategy, gamma, args.alpha, n, env)
            result = capture_probability(config, policy, args.trials, seed=args.seed,
                                         workers=args.workers, chunk=args.chunk,
                                         executor=executor)
            store["cells"][key] = record = cell_record(params, config, policy, result, run)
            write_json_atomic(path, store)  # after every cell: an interruption loses one cell
            computed.append(key)
            records.append(record)
            print(format_cell(i, len(cells), params, record, skipped=False), flush=True)
    write_json_atomic(path, store)  # the run counter, also when every cell was skipped
    print(f"{len(computed)} cells computed, {len(skipped)} skipped, "
          f"{time.perf_counter() - start:.1f} s")
    figure = None
    if not args.no_plot:
        figure = plot_sweep(records, args.strategy, args.ref_gamma, args.ref_np,
                            path.parent / FIGURE_NAME[args.strategy])
        print(f"wrote {figure}")
    return {"path": path, "figure": figure, "run": run, "computed": computed,
            "skipped": skipped, "records": records}


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
