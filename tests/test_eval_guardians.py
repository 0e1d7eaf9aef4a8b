"""Tests of the guardians evaluation: P_cap estimation, the sweep, swarm speed, capture regions,
throughput. All at tiny sizes (shortened episodes, a handful of trials)."""

from __future__ import annotations

import ast
import json
import math

import numpy as np
import pytest

from mozzie_baselines.guardians import RandomSwarming, Static
from mozzie_envs import analysis
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.common.io import to_jsonable
from mozzie_eval.common.sweep import capture_probability, chunk_policy_seed, wilson_interval
from mozzie_eval.figures import capture_regions, guardians_sweep, swarm_speed
from mozzie_eval.speed import peers, targets, throughput, timing
from mozzie_eval.speed import ppo as ppo_throughput

#: Short episodes: the intruder appears at t = 0 and reaches O within 3–4 s.
SHORT = {"warmup": 3.0, "intruder_distance": 3.0, "arrival_spread": 1.0}


def tiny_config(gamma: float = 0.9, n: int = 4, **kwargs) -> GuardiansConfig:
    return GuardiansConfig.from_nondimensional(gamma, 0.5, n, **{**SHORT, **kwargs})


def comparable(result) -> dict:
    """A result without what may differ between identical runs (timing, worker count), with NaN
    as None so that equal results compare equal."""
    out = result.to_dict(outcomes=True)
    out.pop("seconds"), out.pop("workers")
    return to_jsonable(out)


# ---------------------------------------------------------------------------------- estimator
def test_capture_probability_is_the_same_for_any_number_of_workers():
    config, policy = tiny_config(), RandomSwarming(k_r=0.5)
    inline = capture_probability(config, policy, trials=8, seed=3, workers=1, chunk=4)
    pooled = capture_probability(config, policy, trials=8, seed=3, workers=2, chunk=4)
    assert comparable(inline) == comparable(pooled)
    assert inline.trials == 8 and inline.outcomes["captured"].shape == (8,)
    assert policy._memory is None, "the caller's policy must not be used (deep copies only)"
    # The policy streams matter: another seed gives other episodes.
    other = capture_probability(config, policy, trials=8, seed=4, workers=1, chunk=4)
    assert comparable(other) != comparable(inline)


def test_trial_t_is_the_environment_seeded_seed_plus_t():
    # Static has no random stream, so an episode depends only on its environment's seed.
    config = tiny_config(gamma=3.0)
    full = capture_probability(config, Static(), trials=8, seed=10, chunk=4)
    tail = capture_probability(config, Static(), trials=4, seed=14, chunk=4)
    times = full.outcomes["encounter_time"]
    assert np.unique(times).size > 1, "the test needs episodes that differ"
    for name in ("encounter_time", "encounter_speed", "captured", "steps"):
        np.testing.assert_array_equal(full.outcomes[name][4:], tail.outcomes[name], err_msg=name)
    assert chunk_policy_seed(0, 1) != chunk_policy_seed(1, 0)


def test_a_final_partial_chunk_and_the_summary_counts():
    config = tiny_config(gamma=3.0)
    res = capture_probability(config, Static(), trials=5, seed=0, chunk=2)
    assert res.trials == 5 and res.outcomes["steps"].shape == (5,)
    assert res.p_cap.successes == int(res.outcomes["captured"].sum())
    assert res.p_align_given_enctr.trials == res.p_enctr.successes
    captured = res.outcomes["captured"]
    if captured.any():
        assert res.mean_capture_time == pytest.approx(res.outcomes["capture_time"][captured].mean())
    with pytest.raises(ValueError, match="trials"):
        capture_probability(config, Static(), trials=0)


def test_records_do_not_change_after_an_episode_is_done():
    """capture_probability freezes each episode at its done step; the environment agrees."""
    config = tiny_config()
    batch = GuardiansBatch(config, 6)
    policy = RandomSwarming(k_r=0.5).bind(config)
    policy.reset(seed=0)
    obs = batch.reset(seed=0)
    done = np.zeros(6, bool)
    at_done: dict[str, np.ndarray] = {k: v.copy() for k, v in batch.metrics().items()}
    for _ in range(config.max_steps + 100):
        res = batch.step(policy(obs))
        obs = res.obs
        newly = (res.terminated | res.truncated) & ~done
        for k, v in batch.metrics().items():
            at_done[k][newly] = v[newly]
        done |= newly
        # every env that is already done keeps exactly its records from the done step
        for k, v in batch.metrics().items():
            np.testing.assert_array_equal(v[done], at_done[k][done], err_msg=k)
    assert done.all()


