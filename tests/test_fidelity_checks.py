"""The fidelity rows of fidelity_checks: dt convergence, the P_align record, §3.5's claim."""

import math

import numpy as np
import pytest

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.mosquito import MatingModelConfig
from mozzie_envs.tasks import TASKS
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.common.sweep import Proportion
from mozzie_eval.figures import fidelity
from mozzie_eval.figures import fidelity_checks as fc
from mozzie_eval.figures.mating_success import run as mating_run


def prop(k, n):
    return vars(Proportion.of(k, n))


# ------------------------------------------------------------------------------- tasks-dt
def test_dt_tolerance_is_two_percent_of_each_metric_range():
    assert fc.dt_tolerance(TASKS["guardians-gamma0.9"], 0.9) == 0.02
    assert fc.dt_tolerance(TASKS["mating-swarm"], 0.1) == 0.02
    assert fc.dt_tolerance(TASKS["pursuit-intercept"], 9.3) == pytest.approx(0.2)
    assert fc.dt_tolerance(TASKS["pursuit-tracking"], 8.6) == pytest.approx(0.172)
    game = TASKS["guardians-vs-intruders"]  # N_T = 3, η = 0.5: J_G ∈ [−3, 1.5]
    assert fc.dt_tolerance(game, -0.2) == pytest.approx(0.09)


def test_paired_difference_reads_approx_like_the_report():
    rng = np.random.default_rng(0)
    before = rng.random(400) < 0.5
    same = fc.paired_difference(before, before, 0.02)
    assert same["mean"] == 0 and same["within"]
    shifted = before.copy()
    shifted[:80] = ~shifted[:80] | True  # more successes: a real shift
    far = fc.paired_difference(before, shifted, 0.02)
    assert far["mean"] > 0.05 and far["ci"][0] > 0.02 and not far["within"]


def _row(means, deltas, tol=0.02, dt0=0.02):
    dts = [dt0 / 2**k for k in range(len(means))]
    steps = [{"mean": d, "ci": [d - 0.01, d + 0.01], "within": abs(d) - 0.01 <= tol}
             for d in deltas]
    return {"spec": "X", "metric": "p_cap", "episodes": 100, "tolerance": tol, "dt": dts,
            "means": means, "steps": steps}


def test_judge_tasks_dt_names_the_unconverged_and_the_dt_that_converges():
    data = {"tasks": {"a": _row([0.5, 0.51], [0.01])},
            "extra": {"cell": _row([0.17, 0.24, 0.25], [0.07, 0.01])}}
    row = fc.judge_tasks_dt(data)
    assert not row["held"]
    assert "cell is not converged at dt = 0.02 s" in row["reason"]
    assert "converged at dt = 0.01 s, which agrees with its half" in row["reason"]
    assert not row["reason"].startswith("a ")
    data["extra"] = {"cell": _row([0.17, 0.18], [0.01])}
    assert fc.judge_tasks_dt(data)["held"]
    data["extra"] = {"cell": _row([0.1, 0.2, 0.3, 0.4], [0.1, 0.1, 0.1])}
    assert "not converged by dt = 0.005 s against 0.0025 s" in fc.judge_tasks_dt(data)["reason"]


def test_best_scripted_takes_the_best_validation_score_in_the_metric_direction():
    tracking = fc.best_scripted(None, TASKS["pursuit-tracking"])  # J: lower is better
    assert tracking["spec"].startswith("BioInspired:")
    assert fc.best_scripted(None, TASKS["guardians-gamma0.5"])["spec"].startswith("Orbiting:")


def test_with_gamma_sets_gamma_through_the_intruder_speed_and_keeps_the_rest():
    base = TASKS["guardians-gamma0.9"].config
    cfg = fc.with_gamma(base, 0.7)
    assert cfg.gamma == pytest.approx(0.7) and cfg.intruder_speed > base.intruder_speed
    assert (cfg.alert, cfg.station_cost, cfg.rho_p, cfg.dt) == (base.alert, base.station_cost,
                                                                base.rho_p, base.dt)


