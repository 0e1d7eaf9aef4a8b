"""Chapter 4's rows of the fidelity report: Figs. 4.6–4.7 and Table 4.2 (the pursuit laws)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from mozzie_eval.figures.fidelity_core import (
    PURSUIT_CODE,
    Claim,
    Context,
    smallest,
    verdict,
)

TEXT_LAWS = ("BioInspired", "PartialStability", "SlidingMode")  # u_A, u_B, u_C
NAIVE_LAWS = ("Naive1", "Naive2")  # u_D with μ* = 0.4, 0.7: the naive laws of Figs. 4.6-4.7
CHAPTER_4_LAWS = TEXT_LAWS + NAIVE_LAWS
#: Table 4.2's naive law. The text does not state its μ*, but u_D's radial command is the
#: constant μ* whatever the (noisy) measurements, so the table's commanded μ_max = 0.80 is μ*.
TABLE_NAIVE = "Naive0.8"
TABLE_NAIVE_MU = 0.8
TABLE_4_2_LAWS = TEXT_LAWS + (TABLE_NAIVE,)
_NAIVE_MU = {"Naive1": 0.4, "Naive2": 0.7, TABLE_NAIVE: TABLE_NAIVE_MU}  # μ* of each u_D row


def pursuit_law_specs() -> dict[str, tuple[type, dict[str, Any]]]:
    """The pursuit table's laws (:func:`mozzie_eval.figures.pursuit_table.law_specs`) and Table
    4.2's
    naive law (μ* = :data:`TABLE_NAIVE_MU`)."""
    from mozzie_baselines.pursuit import Naive
    from mozzie_eval.figures import pursuit_table as pt

    return {**pt.law_specs(), TABLE_NAIVE: (Naive, {"mu_star": TABLE_NAIVE_MU})}


def _pursuit_metrics(condition: str, metrics: Sequence[str],
                     laws: Sequence[str] = CHAPTER_4_LAWS,
                     dt: float | None = None) -> Callable[[Context], dict]:
    def measure(ctx: Context) -> dict[str, Any]:
        runs = {law: ctx.pursuit(condition, law, dt) for law in laws}
        return {"condition": condition, "dt": dt or ctx.budget.pursuit_dt,
                "metrics": {m: {law: runs[law][m] for law in laws} for m in metrics}}
    return measure


def initial_radial_command() -> float:
    """u_A's radial command μ_A at t = 0 of the Fig. 4.6 scenario (ideal): x3²/x1 + N'_r
    sat(x2/|v_cl| + 1) of (4.24) into (4.8), from the environment's first observation."""
    from mozzie_baselines.pursuit import BioInspired
    from mozzie_envs.pursuit.batch import PURSUER, PursuitBatch
    from mozzie_eval.figures import pursuit_table as pt

    obs = PursuitBatch(pt.base_config(), 1).reset(seed=0)[:, PURSUER]
    return float(BioInspired().acceleration(obs)[0, 0])


def measure_fig_4_6_naive(ctx: Context) -> dict[str, Any]:
    """Fig. 4.6's radial figures of all five laws, with T_cap and u_A's command at t = 0."""
    data = _pursuit_metrics("ideal", ("mu_max", "E_mu", "T_cap"))(ctx)
    return {**data, "mu_A_0": initial_radial_command()}


def judge_fig_4_6_naive(data: dict[str, Any]) -> dict[str, Any]:
    """The ordering of u_A against all five laws; where a naive law beats it, say why: its
    radial command is the constant μ* (μ_max = μ*, E_μ = μ*²·T_cap)."""
    row = _ordering_judge(("mu_max", "E_mu"), CHAPTER_4_LAWS)(data)
    if row["held"]:
        return row
    t = _means(data, "T_cap", CHAPTER_4_LAWS)
    notes = [f"{n} commands the constant μ* = {_NAIVE_MU[n]:g} (μ_max = μ*, E_μ = μ*²·T_cap = "
             f"{_NAIVE_MU[n] ** 2:g} × {t[n]:.3g} s) while u_A commands "
             f"{data['mu_A_0']:.3g} at t = 0 ((4.24): x3²/x1 + N'_r sat(x2/|v_cl| + 1)) and "
             f"captures sooner, at {t['BioInspired']:.3g} s; μ* < ū_T = 0.5, no robustness "
             f"is claimed for it (dt = {data['dt'] * 1e3:g} ms)"
             for n in NAIVE_LAWS if n in row["reason"]]
    return {**row, "reason": row["reason"] + " — " + "; ".join(notes)}