def test_wilson_interval():
    assert wilson_interval(0, 10) == (0.0, pytest.approx(0.2775, abs=1e-4))
    assert wilson_interval(10, 10) == (pytest.approx(0.7225, abs=1e-4), 1.0)
    low, high = wilson_interval(5, 10)
    assert (low, high) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    for k, n in ((1, 3), (37, 100), (999, 1000)):
        low, high = wilson_interval(k, n)
        assert 0.0 <= low < k / n < high <= 1.0
    assert np.diff(wilson_interval(300, 1000)) < np.diff(wilson_interval(30, 100))
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


# -------------------------------------------------------------------------------------- sweep
def test_sweep_runs_a_tiny_grid_and_resumes(tmp_path, capsys):
    argv = ["--quick", "--workers", "1", "--out", str(tmp_path)]
    first = guardians_sweep.main(argv)
    path = tmp_path / "guardians_sweep" / "random.json"
    assert len(first["computed"]) == 2 and first["skipped"] == []
    assert (tmp_path / "guardians_sweep" / "fig5_9_random.png").stat().st_size > 0
    stored = json.loads(path.read_text(encoding="utf-8"))
    assert stored["runs"] == 1 and len(stored["cells"]) == 2
    for cell in stored["cells"].values():
        lo, hi = cell["p_cap_ci"]
        assert 0 <= lo <= cell["p_cap"] <= hi <= 1 and cell["params"]["trials"] == 8
        assert cell["config"]["gamma"] == pytest.approx(0.9) and cell["run"] == 1
    assert "P_cap=" in capsys.readouterr().out

    second = guardians_sweep.main(argv)
    assert second["computed"] == [] and len(second["skipped"]) == 2
    again = json.loads(path.read_text(encoding="utf-8"))
    assert again["runs"] == 2 and again["cells"] == stored["cells"]
    assert "skipped" in capsys.readouterr().out

    # A grid with one more K_r computes only the new cell, in the same file.
    third = guardians_sweep.main(argv + ["--kr", "0", "0.5", "0.3", "--no-plot"])
    assert len(third["computed"]) == 1 and len(third["skipped"]) == 2
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    assert sorted(c["run"] for c in cells.values()) == [1, 1, 3]


def test_sweep_protocol_options_reach_the_cells(tmp_path):
    argv = ["--quick", "--workers", "1", "--out", str(tmp_path), "--kr", "0", "--no-plot"]
    ring = guardians_sweep.main(argv + ["--initial-layout", "ring", "--warmup", "4"])
    (cell,) = ring["records"]
    assert cell["config"]["initial_layout"] == "ring" and cell["config"]["warmup"] == 4.0
    assert cell["params"]["env"]["initial_layout"] == "ring"
    disc = guardians_sweep.main(argv)  # another protocol: another cell, not the ring's
    assert len(disc["computed"]) == 1 and disc["records"][0]["config"]["initial_layout"] == "disc"
    with pytest.raises(SystemExit):
        guardians_sweep.parse_args(["--warmup", "-1"])


def test_sweep_grid_layouts():
    figure = guardians_sweep.grid([0.0, 0.5], [0.5, 0.9], [6, 10], "figure", 0.9, 10)
    assert len(figure) == 2 * 2 + 2 * 1  # Γ slice at N_P = 10, plus N_P = 6 at Γ = 0.9
    assert (0.5, 0.9, 10) in figure and (0.0, 0.5, 6) not in figure
    product = guardians_sweep.grid([0.0, 0.5], [0.5, 0.9], [6, 10], "product", 0.9, 10)
    assert len(product) == 8