@pytest.mark.parametrize("name, spec, episodes", [
    ("pursuit-intercept", "BioInspired", 4),
    ("guardians-gamma0.9", "VelocityAlignment", 3),
    ("mating-swarm", "Chapter3Male", 3),
    ("guardians-vs-intruders", "Static", 2),
])
def test_episode_values_are_the_evaluation_episodes(name, spec, episodes):
    task = TASKS[name]
    values = fc.episode_values(task, spec, episodes, task.seed)
    score = evaluate(task, spec, episodes=episodes)["score"]["estimate"]
    assert values.shape == (episodes,) and values.mean() == pytest.approx(score)


def test_the_latency_task_at_half_dt_keeps_its_delay_in_whole_steps():
    task = TASKS["guardians-latency"]
    half = task.with_config(dt=task.config.dt / 2).config
    assert half.delay == 2 * task.config.delay and half.warmup == task.config.warmup


def test_tasks_dt_end_to_end_on_a_tiny_budget(tmp_path, monkeypatch):
    monkeypatch.setattr(fc, "DT_TASKS", ("pursuit-intercept",))
    monkeypatch.setattr(fc, "dt_episodes", lambda ctx, task: 3)
    report = fidelity.main(["--out", str(tmp_path), "--quick", "--only", "tasks-dt"])
    (row,) = report["rows"]
    assert set(row["data"]["tasks"]) == {"pursuit-intercept"} and len(row["data"]["extra"]) == 1
    assert "pursuit-intercept [SlidingMode:" in row["measured"]
    again = fidelity.main(["--out", str(tmp_path), "--quick", "--only", "tasks-dt"])
    assert again["cache"]["computed"] == 0 and again["rows"][0]["measured"] == row["measured"]


# ---------------------------------------------------------------------------- p-align-5.6
def _overtaken(guardian_velocity):
    """One guardian on the intruder's path (it comes from +x at 3 m/s, Γ = 0.9), flying −x at
    ``guardian_velocity`` with no command: the intruder overtakes it at v_T − that speed."""
    return GuardiansConfig(n_guardians=1, intruder_azimuth=0.0, arrival_spread=0.0, warmup=3.0,
                           guardian_init={"positions": [[6.0, 0.0]],
                                          "velocities": [[-guardian_velocity, 0.0]]})


def _coast(obs):
    return np.zeros(obs.shape[:2] + (2,))


def test_an_aligned_encounter_is_booked_and_captured():
    cfg = _overtaken(2.0)  # ‖v_T/i‖ = 1.0 m/s < v0 = 1.42 m/s
    assert cfg.v0 == pytest.approx(1.423, abs=1e-3)
    rec = fc.encounter_record(cfg, _coast, 2, seed=0)
    assert rec["p_align"]["successes"] == 2 and rec["recount_aligned"] == 2
    assert rec["mismatches"] == 0 and rec["p_cap"]["successes"] == 2
    assert rec["own_first"]["median"] == pytest.approx(1.0)
    assert rec["capturer"]["within_v0"] == 2


def test_an_encounter_at_v_t_is_not_aligned():
    rec = fc.encounter_record(_overtaken(0.0), _coast, 2, seed=0)
    assert rec["p_align"]["successes"] == 0 and rec["recount_aligned"] == 0
    assert rec["own_first"]["median"] == pytest.approx(3.0) and rec["mismatches"] == 0


def test_the_recount_agrees_with_the_record_under_velocity_alignment():
    task = TASKS["guardians-gamma0.9"]
    from mozzie_eval.benchmark.policies import task_policy

    rec = fc.encounter_record(task.config, task_policy("VelocityAlignment", "guardians", task),
                              4, seed=task.seed)
    assert rec["mismatches"] == 0 and rec["p_cap"]["successes"] == 4
    assert rec["own_first"]["min"] > rec["v0"]  # met outside B_v0 and captured anyway


