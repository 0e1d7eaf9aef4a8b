"""The fidelity report: end to end on a tiny budget, its verdicts, its cache, its sources."""

import json
import re

import numpy as np
import pytest

from mozzie_eval.common.sweep import Proportion
from mozzie_eval.figures import fidelity
from mozzie_eval.figures import fidelity_core as core
from mozzie_eval.figures import fidelity_guardians as guardians
from mozzie_eval.figures import fidelity_pursuit as pursuit

CHEAP = ["prop5.1", "cor5.1"]


def prop(k, n):
    return vars(Proportion.of(k, n))


def run(tmp_path, *extra):
    return fidelity.main(["--out", str(tmp_path), "--quick", "--trials", "3",
                          "--only", *CHEAP, *extra])


def test_end_to_end_writes_the_table_and_json(tmp_path):
    report = run(tmp_path)
    assert [r["id"] for r in report["rows"]] == CHEAP
    saved = json.loads((tmp_path / "fidelity" / "fidelity.json").read_text())
    assert [r["id"] for r in saved["rows"]] == CHEAP
    for row in saved["rows"]:
        assert set(row) >= {"id", "source", "statement", "measured", "interval", "held",
                            "reason"}
        assert row["held"] or row["reason"]
        assert row["data"]  # the measurement behind the verdict
    text = (tmp_path / "fidelity" / "fidelity.md").read_text()
    assert "| prop5.1 | §5.2.1, Prop. 5.1 (5.1) |" in text
    assert "Budget `quick`: 3 trials per P_cap cell" in text
    # Under Γ < 1 three static trials cannot capture (Prop. 5.1 holds in the simulation).
    assert report["rows"][0]["held"], report["rows"][0]["reason"]


def test_rerun_reuses_the_cache_and_changes_recompute(tmp_path, monkeypatch):
    first = run(tmp_path)
    assert first["cache"]["computed"] > 0 and first["cache"]["reused"] == 0
    second = run(tmp_path)
    assert second["cache"]["computed"] == 0
    assert [r["measured"] for r in second["rows"]] == [r["measured"] for r in first["rows"]]
    # Another trial count is another measurement.
    third = fidelity.main(["--out", str(tmp_path), "--quick", "--trials", "4", "--only", "prop5.1"])
    assert third["cache"]["computed"] > 0
    # So is a change to the code it depends on (the claim keys and the simulations' keys).
    for module in (fidelity, core):
        monkeypatch.setattr(module, "code_version", lambda modules: "changed")
    fourth = run(tmp_path)
    assert fourth["cache"]["reused"] == 0


def test_a_change_to_this_module_reassembles_the_claims(tmp_path, monkeypatch):
    """A constant a measurement names (STEADY_WARMUP, the cells) is not in the measure's source:
    the report modules' code version is in the claim key."""
    run(tmp_path)
    real = core.code_version
    monkeypatch.setattr(fidelity, "code_version", lambda modules: (
        "edited" if tuple(modules) == fidelity.REPORT_CODE else real(modules)))
    again = run(tmp_path)
    assert again["cache"]["computed"] == len(CHEAP)  # the claims, not the simulations


def test_a_damaged_cache_is_recomputed_not_fatal(tmp_path):
    run(tmp_path)
    (tmp_path / "fidelity" / "cache.json").write_text('{"trunc')
    with pytest.warns(UserWarning, match="truncated or damaged"):
        again = run(tmp_path)
    assert again["cache"]["reused"] == 0 and again["rows"][0]["held"]


def test_every_claim_names_its_source():
    ids = [c.id for c in fidelity.CLAIMS]
    assert len(ids) == len(set(ids)) and tuple(ids) == fidelity.CLAIM_IDS
    pattern = re.compile(r"(§\d+\.\d+|Fig\. \d\.\d+|Table \d\.\d|\(\d\.\d+\)|Prop\. \d\.\d|"
                         r"Cor\. \d\.\d)")
    for claim in fidelity.CLAIMS:
        assert pattern.search(claim.source), claim.id
        assert claim.statement and callable(claim.measure) and callable(claim.judge)
    required = {"fig4.6-radial", "fig4.7-J", "fig4.7-Etot", "table4.2-uA", "prop5.1", "cor5.1",
                "cor5.2", "v0-5.6", "gamma-prime-5.28", "fig5.3", "fig5.7", "fig5.9-kr0",
                "fig5.9a-optimum", "fig5.11", "sec6.2.3-grouping"}
    assert required <= set(ids)


