"""What the report's guardian swarms do at Γ = 0.9: their speeds and encounter speeds against
v0 (5.6), and Chapter 2's pair-correlation analysis beside the mosquito models; tables and
plots."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.swarm_analysis import R_STAR
from mozzie_eval.benchmark.evaluate import format_interval
from mozzie_eval.benchmark.report_runs import Run
from mozzie_eval.benchmark.report_sweeps import gamma_0_9_policies
from mozzie_eval.common.io import new_figure, save_figure_atomic
from mozzie_eval.figures.swarm_behaviour import summary as swarm_summary


def swarm_behaviour(runs: list[Run], quick: bool) -> dict[str, dict[str, Any]]:
    """:func:`mozzie_eval.figures.swarm_behaviour.encounter_statistics` of
    :func:`~mozzie_eval.benchmark.report_sweeps.gamma_0_9_policies`
    over the protocol's first 100 episodes (10 with ``quick``)."""
    from mozzie_eval.figures.swarm_behaviour import encounter_statistics

    episodes = 10 if quick else 100
    return {name: encounter_statistics(on, spec, episodes) for name, (spec, on) in
            gamma_0_9_policies(runs).items()}


def swarm_behaviour_table(data: dict[str, dict[str, Any]]) -> list[str]:
    """The Markdown table of :func:`swarm_behaviour` (medians, fractions)."""
    lines = ["| policy | median guardian speed (m/s) | median encounter speed (m/s) | "
             "encounters within v0 | P_align |", "|---|---|---|---|---|"]
    for name, stats in data.items():
        s = swarm_summary(stats)
        lines.append(f"| {name} | {s['median_speed']:.2f} | {s['median_encounter_speed']:.2f} | "
                     f"{s['encounters_within_v0']:.2f} | {s['p_align']:.2f} |")
    return lines


def plot_swarm_behaviour(data: dict[str, dict[str, Any]], path: Path) -> Path:
    """Histograms of the guardians' speeds and of the encounter speeds, with v0 (5.6)."""
    fig = new_figure(figsize=(11, 4), layout="constrained")
    speed_ax, enc_ax = fig.subplots(1, 2)
    for name, stats in data.items():
        speed_ax.hist(stats["speed"], bins=40, range=(0, 3), density=True, histtype="step",
                      label=name)
        enc_ax.hist(stats["encounter_speed"], bins=30, range=(0, 6), density=True,
                    histtype="step", label=name)
    v0 = next(iter(data.values()))["v0"] if data else float("nan")
    enc_ax.axvline(v0, color="k", ls=":", label=f"v0 (5.6) = {v0:.2f} m/s")
    speed_ax.set_xlabel("guardian speed after the warm-up (m/s)")
    enc_ax.set_xlabel("relative speed at the first close encounter (m/s)")
    for ax in (speed_ax, enc_ax):
        ax.set_ylabel("density")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    return save_figure_atomic(fig, path, dpi=120)


def mosquito_alignment(runs: list[Run], quick: bool) -> dict[str, dict[str, Any]]:
    """Chapter 2's correlation analysis
    (:func:`mozzie_eval.figures.swarm_behaviour.alignment_statistics`)
    of the guardian swarms of :func:`~mozzie_eval.benchmark.report_sweeps.gamma_0_9_policies`
    in the swarming phase (50 episodes, 5 with ``quick``), beside the §2.3 mosquito models (8
    swarms, 2 with ``quick``)."""
    from mozzie_eval.figures.mosquito_swarms import MODELS
    from mozzie_eval.figures.swarm_behaviour import alignment_statistics, swarm_trajectories

    episodes, swarms = (5, 2) if quick else (50, 8)
    data = {name: alignment_statistics(swarm_trajectories(on, spec, episodes))
            for name, (spec, on) in gamma_0_9_policies(runs).items()}
    for label, make in MODELS.items():
        if label != "random walk":
            data[f"mosquito model {label}"] = alignment_statistics(
                [make(10, 2000, s) for s in range(swarms)])
    return data


def mosquito_alignment_table(data: dict[str, dict[str, Any]]) -> list[str]:
    """The Markdown table of :func:`mosquito_alignment`."""
    lines = ["| swarm | pairs above r* = 0.75 | mean subgroup size (≥ 2) | swarms |",
             "|---|---|---|---|"]
    for name, stats in data.items():
        share, size = stats["above_r_star"], stats["mean_subgroup_size"]
        lines.append(f"| {name} | {format_interval(share)} | {size['estimate']:.2f} | "
                     f"{stats['swarms']} |")
    return lines


def plot_mosquito_alignment(data: dict[str, dict[str, Any]], path: Path) -> Path:
    """Top: densities of the pair correlation C_ij (2.3) of each swarm, r* dashed. Bottom: one
    instantaneous interaction graph per swarm (Fig. 2.4-a's kind: an arrow from each leader to
    its follower, at the agents' positions, x–y plane)."""
    fig = new_figure(figsize=(max(7.0, 2.4 * len(data)), 7.0), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.3, 1.0])
    ax = top.subplots()
    for name, stats in data.items():
        ax.hist(stats["values"], bins=40, range=(-1, 1), density=True, histtype="step",
                label=name)
    ax.axvline(R_STAR, color="k", ls="--", lw=1, label="r* = 0.75")
    ax.set(xlabel="pair correlation C_ij (2.3)", ylabel="density")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    graphs = bottom.subplots(1, max(len(data), 1), squeeze=False)[0]
    for gax, (name, stats) in zip(graphs, data.items(), strict=False):
        positions = np.asarray(stats["snapshot"]["positions"])
        gax.plot(positions[:, 0], positions[:, 1], "o", ms=4, color="0.3")
        for leader, follower in stats["snapshot"]["edges"]:
            gax.annotate("", xy=positions[follower], xytext=positions[leader],
                         arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 0.8})
        gax.set_aspect("equal", adjustable="datalim")
        gax.set_title(f"{name[:28]}\n{len(stats['snapshot']['edges'])} edges", fontsize=6)
        gax.tick_params(labelsize=5)
    bottom.suptitle("Interaction graphs at one frame (leader → follower)", fontsize=8)
    return save_figure_atomic(fig, path, dpi=120)