def _cell(mismatches, aligned, trials=10):
    spread = {"n": 2, "min": 1.8, "p10": 1.9, "median": 2.2, "p90": 2.9, "max": 3.0,
              "within_v0": 0}
    return {"v0": 1.423, "trials": trials, "p_cap": prop(trials, trials),
            "p_align": prop(aligned, trials), "recount_aligned": aligned,
            "mismatches": mismatches, "own_first": spread, "capturer": spread}


def test_judge_p_align_needs_the_recount_and_an_aligned_cell():
    assert fc.judge_p_align({"VA": _cell(0, 0), "control": _cell(0, 2)})["held"]
    row = fc.judge_p_align({"VA": _cell(1, 0), "control": _cell(0, 2)})
    assert not row["held"] and "differ in 1 episodes" in row["reason"]
    row = fc.judge_p_align({"VA": _cell(0, 0)})
    assert not row["held"] and "not exercised" in row["reason"]
    assert "median 2.20" in row["measured"] and "0/2 ≤ v0 = 1.423" in row["measured"]


# ------------------------------------------------------------------------ sec3.5-alignment
def test_pursuit_outcomes_count_as_mating_success_does():
    cfg = MatingModelConfig()
    mine = fc.pursuit_outcomes(cfg, 6, 4.0, seed=3)
    theirs = mating_run(cfg, 6, 4.0, seed=3)
    np.testing.assert_array_equal(mine["succeeded"], theirs["succeeded"])
    np.testing.assert_array_equal(mine["lost"], theirs["lost"])
    ended = int(mine["succeeded"].sum() + mine["lost"].sum())
    assert mine["start_speed"].shape == mine["won"].shape == (ended,)
    assert np.isfinite(mine["start_speed"]).all() and (mine["start_speed"] >= 0).all()


def test_ratio_difference_resamples_the_swarms_jointly():
    a = {"succeeded": np.array([3.0, 2.0, 4.0, 1.0]), "lost": np.array([1.0, 2.0, 0.0, 1.0])}
    same = fc.ratio_difference(a, a, 200, seed=0)
    assert same["estimate"] == 0 and same["ci"] == [0.0, 0.0]
    b = {"succeeded": np.zeros(4), "lost": a["succeeded"] + a["lost"]}
    d = fc.ratio_difference(a, b, 200, seed=0)
    assert d["estimate"] == pytest.approx(10 / 14) and d["ci"][0] > 0


def _variant(delta, low, high):
    side = {"success_per_pursuit": {"estimate": 0.7, "ci": [0.68, 0.73]}, "pursuits": 700,
            "median_start_speed": 2.2}
    return {"with": side, "without": side, "difference": {"estimate": delta, "ci": [low, high]}}


def test_judge_mating_is_judged_at_the_defaults_and_names_the_variants_that_hold():
    data = {"swarms": 10, "horizon": 10.0,
            "variants": {"defaults": _variant(-0.06, -0.09, -0.02),
                         "x_a = x_s": _variant(0.07, 0.04, 0.10),
                         "ν_a = 0.6": _variant(0.02, -0.01, 0.05)}}
    row = fc.judge_mating(data)
    assert not row["held"] and "it does with x_a = x_s" in row["reason"]
    assert "ν_a = 0.6" not in row["reason"]
    data["variants"]["defaults"] = _variant(0.05, 0.01, 0.09)
    assert fc.judge_mating(data)["held"]


def test_mating_claim_end_to_end_on_a_tiny_budget(tmp_path, monkeypatch):
    monkeypatch.setattr(fc, "MATING_SWARMS", {"default": 4, "quick": 4})
    monkeypatch.setattr(fc, "MATING_HORIZON", 3.0)
    report = fidelity.main(["--out", str(tmp_path), "--quick", "--only", "sec3.5-alignment"])
    (row,) = report["rows"]
    assert row["held"] or row["reason"]
    assert set(row["data"]["variants"]) == set(fc.MATING_VARIANTS)
    for v in row["data"]["variants"].values():
        assert math.isfinite(v["with"]["bound_3_15"])
