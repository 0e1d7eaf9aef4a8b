"""The intruder payoff game of §6.2.3: J_G of every guardian strategy against every intruder one.

Usage::

    mozzie-payoff-matrix [--preset pure_guarding|intermediate|costly_capture | --eta η]
        [--tau τ (s, 'inf' ok)] [--guardians Static RandomSwarming VelocityAlignment Circling ...]
        [--intruders random grouped adaptive] [--n-intruders 3] [--gamma 0.9] [--alpha 0.5]
        [--np 10] [--episodes 200] [--chunk 100]
        [--workers N | --ray ADDRESS] [--seed 0] [--out results]
        [--quick] [--no-plot]

A guardian strategy is a name of ``mozzie_baselines.guardians.GUARDIAN_POLICIES``, optionally with
keywords: ``RandomSwarming:k_r=0.3`` or ``Circling:direction=-1,radius=0.4``. An intruder strategy
is one of the environment's scripted ones (``GuardiansConfig.intruders``): "random" (independent
arrivals), "grouped" (all reach O together) or "adaptive" (gap seeking). The preset (default
"intermediate") sets η from ``PAYOFF_PRESETS``; ``--eta`` sets it directly instead.

Each cell (guardian × intruder) is ``--episodes`` episodes of
``GuardiansConfig.from_nondimensional(Γ, α, N_P, n_intruders=N_T, reward="payoff", eta=η,
payoff_tau=τ, capture="hold", intruders=<intruder>)``, environment defaults otherwise (warm-up,
horizon, …): one capture criterion for every cell, valid for the adaptive intruder that
accelerates (the "energy" certificate (5.6) is not; Definition 5.1, dated at the hold's start), plus
what the guardian strategy needs: ``alert=True`` for ``VelocityAlignment`` (it listens to the
alert bits) and the matching ``guardian_init`` for ``Orbiting`` / ``Circling`` (their steady
motion from t = 0). The payoff of an episode is J_G = −J_I = −Σ_i J_i (6.1), J_i of Fig. 6.1 read
from ``GuardiansBatch.metrics()["payoff"]`` at the step the episode ends (terminated or
truncated).

Common random numbers: episode t of every cell is the environment seeded ``seed + t`` (chunks as
in :mod:`mozzie_eval.common.sweep`: chunk c is reset with ``seed + c·chunk``, its policy with
``chunk_policy_seed(seed, c)``). The environment draws the same uniforms for every strategy, so
episode t has the same azimuths and arrival draws in every cell ("grouped" uses the first
arrival draw for all its intruders); differences between cells are paired, and the best
response's margin over the runner-up is given with a paired interval. Results do not depend on
``--workers``.

Statistics: mean J_G with a 95 % normal-approximation interval, mean ± 1.96·s/√n with the sample
SD s (ddof 1) over the n episodes (for n = 200 the t quantile, 1.972, is 0.6 % wider).
Per intruder (averaged over intruders and episodes, n = episodes·N_T): P(capture before
intrusion), P(capture after intrusion), P(intrusion), P(capture), P(unresolved: neither captured
nor gone when the episode ended), each with a 95 % Wilson interval. The Wilson intervals treat the
N_T intruders of an episode as independent, which they are not (they meet the same swarm, and
"grouped" ones arrive together), so they are narrower than they should be. An intruder captured
before intruding leaves the game, so P(before) + P(intrusion) ≤ 1, and P(after) ≤ P(intrusion).

Best response: for each guardian strategy (row), the intruder strategy (column) with the lowest
mean J_G among those tried (ties, equal means, are all listed). The guardians' security
strategy is the row with the largest row minimum (pure maximin over the strategies tried).

Writes, atomically, under ``<out>/payoff_matrix/`` with stem ``<preset or eta…>_tau<τ>`` (prefix
``quick_`` with ``--quick``): ``<stem>.md`` (J_G table with best responses, probability
tables), ``<stem>_jg.csv`` (rows: guardian strategies; columns: each intruder strategy's mean
J_G and its interval, then the best response), ``<stem>_probabilities.csv`` (one row per cell and
quantity), ``<stem>.json`` (everything, per-episode J_G included, with each cell's config) and
``<stem>.png`` (heat map of mean J_G, best responses framed). ``--quick`` is a smoke test:
shortened episodes, N_P = 4, 6 episodes per cell.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import csv
import io
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_envs.guardians.config import PAYOFF_PRESETS, GuardiansConfig
from mozzie_eval.benchmark.policies import parse_spec
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import save_figure_atomic, write_json_atomic, write_text_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor
from mozzie_eval.common.sweep import Z_95, Proportion, default_workers, make_executor, play_chunk

DEFAULT_GUARDIANS = ("Static", "RandomSwarming", "VelocityAlignment", "Circling")
#: The scripted intruder strategies that need nothing but their name ("schedule" needs a
#: schedule, "agents" needs a learner).
INTRUDER_STRATEGIES = ("random", "grouped", "adaptive")
DEFAULT_PRESET = "intermediate"
#: --quick: shortened episodes (the intruders appear sooner and the area is smaller).
QUICK_ENV = {"warmup": 3.0, "intruder_distance": 3.0, "arrival_spread": 1.0}
QUICK = {"n_guardians": 4, "episodes": 6, "chunk": 3}
DEFAULTS = {"n_guardians": 10, "episodes": 200, "chunk": 100}
#: Per-intruder records (B, N_T) kept for each episode, read when the episode ends.
RECORDS = ("payoff", "payoff_intrusion", "payoff_capture", "captured", "captured_before",
           "captured_after", "intruded", "gone")
#: Per-intruder proportions reported: name -> (label, record mask of its successes).
PROBABILITIES: dict[str, tuple[str, Callable[[dict[str, np.ndarray]], np.ndarray]]] = {
    "p_capture_before": ("P(capture before intrusion)", lambda r: r["captured_before"]),
    "p_capture_after": ("P(capture after intrusion)", lambda r: r["captured_after"]),
    "p_intrusion": ("P(intrusion)", lambda r: r["intruded"]),
    "p_capture": ("P(capture)", lambda r: r["captured"]),
    "p_unresolved": ("P(unresolved at the end)", lambda r: ~(r["captured"] | r["gone"])),
}


# ------------------------------------------------------------------------------- strategies
def parse_guardian(spec: str) -> tuple[str, dict[str, Any]]:
    """``"Name"`` or ``"Name:key=value,key=value"`` -> (name, keywords); values are Python
    literals (numbers, strings, None). The name must be a guardian strategy."""
    from mozzie_baselines.guardians import GUARDIAN_POLICIES

    name, kwargs = parse_spec(spec)
    if name not in GUARDIAN_POLICIES:
        raise ValueError(f"guardian strategy {name!r} must be one of {sorted(GUARDIAN_POLICIES)}")
    return name, kwargs


def make_policy(spec: str):
    """The (unbound) guardian policy of a strategy spec."""
    from mozzie_baselines.guardians import GUARDIAN_POLICIES

    name, kwargs = parse_guardian(spec)
    return GUARDIAN_POLICIES[name](**kwargs)


def base_config(gamma: float, alpha: float, n_guardians: int, n_intruders: int, eta: float,
                tau: float, env: dict[str, Any] | None = None) -> GuardiansConfig:
    """The game's configuration before the strategies: Γ, α, N_P, N_T, η, τ, payoff rewards."""
    env = {"capture": "hold", **(env or {})}  # one criterion, valid for every column
    return GuardiansConfig.from_nondimensional(gamma, alpha, n_guardians, n_intruders=n_intruders,
                                               reward="payoff", eta=eta, payoff_tau=tau, **env)