# -------------------------------------------------------------------------------- swarm speed
def test_swarm_speed_cli_at_tiny_size(tmp_path):
    report = swarm_speed.main(["--kr", "0.5", "--w-range", "0.5", "5", "3", "--envs", "2",
                               "--settle", "0.5", "--measure", "1", "--workers", "1",
                               "--out", str(tmp_path)])
    literal = report["dict_literal"]
    table = ast.literal_eval(literal.split("=", 1)[1].strip())
    assert list(table) == [0.5] and 0.5 <= table[0.5] <= 5
    assert (tmp_path / "swarm_speed" / "fig5_7_swarm_speed.png").stat().st_size > 0
    saved = json.loads((tmp_path / "swarm_speed" / "swarm_speed.json").read_text())
    assert len(saved["rows"]) == 3 and all(r["mean_speed"] > 0 for r in saved["rows"])


def test_swarm_speed_grows_with_k_r_and_the_vertex_fit_is_exact():
    # Fig. 5.7: the magnitude K_r of the random force raises the mean speed.
    slow = swarm_speed.mean_swarm_speed(0.1, 1.5, num_envs=2, settle=1.0, measure=2.0)
    fast = swarm_speed.mean_swarm_speed(0.8, 1.5, num_envs=2, settle=1.0, measure=2.0)
    assert fast["mean_speed"] > 2 * slow["mean_speed"]
    w = np.geomspace(0.1, 20, 9)
    best = swarm_speed.speed_maximising_w(w, 1 - (np.log(w) - np.log(2.0)) ** 2)
    assert best["w"] == pytest.approx(2.0) and not best["at_edge"]
    assert swarm_speed.speed_maximising_w(w, w)["at_edge"]


# ---------------------------------------------------------------------------- capture regions
def test_capture_regions_at_tiny_size(tmp_path):
    report = capture_regions.main(["--quick", "--workers", "1", "--out", str(tmp_path)])
    assert (tmp_path / "capture_regions" / "fig5_3_capture_regions.png").stat().st_size > 0
    points = {(p["policy"], p["gamma"]): p for p in report["points"]}
    # Prop. 5.1 (R1, Γ < 1): static guardians never capture.
    assert points["Static", 0.5]["p_cap"] == 0.0
    # (5.8) fails at Γ = 0.5: no finite number of circling guardians, not simulated.
    assert not points["Circling", 0.5]["simulated"] and "p_cap" not in points["Circling", 0.5]
    # α = 0.5, Γ = 3: A.2 asks for 4 circling guardians (Fig. A.3).
    assert points["Circling", 3.0]["n_guardians"] == 4 and points["Circling", 3.0]["simulated"]
    json.loads((tmp_path / "capture_regions" / "capture_regions.json").read_text())


def test_region_boundaries_match_the_closed_forms():
    alpha = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    edges = capture_regions.boundaries(alpha)
    for a, d2, d3 in zip(alpha, edges["d2"], edges["d3"], strict=True):
        assert analysis.circling_guaranteed(d2 * 1.001, a) and not analysis.circling_guaranteed(
            d2 * 0.999, a)
        assert analysis.static_guaranteed(d3 * 1.001, a) and not analysis.static_guaranteed(
            d3 * 0.999, a)
    regions = capture_regions.region_map(alpha, np.array([0.5, 2.0, 30.0]))
    assert regions["R1"][0].all() and not regions["R1"][1:].any()
    assert regions["R3"][2].all() and not (regions["R2"] & regions["R3"]).any()
    assert math.isinf(regions["required_np"][0, 0])


# ---------------------------------------------------------------------------------- throughput
def _timed_row(num_envs, seconds, interleaved=True, steps=10, agents=2):
    median = float(np.median(seconds))
    return {"num_envs": num_envs, "seconds": list(seconds), "median_seconds": median,
            "interleaved": interleaved, "agent_steps_per_s": num_envs * steps * agents / median}


