"""The (α, Γ) map of capture conditions (Fig. 5.3), with simulated P_cap of static and circling
guardians laid over it.

Usage::

    mozzie-capture-regions [--out results] [--trials 200] [--alpha 0.1 0.3 0.5 0.7 0.9]
        [--gamma 0.5 1 1.25 1.5 2 3 4 6 8] [--static-np 10] [--max-np 40]
        [--workers N | --ray ADDRESS]
        [--seed 0] [--quick]

Closed forms (:mod:`mozzie_envs.analysis`), on a fine grid:

- R1, Γ < 1 (5.1): a guardian at rest at close encounter never captures (Prop. 5.1);
- R3, Γ > 2/(1 − α) (5.7): a guardian at rest is guaranteed to capture (Cor. 5.1);
- R2 ∪ R3, (5.8): circling O at radius ρ_p with enough guardians guarantees capture (Cor. 5.2);
  the number needed, N_P > π/θ* (A.8), is drawn as labelled contours.

Simulated, on a coarse grid (each point ``--trials`` episodes, :func:`mozzie_eval.common.sweep.
capture_probability`): ``Static`` guardians (``--static-np`` of them, at rest on the ring of radius
ρ_p, ``initial_layout="ring"``), and ``Circling`` guardians (radius ρ_p, speed (A.7)) started on
their circle with the A.2 number of guardians, capped at ``--max-np`` (such points are drawn as
squares); points where (5.8) fails (N_P = ∞) are not simulated (grey crosses). Both formations are
in their steady motion from t = 0, so the episodes need no settling time: the intruder appears at
t = 0 and reaches O within ``arrival_spread`` seconds (:data:`ENV`), which keeps the map cheap. Γ is
set through the intruder speed v_T with the guardians of Table 5.1 fixed (§5.3.3). The capture
criterion is the environment's default "energy" certificate, as in Figs. 5.9/5.11.

Writes ``<out>/capture_regions/capture_regions.json`` and ``fig5_3_capture_regions.png``.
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
from mozzie_envs import analysis
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import save_figure_atomic, write_json_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.sweep import capture_probability, default_workers

DEFAULT_ALPHA = (0.1, 0.3, 0.5, 0.7, 0.9)
DEFAULT_GAMMA = (0.5, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
#: Episode timing: the formations are steady from t = 0, so the intruder may come at once (the
#: warm-up is the intruder's travel time to O, which depends on v_T and so on Γ).
ENV = {"arrival_spread": 2.0, "intruder_distance": 4.0}
QUICK_ENV = {"arrival_spread": 0.5, "intruder_distance": 2.0}
#: Defaults of the grid options, and those of --quick (a smoke test); given values are kept.
FULL_GRID = {"alpha": DEFAULT_ALPHA, "gamma": DEFAULT_GAMMA, "trials": 200, "chunk": 100,
             "static_np": 10}
QUICK_GRID = {"alpha": (0.5,), "gamma": (0.5, 3.0), "trials": 4, "chunk": 4, "static_np": 4}
#: Contour levels of the required number of circling guardians (A.8).
NP_LEVELS = (3, 4, 5, 6, 8, 10, 15, 20, 40)


# ------------------------------------------------------------------------------ closed forms
def region_map(alpha: np.ndarray, gamma: np.ndarray) -> dict[str, np.ndarray]:
    """Closed-form masks and the required N_P on the mesh (Γ rows, α columns)."""
    a, g = np.meshgrid(alpha, gamma)
    r1 = np.asarray(analysis.static_never_captures(*_dimensional(g, a)))
    r3 = np.asarray(analysis.static_guaranteed(g, a))
    circling = np.asarray(analysis.circling_guaranteed(g, a))
    return {"alpha": a, "gamma": g, "R1": r1, "R3": r3, "R2": circling & ~r3,
            "required_np": np.asarray(analysis.required_circling_guardians(g, a), float)}


def _dimensional(gamma, alpha, accel=2.7, rho_s=1.0):
    """(ū_P, v_T, ρ_s, ρ_p) realising (Γ, α) for :func:`analysis.static_never_captures`."""
    v_t, rho_p = analysis.speed_from_nondimensional(gamma, alpha, accel, rho_s)
    return accel, v_t, rho_s, rho_p


def boundaries(alpha: np.ndarray) -> dict[str, np.ndarray]:
    """Γ on the region boundaries: ∂1 (Γ = 1), ∂2 ((5.8) with equality), ∂3 (Γ = 2/(1 − α))."""
    alpha = np.asarray(alpha, float)
    with np.errstate(divide="ignore"):
        d3 = np.where(alpha < 1, 2.0 / (1.0 - alpha), np.inf)
    d2 = 2.0 / (np.sqrt(alpha / (1.0 + alpha)) + np.sqrt(1.0 - alpha)) ** 2
    return {"alpha": alpha, "d1": np.ones_like(alpha), "d2": d2, "d3": d3}


# -------------------------------------------------------------------------------- simulation
def simulation_points(alphas: Sequence[float], gammas: Sequence[float], static_np: int,
                      max_np: int) -> list[dict[str, Any]]:
    """The coarse grid: one Static and one Circling point per (α, Γ), with their N_P."""
    points = []
    for a in alphas:
        for g in gammas:
            required = float(analysis.required_circling_guardians(g, a))
            points.append({"policy": "Static", "alpha": a, "gamma": g, "n_guardians": static_np,
                           "required_np": required, "capped": False, "simulated": True})
            finite = math.isfinite(required)
            n = int(min(required, max_np)) if finite else None
            points.append({"policy": "Circling", "alpha": a, "gamma": g, "n_guardians": n,
                           "required_np": required, "capped": finite and required > max_np,
                           "simulated": finite})
    return points


def point_setup(point: dict[str, Any], env: dict[str, Any]):
    """(config, policy) of a simulated point; circling guardians start on their circle."""
    from mozzie_baselines.guardians import Circling, Static

    _, v_t, _, _ = _dimensional(point["gamma"], point["alpha"])
    config = GuardiansConfig.from_nondimensional(
        point["gamma"], point["alpha"], point["n_guardians"],
        warmup=env["intruder_distance"] / float(v_t), **env)
    if point["policy"] == "Static":
        return dataclasses.replace(config, initial_layout="ring"), Static()
    config = dataclasses.replace(config, guardian_init=Circling.guardian_init(config))
    return config, Circling()


def simulate(points: list[dict[str, Any]], trials: int, seed: int, chunk: int, workers: int,
             env: dict[str, Any], ray: str | None = None) -> None:
    """Fill P_cap (and CI, P_enctr, P_align, seconds) into each simulated point, in place;
    the chunks on ``workers`` processes, or on the Ray cluster at ``ray``."""
    with open_executor(workers, ray) as executor:
        for i, point in enumerate(points, 1):
            if not point["simulated"]:
                continue
            config, policy = point_setup(point, env)
            res = capture_probability(config, policy, trials, seed=seed, workers=workers,
                                      chunk=chunk, executor=executor)
            point.update(p_cap=res.p_cap.estimate, p_cap_ci=list(res.p_cap.ci),
                         p_enctr=res.p_enctr.estimate, p_align=res.p_align.estimate,
                         trials=trials, seconds=res.seconds)
            print(f"[{i}/{len(points)}] {point['policy']:8s} α={point['alpha']:g} "
                  f"Γ={point['gamma']:g} N_P={point['n_guardians']}: P_cap={res.p_cap.estimate:.3f}"
                  f"  P_enctr={res.p_enctr.estimate:.3f}  ({res.seconds:.1f} s)", flush=True)


# ---------------------------------------------------------------------------------- plotting
def plot_regions(points: list[dict[str, Any]], gamma_max: float, path: Path) -> Path:
    """Fig. 5.3 with the A.2 contours, one panel per simulated policy, P_cap as coloured
    markers (squares: N_P capped; grey crosses: not simulated, (5.8) fails)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    alpha = np.linspace(0.005, 0.995, 300)
    gamma = np.linspace(0.01, gamma_max, 300)
    regions = region_map(alpha, gamma)
    label = np.zeros(regions["R1"].shape)  # 0: undetermined, 1: R1, 2: R2, 3: R3
    for value, name in ((1, "R1"), (2, "R2"), (3, "R3")):
        label[regions[name]] = value
    shades = ListedColormap(["white", "#f4c7c3", "#c6dbef", "#c7e9c0"])
    edges = boundaries(alpha)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, policy in zip(axes, ("Static", "Circling"), strict=True):
        ax.pcolormesh(alpha, gamma, label, cmap=shades, vmin=-0.5, vmax=3.5, shading="auto")
        ax.plot(alpha, edges["d1"], "k-", lw=1)
        ax.plot(alpha, edges["d2"], "r-", lw=1.5, label="∂2: (5.8)")
        ax.plot(alpha, np.minimum(edges["d3"], gamma_max * 2), "b-", lw=1.5, label="∂3: (5.7)")
        finite = np.where(np.isfinite(regions["required_np"]), regions["required_np"], np.nan)
        lines = ax.contour(alpha, gamma, finite, levels=NP_LEVELS, colors="grey",
                           linewidths=0.7, linestyles="dotted")
        ax.clabel(lines, fmt="N_P=%d", fontsize=6)
        for text, xy in (("R1", (0.5, 0.5)), ("R2", (0.35, 2.2)), ("R3", (0.15, 5.5))):
            if xy[1] < gamma_max:
                ax.text(*xy, text, fontsize=12, weight="bold", alpha=0.6)
        chosen = [p for p in points if p["policy"] == policy]
        done = [p for p in chosen if p.get("p_cap") is not None]
        scatter = None
        for capped, marker in ((False, "o"), (True, "s")):
            sub = [p for p in done if p["capped"] == capped]
            if sub:
                scatter = ax.scatter([p["alpha"] for p in sub], [p["gamma"] for p in sub],
                                     c=[p["p_cap"] for p in sub], cmap="viridis", vmin=0, vmax=1,
                                     marker=marker, s=70, edgecolors="k", zorder=3)
        if policy == "Circling":
            for p in done:
                ax.annotate(str(p["n_guardians"]), (p["alpha"], p["gamma"]), fontsize=6,
                            xytext=(5, 4), textcoords="offset points")
        skipped = [p for p in chosen if not p["simulated"]]
        if skipped:
            ax.scatter([p["alpha"] for p in skipped], [p["gamma"] for p in skipped], marker="x",
                       color="grey", zorder=3, label="not simulated (N_P = ∞)")
        if scatter is not None:
            fig.colorbar(scatter, ax=ax, label="simulated P_cap")
        n_text = (f"N_P = {chosen[0]['n_guardians']}" if policy == "Static"
                  else "N_P from (A.8), labelled")
        ax.set(title=f"{policy} guardians ({n_text})", xlabel="α = ρ_p/ρ_s", xlim=(0, 1),
               ylim=(0, gamma_max))
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("Γ = 2ū_P(ρ_s + ρ_p)/v_T²")
    fig.suptitle("Capture conditions (Fig. 5.3): R1 static never, R3 static guaranteed, "
                 "R2 ∪ R3 circling guaranteed")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-capture-regions",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--trials", type=int, default=None,
                        help="episodes per point (default 200; --quick: 4)")
    parser.add_argument("--alpha", type=float, nargs="+", default=None,
                        help=f"α values, finite, in (0, 1] (default {list(DEFAULT_ALPHA)}; "
                        f"--quick: {QUICK_GRID['alpha']})")
    parser.add_argument("--gamma", type=float, nargs="+", default=None,
                        help=f"Γ values, finite, > 0 (default {list(DEFAULT_GAMMA)}; --quick: "
                        f"{QUICK_GRID['gamma']})")
    parser.add_argument("--static-np", type=int, default=None,
                        help="N_P of the static ring (default 10; --quick: 4)")
    parser.add_argument("--max-np", type=int, default=40, help="cap on circling N_P")
    parser.add_argument("--chunk", type=int, default=None,
                        help="episodes per batch (default 100; --quick: 4)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    add_ray_argument(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: very short episodes, and the defaults of --alpha, "
                        "--gamma, --trials, --chunk and --static-np become α 0.5, Γ 0.5 3, 4 "
                        "trials, chunks of 4, 4 static guardians; values you give are kept")
    args = parser.parse_args(argv)
    # --quick changes defaults only: a value the user gave is never replaced behind their back.
    defaults = QUICK_GRID if args.quick else FULL_GRID
    for name, value in defaults.items():
        if getattr(args, name) is None:
            setattr(args, name, list(value) if isinstance(value, tuple) else value)
    args.workers = default_workers() if args.workers is None else max(1, args.workers)
    if min(args.trials, args.chunk, args.static_np, args.max_np) < 1:
        parser.error("--trials, --chunk, --static-np and --max-np must be >= 1")
    for a in args.alpha:  # NaN fails every comparison: test for what is valid
        if not (math.isfinite(a) and 0 < a <= 1):
            raise ValueError(f"--alpha {a!r}: each α must be a finite number in (0, 1]")
    for g in args.gamma:
        if not (math.isfinite(g) and g > 0):
            raise ValueError(f"--gamma {g!r}: each Γ must be a finite number > 0")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Compute the closed-form map, simulate the coarse grid, write JSON + PNG."""
    args = parse_args(argv)
    require_extra("matplotlib", "plot", "mozzie-capture-regions")  # the figure, at the end
    env = dict(QUICK_ENV if args.quick else ENV)
    points = simulation_points(args.alpha, args.gamma, args.static_np, args.max_np)
    start = time.perf_counter()
    simulate(points, args.trials, args.seed, args.chunk, args.workers, env, args.ray)
    seconds = time.perf_counter() - start
    alpha = np.linspace(0.0, 1.0, 101)
    report = {
        "script": "mozzie_eval.figures.capture_regions", "version": mozzie_envs.__version__,
        "settings": {"trials": args.trials, "seed": args.seed, "chunk": args.chunk,
                     "static_np": args.static_np, "max_np": args.max_np, "env": env},
        "boundaries": {k: v.tolist() for k, v in boundaries(alpha).items()},
        "points": points, "seconds": seconds,
    }
    folder = args.out / "capture_regions"
    path = write_json_atomic(folder / "capture_regions.json", report)
    figure = plot_regions(points, max(8.0, 1.1 * max(args.gamma)),
                          folder / "fig5_3_capture_regions.png")
    print(f"{sum(p['simulated'] for p in points)} points simulated in {seconds:.1f} s; "
          f"wrote {path} and {figure}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
