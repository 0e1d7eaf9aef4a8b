"""Chapters 5–6's rows of the fidelity report: the capture conditions, v0 and Γ′, swarming
(Figs. 5.3, 5.7, 5.9, 5.11) and the §6.2.3 game."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.figures.fidelity_core import (
    GUARDIANS_CODE,
    Claim,
    Context,
    _key,
    _policy_id,
    approx_proportion,
    code_version,
    exact_proportion,
    fmt_prop,
    non_decreasing,
    verdict,
)

# Chapter 5: capture conditions ------------------------------------------------------------
#: The (α, Γ) points of the capture-region claims; Table 5.2's α = 0.5 and the map's α = 0.3.
R1_POINTS = ((0.5, 0.5), (0.5, 0.9), (0.3, 0.9))  # Γ < 1: Prop. 5.1
R3_POINTS = ((0.5, 4.4), (0.3, 3.2))  # Γ > 2/(1 − α): Cor. 5.1
R2_POINTS = ((0.5, 2.0), (0.5, 3.0), (0.3, 2.0))  # (5.8) holds: Cor. 5.2
STATIC_NP = 10
MAX_CIRCLING_NP = 40


def _map_cell(ctx: Context, policy: str, alpha: float, gamma: float) -> dict[str, Any]:
    """A point of :mod:`mozzie_eval.figures.capture_regions` (its short-episode protocol)."""
    from mozzie_eval.figures import capture_regions as cr

    point = next(p for p in cr.simulation_points([alpha], [gamma], STATIC_NP, MAX_CIRCLING_NP)
                 if p["policy"] == policy)
    if not point["simulated"]:
        return {"required_np": point["required_np"], "simulated": False}
    config, pol = cr.point_setup(point, cr.ENV)
    return {**ctx.p_cap(config, pol, ctx.budget.map_trials), "n_guardians": point["n_guardians"],
            "required_np": point["required_np"], "simulated": True}


def _label(alpha: float, gamma: float) -> str:
    return f"α={alpha:g} Γ={gamma:g}"


def measure_prop_5_1(ctx: Context) -> dict[str, Any]:
    """Static ring at Γ < 1."""
    return {_label(a, g): {**_map_cell(ctx, "Static", a, g),
                           "closed_form": bool(analysis.static_never_captures(
                               2.7, *_never_args(a, g)))} for a, g in R1_POINTS}


def _never_args(alpha: float, gamma: float) -> tuple[float, float, float]:
    """(v_T, ρ_s, ρ_p) of (Γ, α) with Table 5.1's guardians, for Prop. 5.1's (5.1)."""
    v_t, rho_p = analysis.speed_from_nondimensional(gamma, alpha)
    return float(v_t), 1.0, float(rho_p)


def judge_prop_5_1(data: dict[str, Any]) -> dict[str, Any]:
    props = {k: v["p_cap"] for k, v in data.items()}
    held, why = exact_proportion(props, 0.0)
    if not all(v["closed_form"] for v in data.values()):
        held, why = False, "(5.1) does not hold at every point: " + why
    return verdict(_joined(props), _intervals(props), held, why)


def measure_cor_5_1(ctx: Context) -> dict[str, Any]:
    return {_label(a, g): {**_map_cell(ctx, "Static", a, g),
                           "closed_form": bool(analysis.static_guaranteed(g, a))}
            for a, g in R3_POINTS}


def judge_cor_5_1(data: dict[str, Any]) -> dict[str, Any]:
    props = {k: v["cap_given_enctr"] for k, v in data.items()}
    held, why = exact_proportion(props, 1.0)
    if not all(v["closed_form"] for v in data.values()):
        held, why = False, "(5.7) does not hold at every point"
    return verdict(_joined(props), _intervals(props), held, why)


def measure_cor_5_2(ctx: Context) -> dict[str, Any]:
    return {_label(a, g): {**_map_cell(ctx, "Circling", a, g),
                           "closed_form": bool(analysis.circling_guaranteed(g, a))}
            for a, g in R2_POINTS}


def judge_cor_5_2(data: dict[str, Any]) -> dict[str, Any]:
    sim = {k: v for k, v in data.items() if v["simulated"]}
    props = {f"{k} N_P={v['n_guardians']}": v["p_cap"] for k, v in sim.items()}
    held, why = exact_proportion(props, 1.0)
    if not all(v["closed_form"] for v in data.values()) or len(sim) < len(data):
        held, why = False, "(5.8) or the A.2 count fails at a point meant to satisfy it"
    return verdict(_joined(props), _intervals(props), held, why)


def measure_fig_5_3(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import capture_regions as cr

    alpha = np.linspace(0.02, 0.98, 49)
    gamma = np.linspace(0.2, 10.0, 99)
    regions = cr.region_map(alpha, gamma)
    bounds = cr.boundaries(alpha)
    return {"R1_meets_R2": bool((regions["R1"] & (regions["R2"] | regions["R3"])).any()),
            "d2_min": float(bounds["d2"].min()),
            "d2_below_d3": bool((bounds["d2"] < bounds["d3"]).all()),
            "prop_5_1": measure_prop_5_1(ctx), "cor_5_1": measure_cor_5_1(ctx),
            "cor_5_2": measure_cor_5_2(ctx)}


def judge_fig_5_3(data: dict[str, Any]) -> dict[str, Any]:
    parts = {"R1 static never": judge_prop_5_1(data["prop_5_1"]),
             "R3 static always": judge_cor_5_1(data["cor_5_1"]),
             "R2 circling always": judge_cor_5_2(data["cor_5_2"])}
    reasons = [f"{k}: {v['reason']}" for k, v in parts.items() if not v["held"]]
    if data["R1_meets_R2"] or not data["d2_below_d3"] or data["d2_min"] <= 1.0:
        reasons.append("closed-form regions not ordered 1 < ∂2 < ∂3")
    measured = (f"∂2 ≥ {data['d2_min']:.3f} > 1, ∂2 < ∂3: {data['d2_below_d3']}; "
                f"simulated points agreeing: "
                f"{sum(v['held'] for v in parts.values())}/{len(parts)} groups")
    return verdict(measured, None, not reasons, "; ".join(reasons))


# Chapter 5: v0 and Γ′ ---------------------------------------------------------------------
def measure_v0(ctx: Context) -> dict[str, Any]:
    """(5.6) against the configuration's v0, and capture among the aligned encounters of the
    static (R3), circling (R2) and random-swarming (Γ = 0.9, K_r = 0.3) cells."""
    from mozzie_eval.figures import guardians_sweep as gs

    config = gs.make_config("random", 0.9, 0.5, 10, {})
    cells = {**{f"Static {_label(a, g)}": _map_cell(ctx, "Static", a, g) for a, g in R3_POINTS},
             **{f"Circling {_label(a, g)}": _map_cell(ctx, "Circling", a, g)
                for a, g in R2_POINTS},
             "RandomSwarming K_r=0.3 Γ=0.9": ctx.p_cap(config, gs.make_policy("random", 0.3))}
    aligned = {k: v["cap_given_aligned"] for k, v in cells.items() if "cap_given_aligned" in v}
    return {"config_v0": config.v0, "formula": float(analysis.v0(config.gamma, config.alpha,
                                                                 config.intruder_speed)),
            "certified": float(analysis.certified_relative_speed(
                config.certificate_gain, config.rho_s, config.rho_p)),
            "aligned": aligned}


def judge_v0(data: dict[str, Any]) -> dict[str, Any]:
    from mozzie_eval.common.sweep import Proportion

    aligned = data["aligned"]
    pooled = vars(Proportion.of(sum(p["successes"] for p in aligned.values()),
                                sum(p["trials"] for p in aligned.values())))
    held, why = exact_proportion(aligned, 1.0)
    if not math.isclose(data["config_v0"], data["formula"], rel_tol=1e-9):
        held, why = False, f"config v0 {data['config_v0']:.4g} ≠ (5.6) {data['formula']:.4g}"
    text, ci = fmt_prop(pooled)
    return verdict(f"v0 = {data['config_v0']:.3f} m/s at Table 5.2 (certified by c: "
                   f"{data['certified']:.3f}); P(capture | ‖v_T/P‖ ≤ v0) = {text} over "
                   f"{len(aligned)} cells", ci, held, why)


#: §5.4.3's testbed: ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, τ = 0.17 s; a static guardian met head-on.
TESTBED = {"accel_limit": 6.0, "rho_s": 0.6, "rho_p": 0.4, "latency": 0.17}


def testbed_config(intruder_speed: float, dt: float, latency: float | None = None
                   ) -> GuardiansConfig:
    """One static guardian at O, the intruder through it ("hold" capture, Definition 5.1)."""
    env = {**TESTBED, **({} if latency is None else {"latency": latency})}
    return GuardiansConfig(n_guardians=1, intruder_speed=intruder_speed, dt=dt, capture="hold",
                           hold_time=2.0, guardian_init={"positions": [[0.0, 0.0]]},
                           intruder_azimuth=1.0, warmup=3.0, arrival_spread=0.0,
                           intruder_distance=3.0, **env)


def critical_speed(dt: float, latency: float | None = None, lo: float = 1.5, hi: float = 4.0,
                   tol: float = 2e-3) -> float:
    """The fastest intruder the project's static guardian (``Static``, pursuit law (5.5)) still
    captures on the testbed, bisected to ``tol`` m/s."""
    from mozzie_baselines.guardians import Static
    from mozzie_eval.common.sweep import play_chunk

    def holds(v_t: float) -> bool:
        frozen, _, _ = play_chunk(testbed_config(v_t, dt, latency), Static(), 0, 1, 0, 1)
        return bool(frozen["captured"][0, 0])

    if not holds(lo) or holds(hi):
        raise RuntimeError(f"the threshold is not bracketed by [{lo}, {hi}] m/s")
    while hi - lo > tol:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return (lo + hi) / 2


def measure_gamma_prime(ctx: Context) -> dict[str, Any]:
    dt = ctx.budget.bisect_dt
    u, rs, rp, tau = (TESTBED[k] for k in ("accel_limit", "rho_s", "rho_p", "latency"))
    analytic, _ = analysis.speed_from_nondimensional(1.0, rp / rs, u, rs, latency=tau)
    sim = critical_speed(dt)
    no_delay = critical_speed(dt, latency=0.0)
    g = float(analysis.gamma(u, rs, rp, sim))
    return {"dt": dt, "v_crit_sim": sim, "v_crit_analytic": float(analytic),
            "gamma_at_sim": g, "gamma_prime_at_sim": float(analysis.gamma_prime(g, u, tau, sim)),
            "v_crit_no_delay": no_delay,
            "gamma_no_delay": float(analysis.gamma(u, rs, rp, no_delay))}


#: A Γ′ at the simulated threshold within this of 1 holds "Γ′ = 0.99 is close to 1".
GAMMA_PRIME_TOL = 0.05


def judge_gamma_prime(data: dict[str, Any]) -> dict[str, Any]:
    gp = data["gamma_prime_at_sim"]
    held = abs(gp - 1.0) <= GAMMA_PRIME_TOL
    measured = (f"v_T,crit {data['v_crit_sim']:.3f} m/s simulated (Γ = {data['gamma_at_sim']:.2f},"
                f" Γ′ = {gp:.3f}) vs {data['v_crit_analytic']:.3f} from Γ′ = 1; without delay "
                f"{data['v_crit_no_delay']:.3f} (Γ = {data['gamma_no_delay']:.2f})")
    return verdict(measured, f"bisection ±0.001 m/s at dt = {data['dt']:g} s", held,
                   f"Γ′ at the simulated threshold is {gp:.3f}, not within "
                   f"{GAMMA_PRIME_TOL} of 1")


# Chapter 5: swarming ----------------------------------------------------------------------
SPEED_KR = (0.1, 0.5, 0.9)


def measure_fig_5_7(ctx: Context) -> dict[str, Any]:
    from mozzie_baselines.guardians import speed_maximising_w as table_w
    from mozzie_eval.figures import swarm_speed as ss

    b = ctx.budget
    out = {}
    for k_r in SPEED_KR:
        speeds = []
        for w in b.speed_w:
            key = _key("speed", k_r, w, b.speed_envs, b.speed_settle, b.speed_measure,
                       ctx.seed, GuardiansConfig().to_dict(),
                       code_version(GUARDIANS_CODE + ("mozzie_eval.figures.swarm_speed",)))
            speeds.append(ctx.cache.get_or_run(key, lambda k=k_r, w=w: ss.mean_swarm_speed(
                k, w, b.speed_envs, b.speed_settle, b.speed_measure, ctx.seed)))
        best = ss.speed_maximising_w(b.speed_w, [s["mean_speed"] for s in speeds])
        out[f"{k_r:g}"] = {"curve": speeds, "best": best, "table_w": table_w(k_r)}
    return out


def judge_fig_5_7(data: dict[str, Any]) -> dict[str, Any]:
    edge = [k for k, v in data.items() if v["best"]["at_edge"]]
    peaks = [v["best"]["speed"] for v in data.values()]
    ok, why = non_decreasing([f"K_r={k}" for k in data], peaks)
    reasons = ([f"maximum at the W grid's edge for K_r = {', '.join(edge)}"] if edge else []) + (
        [] if ok else [f"peak speed {why}"])
    measured = "; ".join(f"K_r={k}: W* = {v['best']['w']:.2f} rad/√s (v̄ {v['best']['speed']:.3f}"
                         f" m/s; baselines use {v['table_w']:.2f})" for k, v in data.items())
    return verdict(measured, None, not reasons, "; ".join(reasons))


FIG_5_9_GAMMA = (0.9, 0.7, 0.5)  # in the order of falling Γ
FIG_5_9_NP = (6, 10, 14)
#: The cells §5.3.5 claims P_cap = 1.0 in: "for Γ greater than 0.7" at N_P = 10 and "for
#: N_P > 10" at Γ = 0.7. Both are strict, and they meet at (Γ = 0.7, N_P = 10): were that cell
#: 1.0 the text would say N_P ≥ 10, so it is the boundary, measured and shown, not claimed.
FIG_5_11_CELLS = ((0.8, 10), (0.9, 10), (0.7, 12), (0.7, 14))
FIG_5_11_BOUNDARY = (0.7, 10)
#: Warm-up (earliest arrival, s) of the Fig. 5.9 / 5.11 cells. Both figures are steady-state
#: results (docs/model.md); the environment's 10 s leaves the crystallised lattice (K_r = 0) still
#: ringing down from the disc start: its mean guardian speed is 0.088 m/s at 10 s, 0.013 at 20 s,
#: 0.002 at 30 s (decay time ≈ 5 s; 100 swarms, N_P = 10). At 10 s velocity alignment (Γ = 0.7,
#: N_P = 10) missed 5 of 4000 intruders, all arriving within 1.6 s of the warm-up, which a longer
#: warm-up (same draws) captures: 4000/4000 at 20 s and at 30 s. Random swarming (K_r = 0.3,
#: Γ = 0.9) gives 0.550 [0.528, 0.572] at 10 s, 0.558 at 20 s, 0.560 [0.538, 0.582] at 50 s
#: (2000 trials each). 20 s rather than 30 s keeps Fig. 5.9's 50 cells affordable (episodes of
#: about 38 s instead of 48 s).
STEADY_WARMUP = 20.0


def _sweep_cell(ctx: Context, strategy: str, k_r: float, gamma: float, n_p: int
                ) -> dict[str, Any]:
    """A cell of :mod:`mozzie_eval.figures.guardians_sweep`: the environment's defaults, in steady
    state
    (warm-up :data:`STEADY_WARMUP`)."""
    from mozzie_eval.figures import guardians_sweep as gs

    config = gs.make_config(strategy, gamma, 0.5, n_p, {"warmup": STEADY_WARMUP})
    return ctx.p_cap(config, gs.make_policy(strategy, k_r))


def _curves(ctx: Context, cells: Sequence[tuple[float, int]]) -> dict[str, Any]:
    kr = ctx.budget.kr
    return {"kr": list(kr), "curves": {f"Γ={g:g} N_P={n}": [
        _sweep_cell(ctx, "random", k, g, n)["p_cap"] for k in kr] for g, n in cells}}


def measure_fig_5_9_kr0(ctx: Context) -> dict[str, Any]:
    return {f"Γ={g:g} N_P=10": _sweep_cell(ctx, "random", 0.0, g, 10)["p_cap"]
            for g in FIG_5_9_GAMMA}


def judge_fig_5_9_kr0(data: dict[str, Any]) -> dict[str, Any]:
    held, why = approx_proportion(data, 0.0)
    return verdict(_joined(data), _intervals(data), held, why)


def measure_fig_5_9a(ctx: Context) -> dict[str, Any]:
    return _curves(ctx, [(g, 10) for g in FIG_5_9_GAMMA])


def measure_fig_5_9b(ctx: Context) -> dict[str, Any]:
    return _curves(ctx, [(0.9, n) for n in FIG_5_9_NP])


#: Parametric-bootstrap resamples behind an optimum's interval, and the share of them in which
#: the optimum must move the claimed way for the motion to count as resolved (one-sided 95 %).
OPTIMUM_DRAWS = 4000
RESOLVED = 0.95


def optimum_location(grid: Sequence[float], estimates: Sequence[float]) -> float:
    """K_r* of a P_cap curve: the vertex of the parabola through the best grid point and its two
    neighbours (kept within them), or the grid point itself at an edge or on a flat top.

    The grid's argmax snaps to 0.1 and on a flat top follows one cell's noise; the three-point
    vertex is the usual sub-grid estimate of a peak's position.
    """
    p = np.asarray(estimates, float)
    i = int(np.argmax(p))
    if i in (0, len(p) - 1):
        return float(grid[i])
    curvature = p[i - 1] - 2 * p[i] + p[i + 1]
    if curvature >= 0:  # three equal values: no peak to interpolate
        return float(grid[i])
    offset = float(np.clip(0.5 * (p[i - 1] - p[i + 1]) / curvature, -1.0, 1.0))
    step = grid[i + 1] - grid[i] if offset > 0 else grid[i] - grid[i - 1]
    return float(grid[i] + offset * step)


def optimum_draws(grid: Sequence[float], props: Sequence[dict[str, Any]], draws: int,
                  rng: np.random.Generator) -> np.ndarray:
    """K_r* of ``draws`` parametric-bootstrap curves (each cell's count redrawn binomially)."""
    n = np.array([p["trials"] for p in props])
    k = rng.binomial(n, np.array([p["successes"] for p in props]) / np.maximum(n, 1),
                     size=(draws, len(props)))
    return np.array([optimum_location(grid, row / np.maximum(n, 1)) for row in k])


def plateau(grid: Sequence[float], props: Sequence[dict[str, Any]]) -> tuple[float, float]:
    """The K_r range whose intervals reach the best cell's interval (flat within intervals)."""
    best = props[int(np.argmax([p["estimate"] for p in props]))]
    near = [k for k, p in zip(grid, props, strict=True) if p["ci"][1] >= best["ci"][0]]
    return min(near), max(near)


def judge_optimum_moves(data: dict[str, Any]) -> dict[str, Any]:
    """Fig. 5.9: on every curve the best P_cap beats K_r = 0 beyond the intervals (randomness
    helps), and the optimum K_r* (:func:`optimum_location`) moves the claimed way along the
    curves' order (falling Γ, or growing N_P): non-decreasing point estimates, and the last
    above the first in at least :data:`RESOLVED` of the bootstrap resamples.

    An optimum at the grid's top is allowed: (5.17) bounds K_r < 1, and §5.3.4 advises K_r ≈ 1
    against fast intruders. The motion must be resolved, not only ordered, because on flat tops
    the point estimates order themselves by chance; an unresolved motion is not held, with the
    optima's intervals and each curve's flat range as the reason.
    """
    kr, curves = data["kr"], data["curves"]
    rng = np.random.default_rng(0)  # the verdict is a function of the cached counts
    names = list(curves)
    best = {n: optimum_location(kr, [p["estimate"] for p in curves[n]]) for n in names}
    boot = {n: optimum_draws(kr, curves[n], OPTIMUM_DRAWS, rng) for n in names}
    ci = {n: np.percentile(boot[n], [2.5, 97.5]) for n in names}
    reasons = []
    for name, props in curves.items():
        top = props[int(np.argmax([p["estimate"] for p in props]))]
        if top["ci"][0] <= props[0]["ci"][1]:
            reasons.append(f"{name}: best P_cap {top['estimate']:.2f} not above K_r = "
                           f"{kr[0]:g} beyond the intervals")
    ok, why = non_decreasing(names, [round(best[n], 3) for n in names])
    share = float(np.mean(boot[names[-1]] > boot[names[0]]))
    if not ok or share < RESOLVED:
        flat = "; ".join("{}: K_r {:g}–{:g}".format(n, *plateau(kr, curves[n])) for n in names)
        reasons.append(
            ("" if ok else f"optimal K_r {why}; ")
            + f"not resolved at {curves[names[0]][0]['trials']} trials per cell: K_r* of "
            f"{names[-1]} is above that of {names[0]} in {share:.0%} of the bootstrap resamples "
            f"(needs {RESOLVED:.0%}); the curves are flat within their intervals over {flat}")
    measured = "; ".join(
        f"{n}: K_r* = {best[n]:.2f} [{ci[n][0]:.2f}, {ci[n][1]:.2f}], P_cap max "
        f"{max(p['estimate'] for p in curves[n]):.2f} (K_r=0: {curves[n][0]['estimate']:.2f})"
        for n in names) + f"; P(K_r* {names[-1]} > {names[0]}) = {share:.2f}"
    return verdict(measured, None, not reasons, "; ".join(reasons))


def measure_fig_5_11(ctx: Context) -> dict[str, Any]:
    claimed = {f"Γ={g:g} N_P={n}": _sweep_cell(ctx, "alignment", 0.0, g, n)["p_cap"]
               for g, n in FIG_5_11_CELLS}
    g, n = FIG_5_11_BOUNDARY
    return {"claimed": claimed,
            "boundary": {f"Γ={g:g} N_P={n}": _sweep_cell(ctx, "alignment", 0.0, g, n)["p_cap"]}}


def judge_fig_5_11(data: dict[str, Any]) -> dict[str, Any]:
    """Exact: every trial of every claimed cell. The text gives no trial count for Fig. 5.11 to
    weigh a rare miss against, and the misses seen at the 10 s warm-up were a swarm not yet in
    steady state (:data:`STEADY_WARMUP`), not a rare failure of the strategy."""
    held, why = exact_proportion(data["claimed"], 1.0)
    boundary = "; ".join(f"{k} (boundary, not claimed): {fmt_prop(p)[0]}"
                         for k, p in data["boundary"].items())
    return verdict(_joined(data["claimed"]) + "; " + boundary, _intervals(data["claimed"]),
                   held, why)


# Chapter 6 --------------------------------------------------------------------------------
GAME_INTRUDERS = ("random", "grouped", "adaptive")


def measure_game(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import payoff_matrix as pm

    episodes = ctx.budget.game_episodes
    if ctx.budget.name == "quick":
        n_p, env = pm.QUICK["n_guardians"], dict(pm.QUICK_ENV)
    else:
        n_p, env = pm.DEFAULTS["n_guardians"], {}
    base = pm.base_config(0.9, 0.5, n_p, 3, pm.PAYOFF_PRESETS[pm.DEFAULT_PRESET]["eta"],
                          math.inf, env)
    cells = {(g, i): (pm.make_config(base, g, i), pm.make_policy(g))
             for g in pm.DEFAULT_GUARDIANS for i in GAME_INTRUDERS}
    chunk = min(episodes, pm.DEFAULTS["chunk"])
    summaries = {}
    for (g, i), (config, policy) in cells.items():
        key = _key("game", config.to_dict(), _policy_id(policy), episodes, ctx.seed, chunk,
                   code_version(GUARDIANS_CODE + ("mozzie_eval.figures.payoff_matrix",)))
        cell = ctx.cache.get_or_run(key, lambda c={(g, i): cells[g, i]}: (
            pm.summarise_cell(pm.run_cells(c, episodes, ctx.seed, chunk, ctx.workers)
                              [next(iter(c))])))
        summaries[g, i] = {**cell, "episode_j_g": np.asarray(cell["episode_j_g"], float)}
    responses = pm.best_responses(summaries, pm.DEFAULT_GUARDIANS, GAME_INTRUDERS)
    gain = {g: pm.mean_interval(np.asarray(summaries[g, "random"]["episode_j_g"])
                                - np.asarray(summaries[g, "grouped"]["episode_j_g"]))
            for g in pm.DEFAULT_GUARDIANS}
    return {"n_guardians": n_p, "episodes": episodes,
            "best_response": {g: r["intruder"] for g, r in responses.items()},
            "grouping_gain": gain}


def judge_game(data: dict[str, Any]) -> dict[str, Any]:
    gain = data["grouping_gain"]
    bad = [g for g, d in gain.items() if not d["mean"] > 0]
    measured = "; ".join(f"{g}: {d['mean']:+.2f} (best response {data['best_response'][g]})"
                         for g, d in gain.items())
    interval = "; ".join(f"{g} [{d['ci'][0]:+.2f}, {d['ci'][1]:+.2f}]" for g, d in gain.items())
    return verdict(measured, interval, not bad,
                   "grouping does not raise J_I against " + ", ".join(bad))


def _joined(props: dict[str, dict[str, Any]]) -> str:
    return "; ".join(f"{k}: {fmt_prop(p)[0]}" for k, p in props.items())


def _intervals(props: dict[str, dict[str, Any]]) -> str:
    return "; ".join(f"{k}: {fmt_prop(p)[1]}" for k, p in props.items())


_G5 = GUARDIANS_CODE
CLAIMS: tuple[Claim, ...] = (
    Claim("prop5.1", "§5.2.1, Prop. 5.1 (5.1)",
          "Guardians at rest at close encounter never capture when Γ < 1 "
          f"(static ring, N_P = {STATIC_NP})",
          measure_prop_5_1, judge_prop_5_1, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("cor5.1", "§5.2.1, Cor. 5.1 (5.7)",
          "A guardian at rest at close encounter captures every intruder that comes within ρ_p "
          "when Γ > 2/(1 − α)",
          measure_cor_5_1, judge_cor_5_1, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("cor5.2", "§5.2.2, Cor. 5.2 (5.8), App. A.2 (A.8)",
          "Guardians circling O at radius ρ_p, as many as (A.8) asks, capture every intruder "
          "where (5.8) holds",
          measure_cor_5_2, judge_cor_5_2, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("v0-5.6", "§5.2.2, Prop. 5.2 (5.6)",
          "v0 = v_T √(Γ(1 − α)/2); an intruder met with ‖v_T/P‖ ≤ v0 at close encounter is "
          "captured (static, circling and swarming guardians)",
          measure_v0, judge_v0, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.3", "§5.2, Fig. 5.3",
          "The capture regions: R1 (Γ < 1) static never captures, R3 ((5.7)) static always does, "
          "R2 ((5.8)) circling does; ∂1 < ∂2 < ∂3",
          measure_fig_5_3, judge_fig_5_3, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("gamma-prime-5.28", "§5.4.3 (5.28)",
          "With latency τ a static guardian needs Γ′ = Γ − 2ū_Pτ/v_T ≥ 1; on the testbed "
          "(ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, τ = 0.17 s) capture needed v_T < 2.6 m/s, Γ′ = 0.99",
          measure_gamma_prime, judge_gamma_prime, _G5),
    Claim("fig5.7", "§5.3.2, Fig. 5.7",
          "For every K_r an intensity W maximises the mean swarm speed, and K_r raises it",
          measure_fig_5_7, judge_fig_5_7, _G5 + ("mozzie_eval.figures.swarm_speed",)),
    Claim("fig5.9-kr0", "§5.3.3, Fig. 5.9-a",
          "Random swarming: P_cap ≈ 0 at K_r = 0 (crystallised formation) for Γ < 1 "
          "(Γ = 0.5, 0.7, 0.9; N_P = 10)",
          measure_fig_5_9_kr0, judge_fig_5_9_kr0, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.9a-optimum", "§5.3.3, Fig. 5.9-a",
          "P_cap is best at some K_r > 0 (the circled critical points), and the optimal K_r "
          "reduces with increasing Γ (Γ = 0.9, 0.7, 0.5; N_P = 10; steady state)",
          measure_fig_5_9a, judge_optimum_moves, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.9b-optimum", "§5.3.3, Fig. 5.9-b",
          "The optimal K_r increases with N_P (N_P = 6, 10, 14; Γ = 0.9; steady state)",
          measure_fig_5_9b, judge_optimum_moves, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.11", "§5.3.5, Fig. 5.11",
          "Velocity alignment with K_r = 0 always captures (P_cap = 1.0) \"for Γ greater than "
          "0.7\" at N_P = 10 (a), and \"for N_P > 10\" at Γ = 0.7 (b) (steady state)",
          measure_fig_5_11, judge_fig_5_11, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("sec6.2.3-grouping", "§6.2.3",
          "Grouping the intruders to arrive together (the naive team strategy) improves the "
          "intruders' payoff: J_G(random) − J_G(grouped) > 0 against every guardian strategy",
          measure_game, judge_game, _G5 + ("mozzie_eval.figures.payoff_matrix",)),
)