def make_config(base: GuardiansConfig, guardian: str, intruder: str) -> GuardiansConfig:
    """The configuration of a cell: the intruder strategy, plus what the guardian one needs."""
    from mozzie_baselines.guardians import VelocityAlignment

    if intruder not in INTRUDER_STRATEGIES:
        raise ValueError(f"intruder strategy {intruder!r} must be one of {INTRUDER_STRATEGIES}")
    policy, (_, kwargs) = make_policy(guardian), parse_guardian(guardian)
    # Alignment is driven by the alert bits, so without the channel it would be random swarming.
    alert = base.alert or isinstance(policy, VelocityAlignment)
    config = GuardiansConfig.from_kwargs(base, intruders=intruder, alert=alert)
    # Orbiting and Circling start in their steady motion, with the policy's own parameters.
    init = getattr(type(policy), "guardian_init", None)
    if init is not None:
        config = GuardiansConfig.from_kwargs(config, guardian_init=init(config, **kwargs))
    return config


# --------------------------------------------------------------------------------- episodes
def run_payoff_chunk(config: GuardiansConfig, policy: Any, seed: int, chunk: int, index: int,
                     size: int, intruder_policy: Any = None) -> dict[str, np.ndarray]:
    """Episodes ``index·chunk … index·chunk + size − 1`` of one cell in one batch, played and
    seeded by :func:`mozzie_eval.common.sweep.play_chunk` (``intruder_policy`` flies learning
    intruders).
    Returns the :data:`RECORDS` (size, N_T), frozen at the step each episode is first done,
    plus ``steps`` and ``truncated`` (size,)."""
    frozen, steps, truncated = play_chunk(config, policy, seed, chunk, index, size,
                                          intruder_policy)
    return {**{name: frozen[name] for name in RECORDS}, "steps": steps, "truncated": truncated}