def test_exact_proportions_need_every_trial():
    assert core.exact_proportion({"a": prop(0, 300), "b": prop(0, 10)}, 0.0) == (True, "")
    held, why = core.exact_proportion({"a": prop(0, 300), "b": prop(1, 300)}, 0.0)
    assert not held and "b: 1/300" in why
    held, why = core.exact_proportion({"a": prop(299, 300)}, 1.0)
    assert not held and "299/300" in why
    assert core.exact_proportion({"a": prop(0, 0)}, 1.0) == (False, "no trials to judge")


def test_approximate_proportions_use_the_interval():
    assert core.approx_proportion({"a": prop(2, 300)}, 0.0)[0]  # [0.002, 0.024]
    held, why = core.approx_proportion({"a": prop(30, 300)}, 0.0)
    assert not held and "30/300" in why
    assert not core.approx_proportion({"a": prop(140, 300)}, 0.0)[0]  # 0.47


def test_orderings_name_the_laws_that_break_them():
    assert core.smallest({"A": 1.0, "B": 2.0, "C": 3.0}, "A") == (True, "")
    held, why = core.smallest({"A": 3.58, "B": 5.9, "N1": 3.43}, "A")
    assert not held and "N1" in why and "B" not in why
    assert not core.smallest({"A": 1.0, "B": 1.0}, "A")[0]  # a tie is not "smallest"
    assert core.smallest({"A": 3.2, "B": 2.9}, "A", largest=True)[0]


def test_non_decreasing_orderings():
    assert core.non_decreasing(["Γ=0.9", "Γ=0.7", "Γ=0.5"], [0.2, 0.3, 0.5])[0]
    assert not core.non_decreasing(["a", "b"], [0.3, 0.3])[0]  # did not move
    held, why = core.non_decreasing(["a", "b", "c"], [0.3, 0.2, 0.5])
    assert not held and "a → b" in why


def test_optimum_location_is_the_three_point_vertex():
    grid = list(core.FIG_5_9_KR)
    assert grid == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]  # (5.17): K_r < 1
    peak = [1 - (k - 0.37) ** 2 for k in grid]  # a parabola: its vertex exactly
    assert guardians.optimum_location(grid, peak) == pytest.approx(0.37)
    assert guardians.optimum_location(grid, grid) == 0.9  # rising to the edge: the edge
    assert guardians.optimum_location(grid, [0.5] * 10) == 0.0  # flat: the first maximum


def curve(per_mille, n=1000):
    return [prop(round(c * n / 1000), n) for c in per_mille]


def fig_5_9(curves, n=1000):
    return {"kr": list(core.FIG_5_9_KR), "curves": {k: curve(v, n) for k, v in curves.items()}}


# P_cap per mille on the 0–0.9 grid, shaped like the steady-state measurements (docs/results.md).
PEAK_03 = [0, 180, 470, 590, 570, 460, 430, 350, 260, 230]
PEAK_05 = [0, 0, 30, 180, 257, 268, 265, 222, 150, 170]
FLAT_TOP = [0, 0, 0, 0, 32, 85, 100, 93, 98, 90]


def test_fig_5_9_a_motion_held_when_resolved():
    row = guardians.judge_optimum_moves(fig_5_9({"Γ=0.9": PEAK_03, "Γ=0.7": PEAK_05,
                                                "Γ=0.5": FLAT_TOP}))
    assert row["held"] and row["reason"] == "", row
    # A flat top reaching the grid's edge is allowed (§5.3.4: K_r ≈ 1 for Γ ≪ 1), its
    # optimum's interval is shown.
    assert "Γ=0.5: K_r* = 0.6" in row["measured"] and "P(K_r* Γ=0.5 > Γ=0.9) = 1.00" in row[
        "measured"]


def test_fig_5_9_motion_the_wrong_way_or_without_randomness_is_not_held():
    row = guardians.judge_optimum_moves(fig_5_9({"Γ=0.9": PEAK_05, "Γ=0.5": PEAK_03}))
    assert not row["held"] and "decreases" in row["reason"] and "in 0% of the" in row["reason"]
    row = guardians.judge_optimum_moves(fig_5_9({"Γ=0.9": [300] * 10, "Γ=0.5": FLAT_TOP}))
    assert not row["held"] and "Γ=0.9: best P_cap 0.30 not above K_r = 0" in row["reason"]


