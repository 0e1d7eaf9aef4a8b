"""Table 4.2, Fig. 4.6 and Fig. 4.7 of the dissertation, re-made with the scripted pursuit laws.

Usage::

    mozzie-pursuit-table [--out results] [--seeds 20] [--seed 0] [--dt 0.0001] [--no-plots]

Every law of ``mozzie_baselines.pursuit.PURSUIT_LAWS`` (Naive twice: μ* = 0.4 "Naive1",
0.7 "Naive2";
gains of §4.2.4, the baselines' defaults) runs the Fig. 4.6 scenario (sinusoid target, pursuer at
rest at O, target at [2, 0] with [−0.5, 0.7] m/s) until the first close encounter, under

- ``ideal``: no motor limit, no measurement noise (the simulation of Fig. 4.6);
- ``saturated``: the motor limit 1 m/s² of the experiments (norm-preserving, §4.3.3);
- ``saturated+noise``: that limit and the hovercraft's errors of Table 4.1, ``--seeds`` episodes
  in one batch (mean ± sample SD). This is the condition of the experiments behind Table 4.2.

The deterministic conditions (``ideal``, ``saturated``, the near miss) run one episode with the
control period ``--dt`` (default :data:`CONTROL_DT`, where their figures have converged); the
noisy one keeps the 10 ms sample of its measurement model (:data:`NOISE_DT`). Energies and
maxima are of the *commanded* acceleration, as Table 4.2 reports them (docs/model.md); the applied
E_tot stands beside. T_cap is averaged over the captured episodes only; the ``captured`` column
counts them.

The near-miss continuation (Fig. 4.7) runs each law in "tracking" mode (the whole 10 s horizon,
ideal) and reports J = ∫ r² dt and E_tot.

Writes, atomically, under ``<out>/pursuit_table/``: ``pursuit_table.csv`` (one row per condition
and law, mean and SD of every metric), ``pursuit_table.json`` (the same with per-episode values,
each condition's configuration, the package version and the printed Table 4.2 for reference),
``pursuit_table.md`` and, unless ``--no-plots``, ``trajectories.png``, ``fig4_6_<condition>.png``
and ``fig4_7_near_miss.png``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_baselines.pursuit import PURSUIT_LAWS, Naive
from mozzie_envs.pursuit.batch import METRICS, PURSUER, TARGET
from mozzie_envs.pursuit.config import FIG_4_6_INITIAL_STATE, PursuitConfig
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import (
    new_figure,
    save_figure_atomic,
    write_json_atomic,
    write_text_atomic,
)
from mozzie_eval.common.rollout import RolloutResult, rollout

#: Control period (s) of the deterministic conditions. The laws are continuous-time and the core
#: integrates exactly under a zero-order hold, so dt is the laws' sampling period (sub-stepping
#: the physics under a held command would change nothing). docs/model.md asks for
#: figures at a dt where they have converged: the ideal Fig. 4.6 figures move < 2 % from 0.01 on,
#: but after the near miss of Fig. 4.7 SlidingMode's E_tot is 1393 at 0.01, 52 at 0.001, 27.8 at
#: 0.0002, 26.7 at 0.0001 and 26.2 at 0.00005 (first order: ≈ 4 % above its limit here; J and
#: the other laws < 1 %); tests/test_eval_pursuit.py holds it against dt/2.
CONTROL_DT = 0.0001
#: Sample period (s) of the noisy condition, kept: Table 4.1's errors are per sample, drawn white
#: at every step, so the same σ at a finer dt is a weaker noise (spectral density σ²·dt) sampled
#: more often (larger maxima), a different experiment. Its mean energies barely move with dt.
NOISE_DT = 0.01
#: Condition name → changes to the Fig. 4.6 configuration.
CONDITIONS: dict[str, dict[str, Any]] = {
    "ideal": {},
    "saturated": {"accel_limit": 1.0},
    "saturated+noise": {"accel_limit": 1.0, "noise": "hovercraft", "dt": NOISE_DT},
}
#: The near-miss continuation of Fig. 4.7: the pursuit goes on after the close encounter.
NEAR_MISS = "near_miss"
NEAR_MISS_CHANGES: dict[str, Any] = {"mode": "tracking", "max_time": 10.0}
#: The two naive laws of §4.2.4 (row name → μ*).
NAIVE_ROWS = {"Naive1": 0.4, "Naive2": 0.7}

#: Printed columns: metric key → header (the Table 4.2 columns, then the applied E_tot).
TABLE_COLUMNS = {"mu_max": "μ_max", "U_max": "U_max", "E_mu": "E_μ", "E_tot": "E_tot",
                 "T_cap": "T_cap", "E_tot_applied": "E_tot appl."}
NEAR_MISS_COLUMNS = {"J": "J", "E_tot": "E_tot", "E_tot_applied": "E_tot appl."}

#: Table 4.2 as printed: hovercraft experiments, 1 m/s² motor limit, mean of three trials
#: (the naive law's μ* is not stated). Columns as TABLE_COLUMNS up to T_cap.
TABLE_4_2 = {
    "source": "Table 4.2 (experiments, mean of 3 trials; naive mu* not stated)",
    "columns": ["mu_max", "U_max", "E_mu", "E_tot", "T_cap"],
    "rows": {
        "BioInspired": [0.81, 3.70, 0.30, 1.80, 3.16],
        "PartialStability": [1.18, 5.46, 0.53, 2.48, 2.90],
        "SlidingMode": [1.13, 6.63, 0.68, 2.02, 2.88],
        "Naive": [0.80, 6.70, 0.79, 2.38, 2.75],
    },
}


# ------------------------------------------------------------------------------ the experiment
def base_config() -> PursuitConfig:
    """The Fig. 4.6 scenario: the default sinusoid target from FIG_4_6_INITIAL_STATE."""
    return PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE)


def condition_configs(dt: float = CONTROL_DT) -> dict[str, PursuitConfig]:
    """Condition name → configuration, the three Table 4.2 conditions then the near miss.

    ``dt`` is the control period of the deterministic conditions; the noisy one keeps NOISE_DT.
    """
    base = dataclasses.replace(base_config(), dt=dt)
    configs = {name: dataclasses.replace(base, **changes) for name, changes in CONDITIONS.items()}
    configs[NEAR_MISS] = dataclasses.replace(base, **NEAR_MISS_CHANGES)
    return configs


def law_specs() -> dict[str, tuple[type, dict[str, Any]]]:
    """Row name → (baseline class, keywords): rows named by the classes, Naive split in two."""
    specs: dict[str, tuple[type, dict[str, Any]]] = {}
    for name, cls in PURSUIT_LAWS.items():
        if name == "Replanner":  # the model-based reference, not a law of Table 4.2
            continue
        if cls is Naive:
            specs.update({row: (cls, {"mu_star": mu}) for row, mu in NAIVE_ROWS.items()})
        else:
            specs[name] = (cls, {})
    return specs


def make_law(spec: tuple[type, dict[str, Any]], config: PursuitConfig) -> Callable:
    """Instantiate a law whose normalisation matches the environment's command_limit."""
    cls, kwargs = spec
    return cls(command_limit=config.command_limit, **kwargs)