def test_b_curve_is_the_median_of_the_rounds_ratios():
    """A load change that slows a whole round cancels in that round's ratio; the ratio of the
    medians would not see through it."""
    base = _timed_row(10, [1.0, 2.0, 1.0, 2.0, 1.0])  # rounds 2 and 4 ran under load
    large = _timed_row(80, [8.0, 16.0, 8.0, 16.0, 8.0 / 0.9])  # 8x the work: ratio 1, 1, ..., 0.9
    ratio, (low, high) = timing.paired_ratio(large, base)
    assert ratio == pytest.approx(1.0) and low == pytest.approx(0.9) and high == pytest.approx(1.0)
    both = targets.evaluate_targets(None, [base | {"num_envs": 1024},
                                          large | {"num_envs": 8192}], None, None, None)
    curve = next(t for t in both if "does not fall" in t["name"])
    assert curve["status"] == "PASS" and "median of 5 rounds" in curve["detail"]
    sequential = _timed_row(80, [8.0, 16.0, 8.0, 16.0, 16.0], interleaved=False)
    value, interval = timing.paired_ratio(sequential, base)
    assert interval is None and value == pytest.approx(sequential["agent_steps_per_s"]
                                                      / base["agent_steps_per_s"])


def test_throughput_guardians_at_tiny_size(tmp_path, capsys):
    report = throughput.main(["--envs", "guardians", "--sizes", "1", "3", "--guardians-steps",
                              "5", "--repeats", "2", "--curve-rounds", "2", "--out",
                              str(tmp_path), "--no-mpe", "--no-memory", "--no-ppo",
                              "--np-curve", "4", "30", "--np-agents", "120"])
    assert report["pursuit"] is None and not (tmp_path / "throughput" / "pursuit.json").exists()
    curve = json.loads((tmp_path / "throughput" / "np_curve.json").read_text(encoding="utf-8"))
    assert {(r["neighbours"], r["n_guardians"], r["num_envs"]) for r in curve["rows"]} == {
        ("auto", 4, 30), ("auto", 30, 4), ("all_pairs", 4, 30), ("all_pairs", 30, 4)}
    assert all(len(r["seconds"]) == 2 and r["ns_per_agent_step"] > 0 for r in curve["rows"])
    target = report["summary"]["targets"][-1]
    assert target["name"].startswith("guardians cost per agent-step at the largest N_P")
    assert target["status"] in ("PASS", "FAIL") and target["value"] > 0
    saved = json.loads((tmp_path / "throughput" / "guardians.json").read_text(encoding="utf-8"))
    assert [row["num_envs"] for row in saved["guardians"]] == [1, 3]
    for row in saved["guardians"] + saved["parallel_env"]:
        assert row["env_steps_per_s"] > 0 and len(row["seconds"]) == 2 and row["steps"] == 5
        assert row["agent_steps_per_s"] == pytest.approx(10 * row["env_steps_per_s"])
    assert saved["config"]["alert"] and saved["config"]["n_guardians"] == 10
    assert "parallel_env" in capsys.readouterr().out


def test_throughput_ppo_at_tiny_size(tmp_path, capsys):
    """The PPO comparison at a few hundred timesteps: SharedVecEnv (when written) and SuperSuit
    (when installed) each measured or skipped with a reason, the ratio when both ran."""
    pytest.importorskip("stable_baselines3")
    report = throughput.main(["--envs", "guardians", "--sizes", "1", "--guardians-steps", "3",
                              "--repeats", "1", "--warmup", "0", "--no-face", "--no-mpe",
                              "--no-memory", "--ppo", "--ppo-envs", "2", "--ppo-timesteps",
                              "200", "--ppo-repeats", "1", "--np-curve", "0", "--out",
                              str(tmp_path)])
    saved = json.loads((tmp_path / "throughput" / "summary.json").read_text(encoding="utf-8"))
    ppo = saved["ppo"]
    assert ppo == json.loads(json.dumps(to_jsonable(report["ppo"])))
    assert ppo["rows"] == 20 and ppo["hyperparameters"]["n_steps"] == 64
    measured = [b for b in ppo["backends"].values() if "skipped" not in b]
    for backend in measured:
        # One rollout: 64 steps × 20 rows, whatever the 200 timesteps asked for.
        assert backend["timesteps"] == [1280] and backend["samples_per_s"] > 0
        assert backend["vec_env"]["num_envs"] == 2 and backend["vec_env_rows_per_s"] > 0
    assert (ppo["ratio"] is None) == (len(measured) < 2)
    assert "PPO samples/s" in capsys.readouterr().out



