"""Mean swarm speed of random swarming vs the noise intensity W, for several K_r (Fig. 5.7).

Usage::

    mozzie-swarm-speed [--kr 0.1 0.2 ... 0.9] [--w W ...] [--w-range 0.1 20 25]
        [--envs 16] [--settle 10] [--measure 30] [--seed 0] [--workers N | --ray ADDRESS]
        [--out results]
    mozzie-swarm-speed --refit results/swarm_speed/swarm_speed.json   # fits only

§5.3.2 picks, for each magnitude K_r of the random force (5.17), the intensity W of its Brownian
heading (5.18) that maximises the guardians' mean speed in the swarming phase (average over
agents and time), using Table 5.1 and Table 5.3's nominal parameters. Here W is the
continuous-time intensity of docs/model.md (θ += W √dt N(0, 1), rad/√s), so the result does not
depend on dt.

Each (K_r, W) runs ``--envs`` environments of the nominal configuration with
``RandomSwarming(k_r=K_r, w=W)`` for ``--settle`` + ``--measure`` seconds, the intruder scheduled
to appear only after the horizon (so no guardian ever pursues), and averages ‖v_i‖ over the
guardians, the environments and the steps after the settling period. Every run uses the same
seeds (common random numbers: the same initial headings and the same normal draws, scaled by W),
so the curves are smooth in W. The maximiser is the vertex of a least-squares parabola in log W
through the best grid point and two neighbours on each side (:func:`speed_maximising_w`).

Prints a dict literal for ``mozzie_baselines.guardians.SPEED_MAXIMISING_W``; writes
``<out>/swarm_speed/swarm_speed.json`` and ``fig5_7_swarm_speed.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import read_json, save_figure_atomic, write_json_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.sweep import default_workers

DEFAULT_KR = tuple(round(0.1 * i, 1) for i in range(1, 10))
DEFAULT_W_RANGE = (0.1, 20.0, 25)


def swarming_config(settle: float, measure: float, base: GuardiansConfig | None = None
                    ) -> GuardiansConfig:
    """The nominal configuration (Table 5.1) with a horizon of settle + measure seconds and the
    intruder appearing only after it (the swarming phase throughout)."""
    base = GuardiansConfig() if base is None else base
    horizon = settle + measure
    travel = base.intruder_distance / base.intruder_speed
    # appear time = arrival − travel = warmup − travel > horizon: never seen within the episode.
    return dataclasses.replace(base, max_time=horizon, warmup=horizon + travel + 1.0,
                               arrival_spread=0.0)


def mean_swarm_speed(k_r: float, w: float, num_envs: int = 16, settle: float = 10.0,
                     measure: float = 30.0, seed: int = 0,
                     base: GuardiansConfig | None = None) -> dict[str, float]:
    """Mean guardian speed (m/s) after ``settle`` s under ``RandomSwarming(k_r, w)``.

    Returns the mean over environments, guardians and the measured steps, and its standard error
    over the environments (each environment's time-and-agent mean is one sample).
    """
    from mozzie_baselines.guardians import RandomSwarming

    config = swarming_config(settle, measure, base)
    n_p = config.n_guardians
    batch = GuardiansBatch(config, num_envs)
    obs = batch.reset(seed=seed)
    policy = RandomSwarming(k_r=k_r, w=w).bind(config)
    policy.reset(seed=seed)
    settle_steps = int(round(settle / config.dt))
    total = config.max_steps
    speed_sum = np.zeros(num_envs)
    for k in range(1, total + 1):
        obs = batch.step(policy(obs)).obs
        if k > settle_steps:
            speed_sum += np.linalg.norm(batch.vel[:, :n_p], axis=-1).mean(axis=1)
    if batch.present.any() or batch.metrics()["encounter"].any():
        raise RuntimeError("the intruder appeared during a swarming-speed run")
    per_env = speed_sum / (total - settle_steps)
    sem = float(per_env.std(ddof=1) / math.sqrt(num_envs)) if num_envs > 1 else math.nan
    return {"k_r": float(k_r), "w": float(w), "mean_speed": float(per_env.mean()), "sem": sem}


def _run(args: tuple) -> dict[str, float]:
    """Top-level (picklable) entry point for worker processes."""
    return mean_swarm_speed(*args)


def speed_maximising_w(w: Sequence[float], speed: Sequence[float], half: int = 2
                       ) -> dict[str, Any]:
    """The W maximising the speed: vertex of the least-squares parabola in log W through the best
    grid point and up to ``half`` neighbours on each side (clipped to those points).

    The curves are flat near their maxima (Fig. 5.7), where differences between neighbouring grid
    points are of the order of the standard error, so a fit through five points is much steadier
    than the best grid point or a three-point parabola. At a grid edge the grid point is returned
    and flagged ``at_edge``.
    """
    w, speed = np.asarray(w, float), np.asarray(speed, float)
    order = np.argsort(w)
    w, speed = w[order], speed[order]
    i = int(np.argmax(speed))
    result = {"w_grid": float(w[i]), "speed_grid": float(speed[i]), "at_edge": i in (0, w.size - 1)}
    if result["at_edge"] or w.size < 3:
        result.update(w=float(w[i]), speed=float(speed[i]))
        return result
    lo, hi = max(0, i - half), min(w.size, i + half + 1)
    x = np.log(w[lo:hi])
    a, b, c = np.polyfit(x, speed[lo:hi], 2)
    vertex = float(np.clip(-b / (2 * a), x[0], x[-1])) if a < 0 else float(np.log(w[i]))
    result.update(w=float(np.exp(vertex)), speed=float(np.polyval([a, b, c], vertex)))
    return result


def format_dict(best: dict[float, dict[str, Any]], digits: int = 3) -> str:
    """A Python dict literal {K_r: W} with ``digits`` significant digits."""
    rounded = {k: float(f"{v['w']:.{digits}g}") for k, v in best.items()}
    items = ", ".join(f"{k:g}: {w:g}" for k, w in sorted(rounded.items()))
    return f"SPEED_MAXIMISING_W = {{{items}}}"


def plot_speeds(rows: list[dict[str, float]], best: dict[float, dict[str, Any]], path: Path
                ) -> Path:
    """Fig. 5.7 style: mean speed vs W (log axis), one line per K_r, maxima circled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for k_r in sorted(best):
        line = sorted((r for r in rows if r["k_r"] == k_r), key=lambda r: r["w"])
        drawn = ax.plot([r["w"] for r in line], [r["mean_speed"] for r in line], ".-", lw=1,
                        label=f"K_r = {k_r:g}")
        ax.plot(best[k_r]["w"], best[k_r]["speed"], "o", mfc="none", ms=9, color="red")
        drawn[0].set_markersize(4)
    ax.set(xscale="log", xlabel="W (rad/√s), θ += W√dt N(0, 1)", ylabel="mean speed (m/s)",
           title="Mean guardian speed in the swarming phase (Fig. 5.7)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)
    plt.close(fig)
    return path


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-swarm-speed",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--kr", type=float, nargs="+", default=list(DEFAULT_KR),
                        help="K_r values (default 0.1 … 0.9)")
    parser.add_argument("--w", type=float, nargs="+", help="explicit W values (rad/√s)")
    parser.add_argument("--w-range", type=float, nargs=3, default=list(DEFAULT_W_RANGE),
                        metavar=("MIN", "MAX", "POINTS"),
                        help="log-spaced W grid (default 0.1 20 25), unless --w is given")
    parser.add_argument("--envs", type=int, default=16, help="environments per (K_r, W)")
    parser.add_argument("--settle", type=float, default=10.0, help="settling time (s)")
    parser.add_argument("--measure", type=float, default=30.0, help="measured time (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    add_ray_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--refit", type=Path, metavar="JSON",
                        help="redo the fits and the figure from the rows of an earlier run's JSON "
                             "(no simulation; the grid options are ignored)")
    args = parser.parse_args(argv)
    if args.w is None:
        lo, hi, n = args.w_range
        if not (0 < lo < hi and n >= 3 and float(n).is_integer()):
            parser.error("--w-range needs 0 < MIN < MAX and an integer POINTS >= 3")
        args.w = np.geomspace(lo, hi, int(n)).tolist()
    if min(args.w) <= 0 or any(not 0 < k < 1 for k in args.kr):
        parser.error("--w values must be > 0 and --kr values in (0, 1)")
    if args.envs < 1 or args.settle < 0 or args.measure <= 0:
        parser.error("--envs must be >= 1, --settle >= 0 and --measure > 0")
    args.workers = default_workers() if args.workers is None else max(1, args.workers)
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Measure every (K_r, W), print the maximisers and the dict literal, write JSON + PNG."""
    args = parse_args(argv)
    require_extra("matplotlib", "plot", "mozzie-swarm-speed")  # the figure, at the end
    start = time.perf_counter()
    if args.refit is not None:
        previous = read_json(args.refit)
        if not (isinstance(previous.get("rows"), list) and isinstance(previous.get("settings"),
                                                                        dict)):
            raise ValueError(f"{args.refit}: not a swarm_speed.json (it needs 'rows' and "
                             "'settings')")
        rows = previous["rows"]
        settings = previous["settings"]
        args.kr = sorted({r["k_r"] for r in rows})
        args.envs, args.settle, args.measure = (settings[k] for k in ("envs", "settle",
                                                                       "measure"))
        args.seed, seconds = settings["seed"], previous.get("seconds", math.nan)
    else:
        jobs = [(k, w, args.envs, args.settle, args.measure, args.seed) for k in args.kr
                for w in args.w]
        with open_executor(min(args.workers, len(jobs)), args.ray) as pool:
            rows = list(pool.map(_run, jobs)) if pool else [_run(job) for job in jobs]
        seconds = time.perf_counter() - start
    best = {}
    for k in args.kr:
        line = [r for r in rows if r["k_r"] == k]
        best[k] = speed_maximising_w([r["w"] for r in line], [r["mean_speed"] for r in line])
        edge = "  (at the grid edge: widen it)" if best[k]["at_edge"] else ""
        print(f"K_r={k:g}: W*={best[k]['w']:.3g} rad/√s, mean speed {best[k]['speed']:.3f} m/s "
              f"(grid best W={best[k]['w_grid']:.3g}){edge}")
    literal = format_dict(best)
    print(literal)
    print(f"{len(rows)} runs in {seconds:.1f} s")
    folder = args.out / "swarm_speed"
    config = swarming_config(args.settle, args.measure)
    report = {
        "script": "mozzie_eval.figures.swarm_speed", "version": mozzie_envs.__version__,
        "settings": {"envs": args.envs, "settle": args.settle, "measure": args.measure,
                     "seed": args.seed, "w_units": "rad/sqrt(s), theta += W sqrt(dt) N(0,1)"},
        "config": config.to_dict(), "rows": rows,
        "speed_maximising_w": {str(k): v for k, v in best.items()},
        "dict_literal": literal, "seconds": seconds,
    }
    path = write_json_atomic(folder / "swarm_speed.json", report)
    figure = plot_speeds(rows, best, folder / "fig5_7_swarm_speed.png")
    print(f"wrote {path} and {figure}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