def num_envs_for(config: PursuitConfig, seeds: int) -> int:
    """Noisy conditions run ``seeds`` episodes; deterministic ones need only one."""
    return 1 if config.noise_model.is_zero else seeds


def run_all(configs: dict[str, PursuitConfig], seeds: int, seed: int = 0, record: bool = False
            ) -> dict[str, dict[str, RolloutResult]]:
    """Condition → law → rollout, for every condition of ``configs``."""
    specs = law_specs()
    results: dict[str, dict[str, RolloutResult]] = {}
    for condition, config in configs.items():
        n = num_envs_for(config, seeds)
        results[condition] = {law: rollout(config, make_law(spec, config), num_envs=n,
                                           seed=seed, record=record)
                              for law, spec in specs.items()}
    return results


def summarise(metrics: dict[str, np.ndarray]) -> dict[str, Any]:
    """Mean and sample SD (ddof=1; NaN for one episode) of each metric over the episodes.

    T_cap is averaged over captured episodes only (NaN if none was captured).
    """
    captured = metrics["captured"].astype(bool)
    mean, sd = {}, {}
    for name in METRICS:
        values = metrics[name][captured] if name == "T_cap" else metrics[name]
        mean[name] = float(values.mean()) if values.size else math.nan
        sd[name] = float(values.std(ddof=1)) if values.size > 1 else math.nan
    return {"n": int(captured.size), "captured": int(captured.sum()), "mean": mean, "sd": sd}


# ---------------------------------------------------------------------------------- formatting
def _cell(summary: dict[str, Any], key: str) -> str:
    """'0.64' for one episode, '1.95 ± 0.31' for several, '—' where undefined."""
    mean, sd = summary["mean"][key], summary["sd"][key]
    if not math.isfinite(mean):
        return "—"
    if summary["n"] > 1 and math.isfinite(sd):
        return f"{mean:.2f} ± {sd:.2f}"
    return f"{mean:.2f}"