def judge_fig_4_7_etot(data: dict[str, Any]) -> dict[str, Any]:
    """u_A's E_tot against the five laws after the near miss; where a naive law spends less,
    split its E_tot into the constant radial μ*²·T and the normal part, beside its J."""
    row = _ordering_judge(("E_tot",), CHAPTER_4_LAWS)(data)
    if row["held"]:
        return row
    e_mu, e_tot, j = (_means(data, m, CHAPTER_4_LAWS) for m in ("E_mu", "E_tot", "J"))
    a = "BioInspired"
    notes = [f"{n}'s radial command is the constant μ* = {_NAIVE_MU[n]:g}: E_μ {e_mu[n]:.3f} "
             f"(μ*² × {data['horizon']:g} s) against u_A's {e_mu[a]:.3f}, normal "
             f"{e_tot[n] - e_mu[n]:.3f} against {e_tot[a] - e_mu[a]:.3f}; it tracks worse "
             f"(J {j[n]:.3g} against {j[a]:.3g}); μ* < ū_T = 0.5 (dt = {data['dt'] * 1e3:g} ms)"
             for n in NAIVE_LAWS if n in row["reason"]]
    return {**row, "reason": row["reason"] + " — " + "; ".join(notes)}


def measure_fig_4_7_etot(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import pursuit_table as pt

    data = _pursuit_metrics("near_miss", ("E_tot", "E_mu", "J"))(ctx)
    return {**data, "horizon": pt.NEAR_MISS_CHANGES["max_time"]}


def _means(data: dict[str, Any], metric: str, laws: Sequence[str]) -> dict[str, float]:
    return {law: data["metrics"][metric][law]["mean"] for law in laws}


def _ordering_judge(metrics: Sequence[str], laws: Sequence[str], best: str = "BioInspired",
                    largest: bool = False) -> Callable[[dict], dict]:
    def judge(data: dict[str, Any]) -> dict[str, Any]:
        held, reasons = True, []
        for m in metrics:
            ok, why = smallest(_means(data, m, laws), best, largest)
            held &= ok
            if not ok:
                reasons.append(f"{m}: {why}")
        measured = "; ".join(f"{m}: " + ", ".join(f"{law} {v:.3g}" for law, v in
                                                  _means(data, m, laws).items())
                             for m in metrics)
        ci = [data["metrics"][m][best]["ci"] for m in metrics]
        interval = None if any(c[0] is None or not math.isfinite(c[0]) for c in ci) else (
            "; ".join(f"{best} {m} [{c[0]:.3g}, {c[1]:.3g}]" for m, c in zip(metrics, ci,
                                                                            strict=True)))
        return verdict(measured, interval, held, "; ".join(reasons))
    return judge


TABLE_4_2_METRICS = ("mu_max", "U_max", "E_mu", "E_tot", "T_cap")


def measure_table_4_2(ctx: Context) -> dict[str, Any]:
    """Table 4.2's laws (its naive law μ* = 0.8) under the motor limit and the hovercraft's
    noise, and, as the control, under the motor limit alone at the noisy condition's 10 ms."""
    from mozzie_eval.figures import pursuit_table as pt

    noisy = _pursuit_metrics("saturated+noise", TABLE_4_2_METRICS, TABLE_4_2_LAWS)(ctx)
    return {**noisy, "without_noise": _pursuit_metrics("saturated", TABLE_4_2_METRICS,
                                                       TABLE_4_2_LAWS, pt.NOISE_DT)(ctx)}


#: Table 4.2's u_A row as the table prints it: (metric, laws compared, largest wins). There u_A's
#: μ_max 0.81 is not below the naive 0.80, so "the smallest acceleration" is μ_max against u_B,
#: u_C and U_max against all four.
TABLE_4_2_UA = (("mu_max", TEXT_LAWS, False), ("U_max", TABLE_4_2_LAWS, False),
                ("E_mu", TABLE_4_2_LAWS, False), ("E_tot", TABLE_4_2_LAWS, False),
                ("T_cap", TABLE_4_2_LAWS, True))


def _table_4_2_ua_verdict(data: dict[str, Any]) -> dict[str, Any]:
    rows = [_ordering_judge((m, ), laws, largest=largest)(data)
            for m, laws, largest in TABLE_4_2_UA]
    row = rows[0]
    for other in rows[1:]:
        row = _merge(row, other)
    return row


def judge_table_4_2_ua(data: dict[str, Any]) -> dict[str, Any]:
    """u_A against Table 4.2's laws with noise; where it fails, the same columns without the
    noise (the same laws and limit, deterministic), to tell the noise model's part."""
    row = _table_4_2_ua_verdict(data)
    if row["held"]:
        return row
    a, quiet = "BioInspired", data["without_noise"]
    control = _table_4_2_ua_verdict(quiet)
    failed = []
    for m, laws, largest in TABLE_4_2_UA:
        ok, _ = smallest(_means(data, m, laws), a, largest)
        if not ok:
            noisy, calm = _means(data, m, laws), _means(quiet, m, laws)
            beaten = [n for n in laws if n != a and (noisy[n] >= noisy[a] if largest
                                                     else noisy[n] <= noisy[a])]
            failed.append(f"{m} u_A {calm[a]:.3g} → {noisy[a]:.3g}, " + ", ".join(
                f"{n} {calm[n]:.3g} → {noisy[n]:.3g}" for n in beaten))
    head = ("without the noise (motor limit only, same 10 ms) u_A holds every column"
            if control["held"]
            else "without the noise it fails too (" + control["reason"] + ")")
    return {**row, "reason": row["reason"] + f" — {head}; without → with noise: "
            + "; ".join(failed) + ". The simulated errors are Table 4.1's, white at every "
            "10 ms sample, where the hovercraft filtered its measurements: the maxima are "
            "single-sample spikes"}


def judge_table_4_2_naive(data: dict[str, Any]) -> dict[str, Any]:
    """Table 4.2's naive row: the shortest T_cap and the largest energy expenditure. In the
    printed table that is E_μ (0.79, the largest), not E_tot (2.38 < partial stability's 2.48),
    so E_μ is judged and E_tot shown."""
    fast, why_t = smallest(_means(data, "T_cap", TABLE_4_2_LAWS), TABLE_NAIVE)
    costly, why_e = smallest(_means(data, "E_mu", TABLE_4_2_LAWS), TABLE_NAIVE, largest=True)
    measured = "; ".join(f"{m}: " + ", ".join(f"{law} {v:.3g}" for law, v in
                                              _means(data, m, TABLE_4_2_LAWS).items())
                         for m in ("T_cap", "E_mu", "E_tot"))
    return verdict(measured, None, fast and costly, "; ".join(w for w in (why_t, why_e) if w))


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two verdicts on one claim: held if both are."""
    reason = "; ".join(r for r in (a["reason"], b["reason"]) if r)
    interval = "; ".join(i for i in (a["interval"], b["interval"]) if i) or None
    return verdict(f"{a['measured']}; {b['measured']}", interval, a["held"] and b["held"], reason)


_P4 = PURSUIT_CODE
CLAIMS: tuple[Claim, ...] = (
    Claim("fig4.6-radial", "§4.2.4, Fig. 4.6 (d, f)",
          "In the radial component u_A has the smallest maximum acceleration μ_max and energy E_μ "
          "(against u_B, u_C; ideal, until the first close encounter)",
          _pursuit_metrics("ideal", ("mu_max", "E_mu")),
          _ordering_judge(("mu_max", "E_mu"), TEXT_LAWS), _P4),
    Claim("fig4.6-radial-naive", "§4.2.4, Fig. 4.6 (d, f)",
          "… and also against the naive laws Naive 1 (μ* = 0.4) and Naive 2 (μ* = 0.7) drawn in "
          "the same figure",
          measure_fig_4_6_naive, judge_fig_4_6_naive, _P4),
    Claim("fig4.7-J", "§4.2.4, Fig. 4.7-b",
          "After a near miss (tracking 10 s) u_A has the smallest J = ∫ x1² dt",
          _pursuit_metrics("near_miss", ("J",)), _ordering_judge(("J",), CHAPTER_4_LAWS), _P4),
    Claim("fig4.7-Etot", "§4.2.4, Fig. 4.7-c",
          "After a near miss u_A has the smallest energy consumption E_tot (against u_B, u_C and "
          "the naive laws)",
          measure_fig_4_7_etot, judge_fig_4_7_etot, _P4),
    Claim("table4.2-uA", "§4.3.2, Table 4.2",
          "With the 1 m/s² motor limit and the hovercraft's noise, u_A has the smallest "
          "acceleration (U_max; μ_max against u_B, u_C: the table's naive law has 0.80 against "
          "u_A's 0.81), the smallest energies (E_μ, E_tot) and the longest T_cap, against u_B, "
          "u_C and the table's naive law (μ* = 0.8: its commanded μ_max)",
          measure_table_4_2, judge_table_4_2_ua, _P4),
    Claim("table4.2-naive", "§4.3.2, Table 4.2",
          "The naive law (μ* = 0.8, the table's μ_max) has the shortest capture time and the "
          "largest energy expenditure (in the table E_μ: 0.79; its E_tot 2.38 is not the "
          "largest)",
          measure_table_4_2, judge_table_4_2_naive, _P4),
)