def test_throughput_missing_peers_skip_with_a_reason(monkeypatch, capsys):
    """Without mpe2, or with VecEnvs that cannot be built (mozzie_envs.sb3 not written yet,
    SuperSuit missing), those parts are skipped with a message instead of failing the run."""
    import importlib.util

    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mpe2" else real_find_spec(name, *a))
    args = throughput.parse_args(["--no-memory", "--repeats", "1"])
    assert "mpe2 is not installed" in peers.run_mpe(args)["skipped"]

    def missing(config, num_envs, seed):
        raise ModuleNotFoundError("No module named 'mozzie_envs.sb3'")

    for name in list(ppo_throughput.PPO_BACKENDS):
        monkeypatch.setitem(ppo_throughput.PPO_BACKENDS, name, (name, missing))
    if args.ppo:  # stable-baselines3 importable
        ppo = ppo_throughput.run_ppo(args)
        assert ppo["ratio"] is None and all("ModuleNotFoundError" in b["skipped"]
                                            for b in ppo["backends"].values())
    out = capsys.readouterr().out
    assert "MPE simple_tag peer skipped" in out


# ---------------------------------------------------------------------------- swarm behaviour
def test_a_swarm_at_rest_meets_every_intruder_at_its_speed():
    """Static guardians hold their station: speed 0 after the warm-up, and each intruder met is
    met at v_T, outside the capture ball v0 < v_T (5.6), so none aligned."""
    from mozzie_envs.tasks import get_task
    from mozzie_eval.figures.swarm_behaviour import encounter_statistics, summary

    task = get_task("guardians-gamma0.9").with_config(**SHORT)
    stats = encounter_statistics(task, "Static:k_p=4,k_d=4", episodes=6)
    out = summary(stats)
    assert out["median_speed"] < 1e-3 and stats["speed"].size > 0
    assert out["intruders_met"] >= 1
    np.testing.assert_allclose(stats["encounter_speed"], task.config.intruder_speed, rtol=0.02)
    assert out["encounters_within_v0"] == 0.0 and out["p_align"] == 0.0
    assert stats["v0"] == pytest.approx(analysis.v0(0.9, task.config.alpha,
                                                    task.config.intruder_speed))


def test_the_observer_of_a_chunk_sees_each_step_with_the_episodes_still_played():
    from mozzie_eval.common.sweep import play_chunk

    seen = []
    config = tiny_config()
    _, steps, _ = play_chunk(config, Static(), 0, 3, 0, 3,
                             observe=lambda batch, playing: seen.append(playing.copy()))
    assert len(seen) == steps.max()
    assert [int(mask.sum()) for mask in seen] == [int((steps >= k).sum())
                                                  for k in range(1, steps.max() + 1)]


def test_swarm_trajectories_are_the_formed_swarm_at_the_tracking_frame_rate():
    """The last 5 s of the warm-up every 0.04 s; a static ring never moves, so every pair
    correlation is undefined (no direction of motion) and nothing interacts, while random
    swarming's pairs have correlations."""
    from mozzie_envs.tasks import get_task
    from mozzie_eval.figures.swarm_behaviour import alignment_statistics, swarm_trajectories

    task = get_task("guardians-gamma0.9")
    swarms = swarm_trajectories(task, "RandomSwarming:k_r=0.2", episodes=2)
    assert len(swarms) == 2 and swarms[0].dt == pytest.approx(0.04)
    assert swarms[0].positions.shape == (task.config.n_guardians, 125, 2)
    assert not np.allclose(swarms[0].positions, swarms[1].positions)  # two episodes
    stats = alignment_statistics(swarms)
    assert stats["swarms"] == 2 and stats["values"].size > 0
    assert 0.0 <= stats["above_r_star"]["estimate"] <= 1.0
    assert stats["mean_subgroup_size"]["estimate"] >= 1.0
    still = alignment_statistics(swarm_trajectories(task, "Static:k_p=4,k_d=4", episodes=1))
    assert still["values"].size == 0 or np.all(np.abs(still["values"]) <= 1.0)