def table_rows(summaries: dict[str, dict[str, Any]], columns: dict[str, str],
               count_label: str = "captured") -> list[list[str]]:
    """Header and one row of cells per law, with the count of close encounters last."""
    rows = [["law", *columns.values(), count_label]]
    for law, summary in summaries.items():
        rows.append([law, *(_cell(summary, key) for key in columns),
                     f"{summary['captured']}/{summary['n']}"])
    return rows


def format_text(rows: list[list[str]]) -> str:
    """Fixed-width text table."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                       for i, (c, w) in enumerate(zip(row, widths, strict=True))) for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def format_markdown(rows: list[list[str]]) -> str:
    """GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "|".join(["---"] * len(rows[0])) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
    return "\n".join(lines)


def reference_rows() -> list[list[str]]:
    """Table 4.2 as printed, in the row names of this script."""
    header = ["law (Table 4.2)", *(TABLE_COLUMNS[c] for c in TABLE_4_2["columns"])]
    return [header, *([law, *(f"{v:.2f}" for v in values)]
                      for law, values in TABLE_4_2["rows"].items())]


def section_title(condition: str, config: PursuitConfig, seeds: int) -> str:
    """A one-line description of a condition."""
    limit = "none" if config.accel_limit is None else f"{config.accel_limit:g} m/s²"
    noise = config.noise if isinstance(config.noise, str) else "custom"
    n = num_envs_for(config, seeds)
    episodes = f"{n} episode" + ("s, mean ± SD" if n > 1 else "")
    return (f"{condition}: mode={config.mode}, horizon {config.max_time:g} s, dt {config.dt:g} s,"
            f" motor limit {limit}, noise {noise}; {episodes}")


def report_sections(summaries: dict[str, dict[str, dict[str, Any]]],
                    configs: dict[str, PursuitConfig], seeds: int
                    ) -> list[tuple[str, list[list[str]]]]:
    """(title, rows) of every table: the conditions, the near miss, and Table 4.2."""
    sections = []
    for condition, by_law in summaries.items():
        # In the near miss a close encounter does not end the episode: count it, not "capture".
        columns, label = ((NEAR_MISS_COLUMNS, "encounter") if condition == NEAR_MISS
                          else (TABLE_COLUMNS, "captured"))
        sections.append((section_title(condition, configs[condition], seeds),
                         table_rows(by_law, columns, label)))
    sections.append((TABLE_4_2["source"], reference_rows()))
    return sections