def test_fig_5_9_motion_below_the_resolution_is_not_held_and_says_so():
    """Two curves whose optima differ by a fraction of the grid step, at 200 trials: the point
    estimates may be in order, but the motion is not resolved."""
    shifted = [0, 180, 480, 590, 600, 460, 430, 350, 260, 230]
    row = guardians.judge_optimum_moves(fig_5_9({"N_P=6": PEAK_03, "N_P=14": shifted}, n=200))
    assert not row["held"]
    assert "not resolved at 200 trials per cell" in row["reason"]
    assert "flat within their intervals over N_P=6: K_r 0.2–0.5" in row["reason"]


def test_fig_5_11_judges_the_claimed_cells_and_shows_the_boundary():
    assert guardians.FIG_5_11_BOUNDARY not in guardians.FIG_5_11_CELLS  # "Γ > 0.7", "N_P > 10"
    assert all(g > 0.7 or n > 10 for g, n in guardians.FIG_5_11_CELLS)
    data = {"claimed": {"Γ=0.9 N_P=10": prop(200, 200), "Γ=0.7 N_P=12": prop(200, 200)},
            "boundary": {"Γ=0.7 N_P=10": prop(199, 200)}}
    row = guardians.judge_fig_5_11(data)
    assert row["held"] and "Γ=0.7 N_P=10 (boundary, not claimed): 199/200" in row["measured"]
    data["claimed"]["Γ=0.7 N_P=12"] = prop(199, 200)
    row = guardians.judge_fig_5_11(data)
    assert not row["held"] and row["reason"] == "Γ=0.7 N_P=12: 199/200 = 0.995"


def test_steady_warm_up_lets_the_crystallised_lattice_settle():
    """The K_r = 0 lattice formed from the default disc start is still moving at the
    environment's 10 s warm-up and has settled by STEADY_WARMUP (the Fig. 5.9/5.11 cells)."""
    from mozzie_baselines.guardians import VelocityAlignment
    from mozzie_envs.guardians.batch import GuardiansBatch
    from mozzie_envs.guardians.config import GuardiansConfig
    from mozzie_eval.common.sweep import prepare_policy

    config = GuardiansConfig.from_nondimensional(0.7, 0.5, 10, alert=True, warmup=60.0)
    batch = GuardiansBatch(config, 16)
    obs = batch.reset(seed=0)
    policy = prepare_policy(VelocityAlignment(k_r=0.0), config, 0)
    speed = {}
    while batch.time[0] < guardians.STEADY_WARMUP - 1e-9:
        obs = batch.step(policy(obs)).obs
        if abs(batch.time[0] - 10.0) < 1e-9:
            speed[10] = np.linalg.norm(batch.vel[:, :10], axis=-1).mean()
    speed["steady"] = np.linalg.norm(batch.vel[:, :10], axis=-1).mean()
    assert speed[10] > 0.05 and speed["steady"] < 0.02 < 0.3 * speed[10], speed


def test_game_verdict_needs_a_gain_against_every_strategy():
    def interval(mean):
        return {"mean": mean, "ci": (mean - 0.1, mean + 0.1)}

    data = {"grouping_gain": {"Static": interval(0.9), "Circling": interval(0.6)},
            "best_response": {"Static": "grouped", "Circling": "grouped"}}
    assert guardians.judge_game(data)["held"]
    data["grouping_gain"]["Circling"] = interval(-0.05)
    row = guardians.judge_game(data)
    assert not row["held"] and row["reason"].endswith("against Circling")


def metrics(**columns):
    """Synthetic Chapter 4 data: metric → law → mean."""
    return {"metrics": {m: {law: {"mean": v, "ci": (v, v)} for law, v in laws.items()}
                        for m, laws in columns.items()}}


def test_table_4_2_naive_is_the_tables_own():
    from mozzie_eval.figures.pursuit_table import TABLE_4_2

    # u_D's radial command is the constant μ*, so the table's commanded μ_max is μ*.
    assert pursuit.TABLE_NAIVE_MU == TABLE_4_2["rows"]["Naive"][0] == 0.8
    assert pursuit.pursuit_law_specs()[pursuit.TABLE_NAIVE][1] == {"mu_star": 0.8}