def _run_chunk_star(args: tuple) -> dict[str, np.ndarray]:
    """Top-level (picklable) entry point for worker processes."""
    return run_payoff_chunk(*args)


def run_cells(cells: dict[tuple[str, str], tuple], episodes: int,
              seed: int, chunk: int, workers: int,
              progress: Callable[[tuple[str, str], dict[str, np.ndarray]], None] | None = None,
              executor: concurrent.futures.Executor | None = None,
              ) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """Run every cell's episodes; returns its records concatenated in episode order.

    A cell is ``(config, guardian policy)`` or, with learning intruders,
    ``(config, guardian policy, intruder policy)``.

    All (cell, chunk) jobs go to one pool (``executor`` if given, e.g. a
    :class:`~mozzie_eval.common.ray_backend.RayExecutor`, else a process pool of ``workers``) so
    that
    the workers stay busy across cells; ``progress(cell, records)`` is called as each cell
    completes. The records do not depend on where the chunks ran.
    """
    n_chunks = -(-episodes // chunk)
    jobs = [(key, c, (config, policy, seed, chunk, c, min(chunk, episodes - c * chunk),
                      *intruder_policy))
            for key, (config, policy, *intruder_policy) in cells.items() for c in range(n_chunks)]
    parts: dict[tuple[str, str], list[dict[str, np.ndarray] | None]] = {
        key: [None] * n_chunks for key in cells}
    results: dict[tuple[str, str], dict[str, np.ndarray]] = {}

    def collect(key: tuple[str, str], c: int, part: dict[str, np.ndarray]) -> None:
        parts[key][c] = part
        if all(p is not None for p in parts[key]):
            results[key] = {name: np.concatenate([p[name] for p in parts[key]])
                            for name in part}
            if progress:
                progress(key, results[key])

    if executor is None and (workers == 1 or len(jobs) == 1):
        for key, c, job in jobs:
            collect(key, c, _run_chunk_star(job))
        return {key: results[key] for key in cells}
    with contextlib.ExitStack() as stack:
        pool = executor or stack.enter_context(make_executor(min(workers, len(jobs))))
        futures = {pool.submit(_run_chunk_star, job): (key, c) for key, c, job in jobs}
        for future in concurrent.futures.as_completed(futures):
            collect(*futures[future], future.result())
    return {key: results[key] for key in cells}  # in cell order, whatever finished first


# ------------------------------------------------------------------------------- statistics
def guardian_payoff(records: dict[str, np.ndarray]) -> np.ndarray:
    """J_G = −J_I = −Σ_i J_i (6.1) of each episode, (episodes,)."""
    return -records["payoff"].sum(axis=1)


def mean_interval(values: np.ndarray, z: float = Z_95) -> dict[str, Any]:
    """Mean with its normal-approximation interval mean ± z·s/√n (s: sample SD, ddof 1)."""
    values = np.asarray(values, float)
    n = int(values.size)
    mean = float(values.mean()) if n else math.nan
    sd = float(values.std(ddof=1)) if n > 1 else math.nan
    se = sd / math.sqrt(n) if n > 1 else math.nan
    return {"mean": mean, "sd": sd, "se": se, "ci": (mean - z * se, mean + z * se), "n": n}


def summarise_cell(records: dict[str, np.ndarray]) -> dict[str, Any]:
    """J_G with its interval, the per-intruder proportions, and the payoff's two parts."""
    j_g = guardian_payoff(records)
    trials = int(records["payoff"].size)  # episodes · N_T
    probabilities = {name: Proportion.of(int(mask(records).sum()), trials)
                     for name, (_, mask) in PROBABILITIES.items()}
    episodes = int(j_g.size)
    return {
        "j_g": mean_interval(j_g),
        "j_i_mean": -float(j_g.mean()),
        "probabilities": {name: vars(p) for name, p in probabilities.items()},
        # J_I = (intrusion values) − η·(captures), per episode.
        "mean_intrusion_value": float(records["payoff_intrusion"].sum(axis=1).mean()),
        "mean_captures": float(records["captured"].sum(axis=1).mean()),
        "p_truncated": vars(Proportion.of(int(records["truncated"].sum()), episodes)),
        "mean_steps": float(records["steps"].mean()),
        "env_steps": int(records["steps"].sum()),
        "episode_j_g": j_g,
    }


def best_responses(summaries: dict[tuple[str, str], dict[str, Any]], guardians: Sequence[str],
                   intruders: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per guardian strategy: the intruder strategies minimising mean J_G (first one named), and
    the runner-up's paired margin J_G(runner-up) − J_G(best) with its normal interval."""
    out = {}
    for g in guardians:
        means = np.array([summaries[g, i]["j_g"]["mean"] for i in intruders])
        order = np.argsort(means, kind="stable")
        best = intruders[order[0]]
        ties = [i for i, m in zip(intruders, means, strict=True) if m == means[order[0]]]
        row: dict[str, Any] = {"intruder": best, "ties": ties, "j_g": float(means[order[0]]),
                               "runner_up": None, "margin": None}
        if len(intruders) > 1:
            runner = intruders[order[1]]
            diff = (summaries[g, runner]["episode_j_g"] - summaries[g, best]["episode_j_g"])
            row.update(runner_up=runner, margin=mean_interval(diff))
        out[g] = row
    return out


def security_strategy(responses: dict[str, dict[str, Any]]) -> str:
    """The guardian strategy whose worst case (J_G under the best response) is the largest."""
    return max(responses, key=lambda g: responses[g]["j_g"])


# ----------------------------------------------------------------------------------- output
def jg_matrix(summaries: dict[tuple[str, str], dict[str, Any]], guardians: Sequence[str],
              intruders: Sequence[str]) -> dict[str, Any]:
    """Mean J_G and its interval as row-major lists (rows: guardians, columns: intruders)."""
    def table(read: Callable[[dict[str, Any]], float]) -> list[list[float]]:
        return [[read(summaries[g, i]["j_g"]) for i in intruders] for g in guardians]

    return {"rows": list(guardians), "columns": list(intruders),
            "mean": table(lambda s: s["mean"]), "ci_low": table(lambda s: s["ci"][0]),
            "ci_high": table(lambda s: s["ci"][1])}


def run_stem(preset: str | None, eta: float, tau: float, quick: bool) -> str:
    """File stem naming the game: ``intermediate_tauinf``, ``eta0.75_tau5``, ``quick_…``."""
    label = preset if preset is not None else f"eta{eta:g}"
    return f"{'quick_' if quick else ''}{label}_tau{tau:g}"


def _fmt(value: float, digits: int = 3) -> str:
    return "nan" if not math.isfinite(value) else f"{value:.{digits}f}"


def _pm(j_g: dict[str, Any]) -> str:
    """``mean ± half-width`` of a J_G summary."""
    half = (j_g["ci"][1] - j_g["ci"][0]) / 2
    return f"{_fmt(j_g['mean'])} ± {_fmt(half)}"


def markdown_report(report: dict[str, Any]) -> str:
    """The J_G table (best responses in bold), the best-response list and probability tables."""
    guardians, intruders = report["guardians"], report["intruders"]
    cells, responses = report["cells"], report["best_responses"]
    game = report["game"]
    lines = [f"# Intruder payoff game (§6.2.3): J_G = −J_I, preset {game['preset'] or 'custom'}",
             "",
             f"η = {game['eta']:g}, τ = {game['tau']:g} s, Γ = {game['gamma']:g}, "
             f"α = {game['alpha']:g}, N_P = {game['n_guardians']}, N_T = {game['n_intruders']}, "
             f"{report['episodes']} episodes per cell (seeds {report['seed']} … "
             f"{report['seed'] + report['episodes'] - 1}, the same in every cell), "
             f"{report['seconds']:.1f} s on {report['workers']} worker(s).",
             "",
             "## Mean J_G (95 % normal interval); best response of the intruders in bold", "",
             "| guardians \\ intruders | " + " | ".join(intruders) + " | best response |",
             "|---" * (len(intruders) + 2) + "|"]
    for g in guardians:
        row = [f"**{_pm(cells[g][i]['j_g'])}**" if i in responses[g]["ties"]
               else _pm(cells[g][i]["j_g"]) for i in intruders]
        lines.append(f"| {g} | " + " | ".join(row) + f" | {'/'.join(responses[g]['ties'])} |")
    lines += ["", "Best responses (J_G(runner-up) − J_G(best), paired over the same seeds):", ""]
    for g in guardians:
        r = responses[g]
        margin = ("" if r["margin"] is None else
                  f"; margin over {r['runner_up']}: {_fmt(r['margin']['mean'])} "
                  f"[{_fmt(r['margin']['ci'][0])}, {_fmt(r['margin']['ci'][1])}]")
        lines.append(f"- {g}: {'/'.join(r['ties'])} (J_G = {_fmt(r['j_g'])}){margin}")
    lines += ["", f"Guardians' security strategy (largest worst case): "
              f"**{report['security_strategy']}**.", ""]
    for name, (label, _) in PROBABILITIES.items():
        lines += [f"## {label} per intruder (95 % Wilson interval)", "",
                  "| guardians \\ intruders | " + " | ".join(intruders) + " |",
                  "|---" * (len(intruders) + 1) + "|"]
        for g in guardians:
            row = []
            for i in intruders:
                p = cells[g][i]["probabilities"][name]
                row.append(f"{_fmt(p['estimate'])} [{_fmt(p['ci'][0])}, {_fmt(p['ci'][1])}]")
            lines.append(f"| {g} | " + " | ".join(row) + " |")
        lines.append("")
    lines += ["Wilson intervals count every intruder as a trial (n = episodes·N_T); the intruders "
              "of one episode are correlated, so these intervals are optimistic.", ""]
    return "\n".join(lines)


def jg_csv(report: dict[str, Any]) -> str:
    """Rows: guardian strategies; per intruder strategy its mean J_G, CI low, CI high."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    intruders = report["intruders"]
    writer.writerow(["guardians", *(f"{i}{s}" for i in intruders
                                    for s in ("", "_ci_low", "_ci_high")), "best_response"])
    for g in report["guardians"]:
        values = []
        for i in intruders:
            j_g = report["cells"][g][i]["j_g"]
            values += [repr(j_g["mean"]), repr(j_g["ci"][0]), repr(j_g["ci"][1])]
        writer.writerow([g, *values, "/".join(report["best_responses"][g]["ties"])])
    return buffer.getvalue()


def probabilities_csv(report: dict[str, Any]) -> str:
    """One row per (guardian, intruder, quantity): successes, trials, estimate, Wilson CI."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["guardians", "intruders", "quantity", "successes", "trials", "estimate",
                     "ci_low", "ci_high"])
    for g in report["guardians"]:
        for i in report["intruders"]:
            for name, p in report["cells"][g][i]["probabilities"].items():
                writer.writerow([g, i, name, p["successes"], p["trials"], repr(p["estimate"]),
                                 repr(p["ci"][0]), repr(p["ci"][1])])
    return buffer.getvalue()