def csv_text(summaries: dict[str, dict[str, dict[str, Any]]]) -> str:
    """One row per (condition, law): n, captured, then <metric>_mean and <metric>_sd."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["condition", "law", "n", "captured",
                     *(f"{m}_{s}" for m in METRICS for s in ("mean", "sd"))])
    for condition, by_law in summaries.items():
        for law, s in by_law.items():
            writer.writerow([condition, law, s["n"], s["captured"],
                             *(_csv_number(s[k][m]) for m in METRICS for k in ("mean", "sd"))])
    return buffer.getvalue()


def _csv_number(value: float) -> str:
    return repr(value) if math.isfinite(value) else ""


def json_report(results: dict[str, dict[str, RolloutResult]],
                summaries: dict[str, dict[str, dict[str, Any]]],
                configs: dict[str, PursuitConfig], seeds: int, seed: int) -> dict[str, Any]:
    """Everything needed to re-make the tables: configurations, laws, per-episode values."""
    specs = law_specs()
    conditions = {}
    for condition, by_law in results.items():
        config = configs[condition]
        conditions[condition] = {
            "config": config.to_dict(),
            "num_envs": num_envs_for(config, seeds),
            "seed": seed,
            "laws": {law: {**summaries[condition][law],
                           "per_episode": dict(result.metrics),
                           "steps": result.steps}
                     for law, result in by_law.items()},
        }
    return {
        "package": "mozzie-envs",
        "version": mozzie_envs.__version__,
        "script": "mozzie_eval.figures.pursuit_table",
        "seeds": seeds,
        "seed": seed,
        "notes": [
            "Energies and maxima are of the commanded acceleration (Table 4.2); *_applied are "
            "of the applied (saturated) acceleration.",
            "T_cap mean/sd are over captured episodes only; SD is the sample SD (ddof=1), null "
            "for a single episode; null also marks undefined values.",
            "Environment b of a condition is seeded seed + b.",
            "dt is the laws' control period (exact zero-order-hold physics); the noisy "
            "condition keeps the 10 ms sample of its per-sample measurement noise.",
        ],
        "laws": {law: {"class": cls.__name__, "kwargs": kwargs} for law, (cls, kwargs)
                 in specs.items()},
        "conditions": conditions,
        "table_4_2": TABLE_4_2,
    }


# ------------------------------------------------------------------------------------- plots
def _law_colors(laws: Sequence[str]) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {law: cmap(i % 10) for i, law in enumerate(laws)}


def plot_pursuer_paths(ax, by_law: dict[str, RolloutResult], colors: dict[str, Any],
                       env: int = 0, focus: bool = False) -> None:
    """Pursuer paths of every law (dot: end of the episode) and the target's path in black.

    The target is open-loop, so its path is the same for every law: it is drawn from the longest
    episode. With ``focus`` the view is the target's neighbourhood, so that pursuers that lose
    the target (near misses) do not shrink the rest to a dot.
    """
    longest = max(by_law.values(), key=lambda r: int(r.steps[env]))
    target = longest.trace["pos"][:, env, TARGET]
    ax.plot(target[:, 0], target[:, 1], color="black", lw=2, label="target")
    for law, result in by_law.items():
        path = result.trace["pos"][:, env, PURSUER]
        ax.plot(path[:, 0], path[:, 1], color=colors[law], lw=1.2, label=law)
        ax.plot(*path[int(result.steps[env])], "o", color=colors[law], ms=4)
    ax.plot(0, 0, "s", color="gray", ms=4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if not focus:
        ax.set_aspect("equal", adjustable="datalim")
        return
    lo, hi = np.minimum(target.min(0), 0.0), np.maximum(target.max(0), 0.0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2 * 1.3, 1.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")


def plot_trajectories(results: dict[str, dict[str, RolloutResult]], path: Path) -> Path:
    """One panel per Table 4.2 condition: all laws against the target (episode 0)."""
    conditions = [c for c in results if c != NEAR_MISS]
    fig = new_figure(figsize=(5 * len(conditions), 5), layout="constrained")
    axes = fig.subplots(1, len(conditions), squeeze=False)[0]
    colors = _law_colors(list(results[conditions[0]]))
    for ax, condition in zip(axes, conditions, strict=True):
        plot_pursuer_paths(ax, results[condition], colors)
        ax.set_title(condition + (" (episode 0)" if "noise" in condition else ""))
    axes[0].legend(fontsize=7, loc="best")
    return save_figure_atomic(fig, path, dpi=120)


def plot_fig_4_6(by_law: dict[str, RolloutResult], title: str, path: Path,
                 show_applied: bool) -> Path:
    """Fig. 4.6: (a) trajectories; (b, c) x2, x3; (d, e) |μ_P|, |σ_P|; (f, g) E_μ, E_σ.

    Commanded values solid; with ``show_applied`` the applied energies are dashed. Episode 0.
    """
    fig = new_figure(figsize=(11, 14), layout="constrained")
    grid = fig.add_gridspec(4, 2, height_ratios=[1.6, 1, 1, 1])
    colors = _law_colors(list(by_law))
    ax = fig.add_subplot(grid[0, :])
    plot_pursuer_paths(ax, by_law, colors)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"(a) {title}")
    panels = [("(b) x2 = ṙ (m/s)", "state", 1), ("(c) x3 = rθ̇ (m/s)", "state", 2),
              ("(d) |μ_P| commanded (m/s²)", "command", 0),
              ("(e) |σ_P| commanded (m/s²)", "command", 1),
              ("(f) E_μ (m²/s³)", "E_mu", None), ("(g) E_σ (m²/s³)", "E_sigma", None)]
    for i, (label, key, component) in enumerate(panels):
        ax = fig.add_subplot(grid[1 + i // 2, i % 2])
        for law, result in by_law.items():
            trace = result.trace
            if key == "command":
                ax.plot(trace["step_time"], np.abs(trace[key][:, 0, component]),
                        color=colors[law], lw=1)
            elif key == "state":
                ax.plot(trace["time"], trace[key][:, 0, component], color=colors[law], lw=1)
            else:
                ax.plot(trace["time"], trace[key][:, 0], color=colors[law], lw=1)
                if show_applied:
                    ax.plot(trace["time"], trace[key + "_applied"][:, 0], color=colors[law],
                            lw=0.8, ls="--")
        ax.set_title(label + (" (dashed: applied)" if show_applied and key.startswith("E")
                              else ""), fontsize=9)
        ax.set_xlabel("t (s)")
    return save_figure_atomic(fig, path, dpi=110)


def plot_fig_4_7(by_law: dict[str, RolloutResult], path: Path,
                 phase_law: str = "BioInspired") -> Path:
    """Fig. 4.7: (a) trajectories, (b) J vs t, (c) E_tot vs t, (d) x2–x3 phase portrait."""
    fig = new_figure(figsize=(11, 9), layout="constrained")
    axes = fig.subplots(2, 2)
    colors = _law_colors(list(by_law))
    plot_pursuer_paths(axes[0, 0], by_law, colors, focus=True)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 0].set_title("(a) near miss: pursuit continues to the horizon", fontsize=10)
    for ax, key, label in ((axes[0, 1], "J", "(b) J = ∫ r² dt (m²s)"),
                           (axes[1, 0], "E_tot", "(c) E_tot (m²/s³)")):
        for law, result in by_law.items():
            ax.plot(result.trace["time"], result.trace[key][:, 0], color=colors[law], lw=1,
                    label=law)
        ax.set_title(label)
        ax.set_xlabel("t (s)")
        ax.set_yscale("log")
    state = by_law[phase_law].trace["state"][:, 0]
    axes[1, 1].plot(state[:, 1], state[:, 2], color=colors[phase_law], lw=1)
    axes[1, 1].plot(state[0, 1], state[0, 2], "o", color="black", ms=4)
    axes[1, 1].axvline(0, color="gray", lw=0.5)
    axes[1, 1].axhline(0, color="gray", lw=0.5)
    axes[1, 1].set_title(f"(d) phase portrait of {phase_law} (dot: start)")
    axes[1, 1].set_xlabel("x2 (m/s)")
    axes[1, 1].set_ylabel("x3 (m/s)")
    return save_figure_atomic(fig, path, dpi=110)


def make_plots(results: dict[str, dict[str, RolloutResult]], configs: dict[str, PursuitConfig],
               out: Path) -> list[Path]:
    """Write every figure; returns their paths."""
    paths = [plot_trajectories(results, out / "trajectories.png")]
    for condition, by_law in results.items():
        if condition == NEAR_MISS:
            continue
        slug = condition.replace("+", "_")
        config = configs[condition]
        paths.append(plot_fig_4_6(by_law, f"Fig. 4.6, {condition}", out / f"fig4_6_{slug}.png",
                                  show_applied=config.accel_limit is not None))
    paths.append(plot_fig_4_7(results[NEAR_MISS], out / "fig4_7_near_miss.png"))
    return paths


# ---------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-pursuit-table",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="results folder; files go to <out>/pursuit_table/ (default: results)")
    parser.add_argument("--seeds", type=int, default=20,
                        help="episodes of the noisy condition, one batch (default: 20)")
    parser.add_argument("--seed", type=int, default=0,
                        help="base seed; episode b is seeded seed + b (default: 0)")
    parser.add_argument("--dt", type=float, default=CONTROL_DT,
                        help="control period (s) of the deterministic conditions; the noisy one "
                             f"keeps {NOISE_DT:g} s (default: {CONTROL_DT:g}, converged)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds={args.seeds} must be >= 1")
    if not 0 < args.dt <= 0.1:
        parser.error(f"--dt={args.dt} must be in (0, 0.1] s")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run the comparison, print the tables, write the files; returns the JSON report."""
    args = parse_args(argv)
    if not args.no_plots:  # the figures, drawn after the runs
        require_extra("matplotlib", "plot", "mozzie-pursuit-table", "pass --no-plots")
    out = args.out / "pursuit_table"
    configs = condition_configs(args.dt)
    results = run_all(configs, args.seeds, args.seed, record=not args.no_plots)
    summaries = {condition: {law: summarise(result.metrics) for law, result in by_law.items()}
                 for condition, by_law in results.items()}
    sections = report_sections(summaries, configs, args.seeds)
    text = "\n\n".join(f"{title}\n{format_text(rows)}" for title, rows in sections)
    print(text)

    report = json_report(results, summaries, configs, args.seeds, args.seed)
    written = [
        write_json_atomic(out / "pursuit_table.json", report),
        write_text_atomic(out / "pursuit_table.csv", csv_text(summaries)),
        write_text_atomic(out / "pursuit_table.md", "# Pursuit laws on the Fig. 4.6 scenario\n\n"
                          + "\n\n".join(f"## {title}\n\n{format_markdown(rows)}"
                                        for title, rows in sections) + "\n"),
    ]
    if not args.no_plots:
        written += make_plots(results, configs, out)
    print("\nwrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
