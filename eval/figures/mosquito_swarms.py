"""Figs. 2.3 and 2.7 from the models: the distribution of the pair correlation C_ij (2.3) in the
§2.3 swarm without and with interaction and in a random walk (``mozzie-mosquito-swarms``).

Usage::

    mozzie-mosquito-swarms [--swarms 8] [--frames 2000] [--males 10] [--seed 0] [--out results]

For each model, ``--swarms`` independent swarms (seeds ``seed``, ``seed + 1``, …; the same seeds
for each model) of ``--males`` males are simulated for ``--frames`` frames of 0.04 s after a
10 s warm-up (:func:`mozzie_envs.mosquito.simulate_swarm`; the random walk:
:func:`~mozzie_envs.mosquito.random_walk`), and the toolkit computes C_ij(t) for every pair and
frame (:func:`mozzie_envs.swarm_analysis.correlation_matrix`, T_w = 10, m_max = 4). The point of
the figures is the mass above r* = 0.75: the interaction model puts more there than the model
without interaction, and the random walk spreads C almost uniformly over [−1, 1]. Each swarm's
fraction above r* is one sample (the frames of one swarm are far from independent): the
estimate is their mean with mean ± 1.96 s/√n. Writes ``<out>/mosquito_swarms/correlation.json``
and ``fig2_3_correlation.png`` (the densities), atomically.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.mosquito import SwarmModelConfig, random_walk, simulate_swarm
from mozzie_envs.swarm_analysis import R_STAR, Trajectories, correlation_matrix, pair_values
from mozzie_eval.benchmark.evaluate import mean
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import save_figure_atomic, write_json_atomic

#: Model label → how to make one swarm's trajectories from (males, frames, seed).
MODELS = {
    "without interaction (2.5)-(2.6)": lambda n, t, s: simulate_swarm(
        SwarmModelConfig(n_males=n, interaction=False), t, seed=s),
    "with interaction (2.7)": lambda n, t, s: simulate_swarm(
        SwarmModelConfig(n_males=n, interaction=True), t, seed=s),
    "random walk": lambda n, t, s: random_walk(n, t, seed=s),
}
#: Histogram bins of C over [−1, 1].
BINS = 40


def swarm_pair_values(trajectories: Trajectories) -> np.ndarray:
    """Every finite C_ij(t), i < j, of one swarm."""
    return pair_values(correlation_matrix(trajectories)[0])


def measure(swarms: int, frames: int, males: int, seed: int) -> dict[str, Any]:
    """Per model: the fraction above r* per swarm, its mean with an interval, the density."""
    results = {}
    edges = np.linspace(-1.0, 1.0, BINS + 1)
    for label, make in MODELS.items():
        fractions, counts = [], np.zeros(BINS)
        for s in range(swarms):
            values = swarm_pair_values(make(males, frames, seed + s))
            fractions.append(float((values > R_STAR).mean()))
            counts += np.histogram(values, bins=edges)[0]
        density = counts / (counts.sum() * np.diff(edges))
        results[label] = {"above_r_star": mean(np.array(fractions)), "per_swarm": fractions,
                          "density": density.tolist()}
    return {"swarms": swarms, "frames": frames, "males": males, "seed": seed,
            "r_star": R_STAR, "bin_edges": edges.tolist(), "models": results}


def plot(report: dict[str, Any], path: Path) -> Path:
    """Fig. 2.3 / 2.7 style: the density of C for each model, r* dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    edges = np.array(report["bin_edges"])
    centres = 0.5 * (edges[1:] + edges[:-1])
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for label, result in report["models"].items():
        share = result["above_r_star"]["estimate"]
        ax.plot(centres, result["density"], lw=1.5, label=f"{label}: {share:.3f} above r*")
    ax.axvline(report["r_star"], ls="--", color="k", lw=1)
    ax.set(xlabel="pair correlation C_ij (2.3)", ylabel="probability density",
           title=f"Correlation of the model swarms ({report['swarms']} swarms × "
                 f"{report['males']} males, Figs. 2.3 / 2.7)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)
    plt.close(fig)
    return path


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-mosquito-swarms",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--swarms", type=int, default=8)
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--males", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    for name, low in (("swarms", 2), ("frames", 2 * (10 // 2 + 4) + 1), ("males", 2),
                      ("seed", 0)):
        if getattr(args, name) < low:
            parser.error(f"--{name} must be >= {low}")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: measure, print the fractions, write the JSON and the figure."""
    args = parse_args(argv)
    require_extra("matplotlib", "plot", "mozzie-mosquito-swarms")  # the figure, at the end
    report = measure(args.swarms, args.frames, args.males, args.seed)
    out = args.out / "mosquito_swarms"
    for label, result in report["models"].items():
        share = result["above_r_star"]
        print(f"{label:<34} above r* = {R_STAR}: {share['estimate']:.3f} "
              f"[{share['ci'][0]:.3f}, {share['ci'][1]:.3f}]")
    print(f"wrote {write_json_atomic(out / 'correlation.json', report)}")
    print(f"wrote {plot(report, out / 'fig2_3_correlation.png')}")
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