def test_table_4_2_naive_row_is_judged_on_e_mu_as_the_table_prints_it():
    laws = pursuit.TABLE_4_2_LAWS  # u_A, u_B, u_C, naive (μ* = 0.8)
    t = dict(zip(laws, [2.87, 2.93, 2.72, 2.32], strict=True))
    e_mu = dict(zip(laws, [0.82, 1.22, 1.14, 1.49], strict=True))
    e_tot = dict(zip(laws, [2.63, 5.75, 8.08, 3.48], strict=True))  # naive not the largest
    assert pursuit.judge_table_4_2_naive(metrics(T_cap=t, E_mu=e_mu, E_tot=e_tot))["held"]
    e_mu["SlidingMode"] = 1.6
    row = pursuit.judge_table_4_2_naive(metrics(T_cap=t, E_mu=e_mu, E_tot=e_tot))
    assert not row["held"] and "SlidingMode 1.6" in row["reason"]


def table_4_2(mu_max, u_max, e_mu, e_tot, t_cap):
    laws = pursuit.TABLE_4_2_LAWS
    cols = {"mu_max": mu_max, "U_max": u_max, "E_mu": e_mu, "E_tot": e_tot, "T_cap": t_cap}
    return metrics(**{m: dict(zip(laws, v, strict=True)) for m, v in cols.items()})


def test_table_4_2_u_a_row_compares_mu_max_with_the_robust_laws_only():
    # The printed table: u_A's μ_max 0.81 is above the naive 0.80, every other column holds.
    printed = table_4_2([0.81, 1.18, 1.13, 0.80], [3.70, 5.46, 6.63, 6.70],
                        [0.30, 0.53, 0.68, 0.79], [1.80, 2.48, 2.02, 2.38],
                        [3.16, 2.90, 2.88, 2.75])
    assert pursuit.judge_table_4_2_ua({**printed, "without_noise": printed})["held"]
    noisy = table_4_2([1.95, 1.63, 2.23, 0.8], [4.97, 4.52, 10.2, 5.57],
                      [0.82, 1.22, 1.14, 1.49], [2.63, 5.75, 8.08, 3.48],
                      [2.87, 2.93, 2.72, 2.32])
    row = pursuit.judge_table_4_2_ua({**noisy, "without_noise": printed})
    assert not row["held"]
    assert "mu_max: BioInspired 1.95 is not the smallest: PartialStability 1.63" in row["reason"]
    assert "Naive0.8" not in row["reason"].split("—")[0].split("U_max")[0]
    assert "without the noise (motor limit only, same 10 ms) u_A holds every column" in row[
        "reason"]
    assert "T_cap u_A 3.16 → 2.87, PartialStability 2.9 → 2.93" in row["reason"]


def test_naive_laws_beating_u_a_are_explained():
    laws = pursuit.CHAPTER_4_LAWS
    data = metrics(mu_max=dict(zip(laws, [0.635, 0.795, 0.745, 0.4, 0.7], strict=True)),
                   E_mu=dict(zip(laws, [0.542, 0.905, 0.796, 0.514, 1.19], strict=True)),
                   T_cap=dict(zip(laws, [2.955, 2.48, 2.60, 3.21, 2.42], strict=True)))
    row = pursuit.judge_fig_4_6_naive({**data, "mu_A_0": 0.62, "dt": 2e-4})
    assert not row["held"]
    assert "Naive1 commands the constant μ* = 0.4" in row["reason"]
    assert "Naive2" not in row["reason"]  # u_A beats it
    data = metrics(E_tot=dict(zip(laws, [3.58, 5.94, 27.8, 3.43, 7.88], strict=True)),
                   E_mu=dict(zip(laws, [2.0, 3.0, 20.0, 1.6, 4.9], strict=True)),
                   J=dict(zip(laws, [19.5, 91.4, 53.1, 37.2, 30.1], strict=True)))
    row = pursuit.judge_fig_4_7_etot({**data, "horizon": 10.0, "dt": 2e-4})
    assert not row["held"] and "E_μ 1.600 (μ*² × 10 s) against u_A's 2.000" in row["reason"]
    assert "J 37.2 against 19.5" in row["reason"]


def test_u_a_starts_above_naive_1():
    """(4.24) into (4.8) at the Fig. 4.6 start (x1 = 2, x2 = −0.5, x3 = 0.7): x3²/x1 + N'_r
    sat(x2/|v_cl| + 1) = 0.245 + 0.5 × 0.75 = 0.62 > μ* = 0.4 of Naive 1."""
    assert pursuit.initial_radial_command() == pytest.approx(0.62)