def plot_heatmap(report: dict[str, Any], path: Path) -> Path:
    """Heat map of mean J_G (rows: guardians, columns: intruders), best responses framed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm
    from matplotlib.patches import Rectangle

    guardians, intruders = report["guardians"], report["intruders"]
    cells = report["cells"]
    mean = np.array([[cells[g][i]["j_g"]["mean"] for i in intruders] for g in guardians])
    fig, ax = plt.subplots(figsize=(1.9 * len(intruders) + 3.2, 0.75 * len(guardians) + 2.0))
    low, high = np.nanmin(mean), np.nanmax(mean)
    # Red: the intruders win (J_G < 0), green: the guardians do; white at J_G = 0 when the
    # matrix has both signs.
    norm = TwoSlopeNorm(0.0, low, high) if low < 0 < high else None
    image = ax.imshow(mean, cmap="RdYlGn", norm=norm, aspect="auto")
    for r, g in enumerate(guardians):
        for c, i in enumerate(intruders):
            value = mean[r, c]
            dark = high > low and abs(value - (low + high) / 2) > 0.35 * (high - low)
            ax.text(c, r, _pm(cells[g][i]["j_g"]).replace(" ± ", "\n± "), ha="center",
                    va="center", fontsize=8, color="white" if dark else "black")
            if i in report["best_responses"][g]["ties"]:
                ax.add_patch(Rectangle((c - 0.48, r - 0.48), 0.96, 0.96, fill=False, lw=2.5,
                                       edgecolor="black"))
    ax.set_xticks(range(len(intruders)), intruders)
    ax.set_yticks(range(len(guardians)), guardians)
    ax.set_xlabel("intruder strategy (framed: best response)")
    ax.set_ylabel("guardian strategy")
    game = report["game"]
    ax.set_title(f"J_G, η = {game['eta']:g}, τ = {game['tau']:g} s, Γ = {game['gamma']:g}, "
                 f"N_P = {game['n_guardians']}, N_T = {game['n_intruders']}", fontsize=10)
    fig.colorbar(image, ax=ax, label="mean J_G (guardians' payoff)")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)
    plt.close(fig)
    return path


# -------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-payoff-matrix",
                                     description=__doc__.split("\n\n")[0])
    game = parser.add_mutually_exclusive_group()
    game.add_argument("--preset", choices=sorted(PAYOFF_PRESETS),
                      help=f"η of PAYOFF_PRESETS (default {DEFAULT_PRESET})")
    game.add_argument("--eta", type=float, help="η, the cost of a capture to the intruders")
    parser.add_argument("--tau", type=float, default=math.inf,
                        help="τ of V_int (6.2), s; 'inf' (default) gives V_int ≡ 1")
    parser.add_argument("--guardians", nargs="+", default=list(DEFAULT_GUARDIANS),
                        help="guardian strategies, e.g. Static 'RandomSwarming:k_r=0.3'")
    parser.add_argument("--intruders", nargs="+", choices=INTRUDER_STRATEGIES,
                        default=list(INTRUDER_STRATEGIES), help="intruder strategies")
    parser.add_argument("--n-intruders", type=int, default=3, help="N_T (default 3)")
    parser.add_argument("--gamma", type=float, default=0.9, help="Γ of (5.2) (default 0.9)")
    parser.add_argument("--alpha", type=float, default=0.5, help="α of (5.2) (default 0.5)")
    parser.add_argument("--np", dest="n_guardians", type=int,
                        help="N_P (default 10; --quick: 4)")
    parser.add_argument("--episodes", type=int, help="episodes per cell (default 200; --quick: 6)")
    parser.add_argument("--chunk", type=int, help="episodes per batch (default 100; --quick: 3)")
    parser.add_argument("--workers", type=int, help="worker processes (default: usable cores)")
    add_ray_argument(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: shortened episodes, N_P 4, 6 episodes per cell")
    parser.add_argument("--no-plot", action="store_true", help="skip the heat map")
    args = parser.parse_args(argv)
    for name, default in DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, QUICK[name] if args.quick else default)
    args.workers = default_workers() if args.workers is None else args.workers
    if args.eta is None:
        args.preset = args.preset or DEFAULT_PRESET
        args.eta = PAYOFF_PRESETS[args.preset]["eta"]
    for name in ("n_guardians", "episodes", "chunk", "workers", "n_intruders"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")
    if not (args.eta >= 0 and math.isfinite(args.eta)):
        parser.error("--eta must be finite and >= 0")
    if not args.tau > 0:
        parser.error("--tau must be > 0 ('inf' allowed)")
    for option in ("guardians", "intruders"):
        values = getattr(args, option)
        if len(set(values)) != len(values):
            parser.error(f"--{option} lists a strategy twice")
    try:
        for spec in args.guardians:
            make_policy(spec)
    except (ValueError, TypeError) as err:
        parser.error(f"--guardians: {err}")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run every (guardian × intruder) cell, print one line per cell, write the result files."""
    args = parse_args(argv)
    if not args.no_plot:  # the heat map, drawn after every cell
        require_extra("matplotlib", "plot", "mozzie-payoff-matrix", "pass --no-plot")
    env = dict(QUICK_ENV) if args.quick else {}
    base = base_config(args.gamma, args.alpha, args.n_guardians, args.n_intruders, args.eta,
                       args.tau, env)
    cells = {(g, i): (make_config(base, g, i), make_policy(g))
             for g in args.guardians for i in args.intruders}
    out = args.out / "payoff_matrix"
    stem = run_stem(args.preset, args.eta, args.tau, args.quick)
    print(f"payoff matrix {stem}: {len(args.guardians)} × {len(args.intruders)} cells × "
          f"{args.episodes} episodes, "
          f"{f'Ray ({args.ray})' if args.ray else f'{args.workers} workers'}, results in {out}")

    def progress(key: tuple[str, str], records: dict[str, np.ndarray]) -> None:
        j_g = mean_interval(guardian_payoff(records))
        print(f"  {key[0]} vs {key[1]}: J_G = {_pm(j_g)}", flush=True)

    start = time.perf_counter()
    with open_executor(args.workers, args.ray) as executor:
        records = run_cells(cells, args.episodes, args.seed, args.chunk, args.workers, progress,
                            executor)
    seconds = time.perf_counter() - start
    summaries = {key: summarise_cell(rec) for key, rec in records.items()}
    responses = best_responses(summaries, args.guardians, args.intruders)
    report = {
        "script": "mozzie_eval.figures.payoff_matrix",
        "version": mozzie_envs.__version__,
        "game": {"preset": args.preset, "eta": args.eta, "tau": args.tau, "gamma": args.gamma,
                 "alpha": args.alpha, "n_guardians": args.n_guardians,
                 "n_intruders": args.n_intruders, "env": env},
        "guardians": list(args.guardians),
        "intruders": list(args.intruders),
        "episodes": args.episodes, "seed": args.seed, "chunk": args.chunk,
        "workers": args.workers, "ray": args.ray, "quick": args.quick, "seconds": seconds,
        "statistics": {"j_g": "mean ± 1.96·s/√n, normal approximation, sample SD (ddof 1)",
                       "probabilities": "per intruder, n = episodes·N_T, 95 % Wilson interval"},
        "best_responses": responses,
        "security_strategy": security_strategy(responses),
        "matrix": jg_matrix(summaries, args.guardians, args.intruders),
        "cells": {g: {i: {**summaries[g, i], "policy": repr(cells[g, i][1]),
                          "config": cells[g, i][0].to_dict()}
                      for i in args.intruders} for g in args.guardians},
    }
    paths = {"md": write_text_atomic(out / f"{stem}.md", markdown_report(report)),
             "jg_csv": write_text_atomic(out / f"{stem}_jg.csv", jg_csv(report)),
             "probabilities_csv": write_text_atomic(out / f"{stem}_probabilities.csv",
                                                    probabilities_csv(report)),
             "json": write_json_atomic(out / f"{stem}.json", report)}
    if not args.no_plot:
        paths["png"] = plot_heatmap(report, out / f"{stem}.png")
    for g in args.guardians:
        r = responses[g]
        print(f"best response to {g}: {'/'.join(r['ties'])} (J_G = {_fmt(r['j_g'])})")
    print(f"security strategy: {report['security_strategy']}; {seconds:.1f} s; wrote "
          + ", ".join(str(p) for p in paths.values()))
    return {"paths": paths, "report": report, "records": records}


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
