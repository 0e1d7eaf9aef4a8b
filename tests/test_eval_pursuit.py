"""End-to-end tests of the pursuit evaluation: rollout, the Table 4.2 script, throughput, io."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from mozzie_baselines.pursuit import BioInspired, Naive
from mozzie_envs.pursuit.batch import PURSUER, TARGET
from mozzie_envs.pursuit.config import FIG_4_6_INITIAL_STATE, PursuitConfig
from mozzie_eval.common.io import (
    to_jsonable,
    write_json_atomic,
    write_text_atomic,
    write_with_atomic,
)
from mozzie_eval.common.rollout import rollout
from mozzie_eval.figures import pursuit_table
from mozzie_eval.speed import throughput
from mozzie_eval.speed.targets import evaluate_targets, format_targets

CONDITIONS = {"ideal", "saturated", "saturated+noise", "near_miss"}
LAWS = {"BioInspired", "PartialStability", "SlidingMode", "Naive1", "Naive2", "PurePursuit",
        "ProportionalNavigation"}
FIG_4_6 = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE)


# ------------------------------------------------------------------------------------ rollout
def test_rollout_batch_equals_single_episodes():
    """Episodes of one batch end at different steps; each must match its own B = 1 rollout."""
    config = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, noise="hovercraft",
                           accel_limit=1.0)
    batch = rollout(config, BioInspired(), num_envs=3, seed=5)
    assert len(set(batch.steps.tolist())) > 1, "the test needs episodes of different lengths"
    for b in range(3):
        single = rollout(config, BioInspired(), num_envs=1, seed=5 + b)
        assert batch.steps[b] == single.steps[0]
        for name, values in single.metrics.items():
            np.testing.assert_allclose(batch.metrics[name][b], values[0], rtol=1e-12,
                                       err_msg=name)


def test_rollout_trace_ends_at_the_close_encounter():
    result = rollout(FIG_4_6, Naive(mu_star=0.7), record=True)
    trace, k = result.trace, int(result.steps[0])
    assert result.metrics["captured"][0] == 1.0
    assert trace["time"][-1] == pytest.approx(k * FIG_4_6.dt)
    assert result.metrics["T_cap"][0] == pytest.approx(k * FIG_4_6.dt)
    assert trace["valid"][:, 0].all() and trace["pos"].shape == (k + 1, 1, 2, 2)
    assert trace["command"].shape == (k, 1, 2)
    # The recorded state is the true LOS state of the recorded positions, and r < r0 at the end.
    gap = trace["pos"][:, 0, TARGET] - trace["pos"][:, 0, PURSUER]
    np.testing.assert_allclose(np.hypot(*gap.T), trace["state"][:, 0, 0], rtol=1e-12)
    assert trace["state"][-1, 0, 0] < FIG_4_6.capture_radius <= trace["state"][-2, 0, 0]
    # Naive 2 commands μ_P = μ* throughout, and the energies start from zero.
    np.testing.assert_allclose(trace["command"][:, 0, 0], 0.7)
    assert trace["E_tot"][0, 0] == 0.0
    assert trace["E_tot"][-1, 0] == pytest.approx(result.metrics["E_tot"][0])


def test_rollout_trace_is_nan_after_an_episode_ends():
    config = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, noise="hovercraft")
    result = rollout(config, BioInspired(), num_envs=4, seed=0, record=True)
    trace = result.trace
    for b, k in enumerate(result.steps):
        assert trace["valid"][: k + 1, b].all() and not trace["valid"][k + 1:, b].any()
        assert np.isfinite(trace["pos"][: k + 1, b]).all()
        assert np.isnan(trace["pos"][k + 1:, b]).all()
        assert np.isnan(trace["command"][k:, b]).all()


# ------------------------------------------------------------------------------- pursuit table
@pytest.fixture(scope="module")
def table_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    # A coarse control period keeps this smoke run short; the figures are checked below.
    report = pursuit_table.main(["--out", str(out), "--seeds", "2", "--dt", "0.01"])
    return out / "pursuit_table", report


def test_table_writes_every_file(table_run):
    folder, _ = table_run
    names = {"pursuit_table.csv", "pursuit_table.json", "pursuit_table.md", "trajectories.png",
             "fig4_6_ideal.png", "fig4_6_saturated.png", "fig4_6_saturated_noise.png",
             "fig4_7_near_miss.png"}
    assert {p.name for p in folder.iterdir()} == names  # and no temporary files left over
    for name in names:
        if name.endswith(".png"):
            assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    markdown = (folder / "pursuit_table.md").read_text(encoding="utf-8")
    assert all(law in markdown for law in LAWS) and "Table 4.2" in markdown


def test_table_csv_has_every_condition_and_law(table_run):
    folder, _ = table_run
    with open(folder / "pursuit_table.csv", encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {(r["condition"], r["law"]) for r in rows} == {(c, law) for c in CONDITIONS
                                                            for law in LAWS}
    noisy = [r for r in rows if r["condition"] == "saturated+noise"]
    assert all(r["n"] == "2" for r in noisy)
    naive2 = next(r for r in rows if r["condition"] == "ideal" and r["law"] == "Naive2")
    assert float(naive2["mu_max_mean"]) == pytest.approx(0.7)  # the μ* = 0.7 row


def test_table_json_matches_a_direct_rollout(table_run):
    folder, report = table_run
    saved = json.loads((folder / "pursuit_table.json").read_text(encoding="utf-8"))
    assert saved == to_jsonable(report)  # main() returns what it wrote
    assert set(saved["conditions"]) == CONDITIONS
    assert saved["version"] and saved["table_4_2"]["rows"]["BioInspired"][0] == 0.81
    entry = saved["conditions"]["saturated+noise"]
    assert set(entry["laws"]) == LAWS and entry["num_envs"] == 2
    # The written configuration alone re-makes the numbers.
    config = PursuitConfig.from_kwargs(**entry["config"])
    assert config.noise == "hovercraft" and config.accel_limit == 1.0
    direct = rollout(config, BioInspired(command_limit=config.command_limit), num_envs=2,
                     seed=entry["seed"])
    law = entry["laws"]["BioInspired"]
    for name in ("mu_max", "U_max", "E_mu", "E_tot", "E_tot_applied", "T_cap"):
        np.testing.assert_allclose(law["per_episode"][name], direct.metrics[name], rtol=1e-12)
        assert law["mean"][name] == pytest.approx(float(np.mean(direct.metrics[name])), rel=1e-12)
    assert law["sd"]["E_tot"] == pytest.approx(float(np.std(direct.metrics["E_tot"], ddof=1)))
    near_miss = saved["conditions"]["near_miss"]
    assert near_miss["config"]["mode"] == "tracking" and near_miss["num_envs"] == 1
    # --dt sets the deterministic conditions' control period; the noise keeps its 10 ms sample.
    assert near_miss["config"]["dt"] == saved["conditions"]["ideal"]["config"]["dt"] == 0.01
    assert entry["config"]["dt"] == pursuit_table.NOISE_DT


def _near_miss(law: str, dt: float, horizon: float) -> dict[str, float]:
    config = dataclasses.replace(pursuit_table.condition_configs(dt)[pursuit_table.NEAR_MISS],
                                 max_time=horizon)
    law_ = pursuit_table.make_law(pursuit_table.law_specs()[law], config)
    metrics = rollout(config, law_).metrics
    return {name: float(metrics[name][0]) for name in ("J", "E_tot")}


def test_near_miss_figures_have_converged_at_the_table_dt():
    """Fig. 4.7 through the pass and 0.8 s after it: the table's dt agrees with dt/2 within 1 %.

    SlidingMode converges last of the laws of the text (the others agree within 0.1 % here);
    at dt = 0.002 its E_tot is still 10 % high, and at dt = 0.01 it leaves the target at the
    pass, commanding the limit on both axes: a sampling artefact, not the law.
    """
    law, dt, horizon = "SlidingMode", pursuit_table.CONTROL_DT, 3.5
    table, finer = _near_miss(law, dt, horizon), _near_miss(law, dt / 2, horizon)
    for name in ("J", "E_tot"):
        assert table[name] == pytest.approx(finer[name], rel=0.01), name
    assert _near_miss(law, 0.002, horizon)["E_tot"] > 1.08 * finer["E_tot"]
    assert _near_miss(law, 0.01, horizon)["E_tot"] > 10 * finer["E_tot"]


def test_table_summary_handles_no_capture():
    metrics = {name: np.array([1.0, 3.0]) for name in pursuit_table.METRICS}
    metrics["captured"] = np.array([0.0, 0.0])
    metrics["T_cap"] = np.array([np.nan, np.nan])
    summary = pursuit_table.summarise(metrics)
    assert summary["captured"] == 0 and math.isnan(summary["mean"]["T_cap"])
    assert summary["mean"]["E_tot"] == 2.0 and summary["sd"]["E_tot"] == pytest.approx(math.sqrt(2))
    assert pursuit_table._cell(summary, "T_cap") == "—"


# ---------------------------------------------------------------------------------- throughput
def test_throughput_smoke(tmp_path, capsys):
    """Both envs at tiny sizes, with the MPE peer (when installed), the memory subprocess and the
    summary; PPO has its own test (tests/test_eval_guardians.py)."""
    report = throughput.main(["--out", str(tmp_path), "--sizes", "1", "4", "--steps", "5",
                              "--repeats", "2", "--mpe-steps", "5", "--memory-envs", "8",
                              "--no-ppo", "--np-curve", "4", "12", "--np-agents", "48"])
    saved = json.loads((tmp_path / "throughput" / "pursuit.json").read_text(encoding="utf-8"))
    assert [row["num_envs"] for row in saved["pursuit"]] == [1, 4]
    for row in saved["pursuit"]:
        assert row["env_steps_per_s"] > 0 and len(row["seconds"]) == 2
        assert row["agent_steps_per_s"] == pytest.approx(2 * row["env_steps_per_s"])
    assert [row["num_envs"] for row in saved["peer"]["rows"]] == [1, 4]
    assert saved["machine"]["numpy"] == np.__version__ and report["machine"]["cpu_count"] >= 1
    out = capsys.readouterr().out
    assert "env-steps/s" in out and "targets" in out

    summary = json.loads((tmp_path / "throughput" / "summary.json").read_text(encoding="utf-8"))
    assert summary == json.loads(json.dumps(to_jsonable(report["summary"])))
    assert summary["machine"]["libraries"]["numpy"] == np.__version__
    assert summary["settings"]["sizes"] == [1, 4] and summary["ppo"] == {"skipped": "--no-ppo"}
    assert [row["num_envs"] for row in summary["pursuit"]] == [1, 4]
    memory = summary["memory"]
    assert memory["num_envs"] == 8 and 0 <= memory["final_growth_bytes"] <= memory[
        "peak_growth_bytes"]
    names = [t["name"] for t in summary["targets"]]
    assert len(names) == 6 and {t["status"] for t in summary["targets"]} <= {"PASS", "FAIL", "SKIP"}
    # Tiny sizes: nothing batched (B >= 1024), no B curve and memory not at B = 8192, so those
    # are skipped.
    assert [t["status"] for t in summary["targets"] if "B >= 1024" in t["name"]] == ["SKIP"] * 2
    assert summary["targets"][2]["status"] == "SKIP" and "not both" in summary["targets"][2][
        "detail"]
    guardians = json.loads((tmp_path / "throughput" / "guardians.json").read_text(
        encoding="utf-8"))
    assert guardians["copy"] is False and all(row["interleaved"] for row in guardians["guardians"])
    assert summary["targets"][-2]["status"] == "SKIP" and "B = 8" in summary["targets"][-2][
        "detail"]
    assert summary["targets"][-1]["status"] in ("PASS", "FAIL")  # the N_P curve, 12 over 4
    face = summary["targets"][1]
    if summary["machine"]["libraries"]["mpe2"] is None:
        assert "skipped" in summary["mpe"] and face["status"] == "SKIP"
    else:
        (mpe,) = summary["mpe"]["rows"]
        assert mpe["steps"] == 5 and mpe["agent_steps_per_s"] == pytest.approx(
            11 * mpe["env_steps_per_s"])
        assert face["status"] in ("PASS", "FAIL") and face["value"] == pytest.approx(
            summary["parallel_env"][0]["agent_steps_per_s"] / mpe["agent_steps_per_s"])


def test_throughput_targets_are_checked_on_one_runs_numbers():
    def rows(**rates):
        return [{"num_envs": int(b[1:]), "env_steps_per_s": r, "agent_steps_per_s": 10 * r}
                for b, r in rates.items()]

    mpe = {"rows": [{"num_envs": 1, "env_steps_per_s": 500.0, "agent_steps_per_s": 5_500.0}]}
    memory = {"num_envs": 8192, "peak_growth_bytes": 2**29, "final_growth_bytes": 2**28}
    targets = evaluate_targets(
        rows(b32=9e6, b1024=6e5, b8192=4e5), rows(b1=1e4, b1024=2e5, b8192=1.9e5),
        rows(b1=3e3), mpe, memory)
    assert [t["status"] for t in targets] == ["PASS", "FAIL", "PASS", "PASS", "PASS"]
    assert targets[0]["value"] == pytest.approx(2e6 / 5_500) and "B = 1024" in targets[0]["detail"]
    assert targets[1]["value"] == pytest.approx(3e4 / 5_500)
    assert targets[2]["value"] == pytest.approx(0.95)  # the B curve: 8192 over 1024
    assert targets[3]["value"] == 6e5  # the best B >= 1024, not the B = 32 row
    assert targets[4]["value"] == 0.5
    failing = evaluate_targets(rows(b1024=4e5), rows(b1024=2e5, b8192=1e5), None,
                               None, {**memory, "peak_growth_bytes": 2**30})
    assert [t["status"] for t in failing] == ["SKIP", "SKIP", "FAIL", "FAIL", "FAIL"]
    assert failing[2]["value"] == pytest.approx(0.5)
    text = format_targets(targets + failing)
    assert text.count("PASS") == 4 and "target ≥ 300×" in text and "target < 1 GiB" in text
    assert "0.95× (target ≥ 0.9×)" in text


def test_throughput_quick_shrinks_only_defaults():
    quick = throughput.parse_args(["--quick", "--steps", "7", "--no-ppo"])
    assert quick.sizes == [1, 1024] and quick.steps == 7 and quick.mpe_steps == 7
    assert quick.repeats == 3 and quick.guardians_steps == 7 and not quick.ppo
    assert quick.curve_rounds == 3 and throughput.parse_args([]).curve_rounds == 20
    full = throughput.parse_args([])
    assert full.sizes == [1, 32, 1024, 8192] and full.steps == 500 and full.ppo_timesteps == 20_000
    with pytest.raises(SystemExit):
        throughput.parse_args(["--ppo-envs", "0"])


# ------------------------------------------------------------------------------------------ io
def test_atomic_writes_leave_only_the_target(tmp_path):
    target = tmp_path / "sub" / "out.json"
    write_json_atomic(target, {"a": np.float64(1.5), "nan": float("nan"), "arr": np.arange(3)})
    assert json.loads(target.read_text()) == {"a": 1.5, "nan": None, "arr": [0, 1, 2]}
    write_text_atomic(target, "replaced\n")
    assert target.read_text() == "replaced\n"
    assert [p.name for p in target.parent.iterdir()] == ["out.json"]


def test_failed_atomic_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    write_text_atomic(target, "old")

    def broken(handle):
        handle.write(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_with_atomic(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
