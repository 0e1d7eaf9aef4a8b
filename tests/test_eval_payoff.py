"""Tests of ``mozzie_eval.figures.payoff_matrix`` (the §6.2.3 payoff game): the --quick run end to
end, J_G
against a direct computation from the environment, worker independence, and the consistency of
the capture / intrusion probabilities. All on --quick sizes (shortened episodes, N_P = 4)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from mozzie_baselines.guardians import Circling, Static, VelocityAlignment
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import PAYOFF_PRESETS, GuardiansConfig
from mozzie_eval.figures import payoff_matrix

GUARDIANS = list(payoff_matrix.DEFAULT_GUARDIANS)
INTRUDERS = list(payoff_matrix.INTRUDER_STRATEGIES)
STEM = "quick_intermediate_tauinf"


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """The default --quick run (4 × 3 cells, 6 episodes each) on one worker."""
    out = tmp_path_factory.mktemp("payoff")
    result = payoff_matrix.main(["--quick", "--workers", "1", "--out", str(out)])
    return out / "payoff_matrix", result


def load_json(directory):
    return json.loads((directory / f"{STEM}.json").read_text(encoding="utf-8"))


# ---------------------------------------------------------------------------------- end to end
def test_quick_run_writes_every_file_with_the_matrix_and_best_responses(quick_run):
    directory, _ = quick_run
    for suffix in (".md", "_jg.csv", "_probabilities.csv", ".json", ".png"):
        assert (directory / f"{STEM}{suffix}").is_file(), suffix
    assert (directory / f"{STEM}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(directory.glob(".*.tmp")), "no temporary files are left behind"

    data = load_json(directory)
    assert data["guardians"] == GUARDIANS and data["intruders"] == INTRUDERS
    assert data["game"]["preset"] == "intermediate" and data["game"]["eta"] == 0.5
    assert data["game"]["tau"] is None, "τ = ∞ is written as null (strict JSON)"
    assert data["version"] and data["episodes"] == 6
    config = data["cells"]["Static"]["grouped"]["config"]
    assert config["reward"] == "payoff" and config["intruders"] == "grouped"
    assert config["n_intruders"] == 3 and config["n_guardians"] == 4
    mean = np.array(data["matrix"]["mean"])
    assert mean.shape == (len(GUARDIANS), len(INTRUDERS))
    for r, g in enumerate(GUARDIANS):
        best = data["best_responses"][g]
        assert best["intruder"] == INTRUDERS[int(np.argmin(mean[r]))]
        assert best["j_g"] == pytest.approx(mean[r].min())
    worst = {g: mean[r].min() for r, g in enumerate(GUARDIANS)}
    assert data["security_strategy"] == max(worst, key=worst.get)

    with open(directory / f"{STEM}_jg.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [row["guardians"] for row in rows] == GUARDIANS
    for r, row in enumerate(rows):
        assert row["best_response"] == "/".join(data["best_responses"][GUARDIANS[r]]["ties"])
        for c, i in enumerate(INTRUDERS):
            assert float(row[i]) == pytest.approx(mean[r, c])
            assert float(row[f"{i}_ci_low"]) <= float(row[i]) <= float(row[f"{i}_ci_high"])
    with open(directory / f"{STEM}_probabilities.csv", newline="", encoding="utf-8") as handle:
        assert len(list(csv.DictReader(handle))) == (len(GUARDIANS) * len(INTRUDERS)
                                                     * len(payoff_matrix.PROBABILITIES))

    text = (directory / f"{STEM}.md").read_text(encoding="utf-8")
    assert "| guardians \\ intruders | random | grouped | adaptive | best response |" in text
    for g in GUARDIANS:
        assert f"| {g} |" in text


# ------------------------------------------------------------------------------ direct check
def direct_config(guardian: str, intruders: str) -> GuardiansConfig:
    """The cell's configuration built here by hand (not through the module)."""
    config = GuardiansConfig.from_nondimensional(0.9, 0.5, 4, n_intruders=3, reward="payoff",
                                                 intruders=intruders,
                                                 **PAYOFF_PRESETS["intermediate"],
                                                 **payoff_matrix.QUICK_ENV)
    if guardian == "Circling":
        config = GuardiansConfig.from_kwargs(config, guardian_init=Circling.guardian_init(config))
    return config


@pytest.mark.parametrize("guardian,intruders", [("Static", "adaptive"), ("Circling", "grouped")])
def test_mean_payoff_equals_a_direct_computation_on_the_same_seeds(quick_run, guardian,
                                                                   intruders):
    # Both policies are deterministic, so one batch of all 6 episodes (seeds 0 … 5) must give
    # what the chunked run gave. Stepping to the horizon leaves every episode done, and the
    # environment books nothing once an episode is done.
    config = direct_config(guardian, intruders)
    policy = {"Static": Static, "Circling": Circling}[guardian]().bind(config)
    policy.reset(seed=0)
    batch = GuardiansBatch(config, 6)
    obs = batch.reset(seed=0)
    for _ in range(config.max_steps):
        obs = batch.step(policy(obs)).obs
    j_g = -batch.metrics()["payoff"].sum(axis=1)

    cell = load_json(quick_run[0])["cells"][guardian][intruders]
    assert cell["j_g"]["mean"] == pytest.approx(j_g.mean(), abs=1e-12)
    np.testing.assert_allclose(cell["episode_j_g"], j_g, atol=1e-12)
    assert cell["j_g"]["n"] == 6
    assert cell["j_g"]["sd"] == pytest.approx(j_g.std(ddof=1))


def test_results_do_not_depend_on_the_number_of_workers(quick_run, tmp_path):
    # A 2 × 2 subset on two workers; each cell depends only on its own strategies and seeds.
    pooled = payoff_matrix.main(["--quick", "--workers", "2", "--out", str(tmp_path),
                                 "--guardians", "Static", "RandomSwarming",
                                 "--intruders", "random", "adaptive", "--no-plot"])
    inline = quick_run[1]["records"]
    for key, records in pooled["records"].items():
        for name, values in records.items():
            np.testing.assert_array_equal(values, inline[key][name], err_msg=f"{key} {name}")
    subset = json.loads((tmp_path / "payoff_matrix" / f"{STEM}.json").read_text("utf-8"))
    full = load_json(quick_run[0])
    for g in ("Static", "RandomSwarming"):
        for i in ("random", "adaptive"):
            assert subset["cells"][g][i]["j_g"] == full["cells"][g][i]["j_g"]
            assert subset["cells"][g][i]["probabilities"] == full["cells"][g][i]["probabilities"]


# ----------------------------------------------------------------------------- probabilities
def test_probabilities_are_consistent(quick_run):
    data = load_json(quick_run[0])
    eta, n_t = data["game"]["eta"], data["game"]["n_intruders"]
    for g in GUARDIANS:
        for i in INTRUDERS:
            cell = data["cells"][g][i]
            p = {name: q["successes"] for name, q in cell["probabilities"].items()}
            trials = cell["probabilities"]["p_intrusion"]["trials"]
            assert trials == data["episodes"] * n_t
            # An intruder captured before intruding leaves the game: it never intrudes.
            assert p["p_capture_before"] + p["p_intrusion"] <= trials
            assert p["p_capture_after"] <= p["p_intrusion"]
            assert p["p_capture"] == p["p_capture_before"] + p["p_capture_after"]
            for q in cell["probabilities"].values():
                assert q["ci"][0] <= q["estimate"] <= q["ci"][1]
            # τ = ∞: each intrusion is worth 1, each capture costs η (Fig. 6.1).
            assert cell["mean_intrusion_value"] == pytest.approx(
                n_t * cell["probabilities"]["p_intrusion"]["estimate"])
            assert cell["j_g"]["mean"] == pytest.approx(
                eta * cell["mean_captures"] - cell["mean_intrusion_value"])
    for records in quick_run[1]["records"].values():
        assert not (records["captured_before"] & records["intruded"]).any()
        assert not (records["captured_after"] & ~records["intruded"]).any()


# --------------------------------------------------------------------------------- the parts
def test_strategy_specs_and_cell_configs():
    assert payoff_matrix.parse_guardian("RandomSwarming:k_r=0.3, w=1.4") == (
        "RandomSwarming", {"k_r": 0.3, "w": 1.4})
    assert payoff_matrix.make_policy("RandomSwarming:k_r=0.3").k_r == 0.3
    with pytest.raises(ValueError, match="must be one of"):
        payoff_matrix.parse_guardian("Nope")
    with pytest.raises(ValueError, match="key=value"):
        payoff_matrix.parse_guardian("Static:k_p")
    base = payoff_matrix.base_config(0.9, 0.5, 4, 3, eta=2.0, tau=5.0)
    assert (base.reward, base.eta, base.payoff_tau, base.n_intruders) == ("payoff", 2.0, 5.0, 3)
    aligned = payoff_matrix.make_config(base, "VelocityAlignment", "grouped")
    assert aligned.alert and aligned.intruders == "grouped"
    assert isinstance(payoff_matrix.make_policy("VelocityAlignment"), VelocityAlignment)
    assert not payoff_matrix.make_config(base, "Static", "random").alert
    circling = payoff_matrix.make_config(base, "Circling:direction=-1", "adaptive")
    assert circling.guardian_init == Circling.guardian_init(base, direction=-1)
    with pytest.raises(ValueError, match="intruder strategy"):
        payoff_matrix.make_config(base, "Static", "agents")


def test_statistics_and_best_response_ties():
    stats = payoff_matrix.mean_interval(np.array([1.0, 2.0, 3.0, 4.0]))
    half = payoff_matrix.Z_95 * np.std([1, 2, 3, 4], ddof=1) / 2
    assert stats["mean"] == 2.5 and stats["ci"] == pytest.approx((2.5 - half, 2.5 + half))
    assert math.isnan(payoff_matrix.mean_interval(np.array([1.0]))["sd"])
    summaries = {("G", i): {"j_g": {"mean": m}, "episode_j_g": np.full(3, m)}
                 for i, m in (("a", -1.0), ("b", -3.0), ("c", -3.0))}
    best = payoff_matrix.best_responses(summaries, ["G"], ["a", "b", "c"])["G"]
    assert best["intruder"] == "b" and best["ties"] == ["b", "c"] and best["runner_up"] == "c"
    assert best["margin"]["mean"] == 0.0
    assert payoff_matrix.run_stem("costly_capture", 2.0, math.inf, False) == "costly_capture_tauinf"
    assert payoff_matrix.run_stem(None, 0.75, 5.0, True) == "quick_eta0.75_tau5"


def test_cli_options():
    args = payoff_matrix.parse_args(["--preset", "pure_guarding", "--tau", "inf"])
    assert args.eta == 0.0 and math.isinf(args.tau) and args.episodes == 200
    args = payoff_matrix.parse_args(["--eta", "0.75", "--tau", "5", "--quick"])
    assert args.preset is None and args.eta == 0.75 and args.n_guardians == 4
    for bad in (["--preset", "intermediate", "--eta", "1"], ["--tau", "0"],
                ["--guardians", "Static", "Static"], ["--guardians", "Static:k_p=oops"],
                ["--intruders", "schedule"]):
        with pytest.raises(SystemExit):
            payoff_matrix.parse_args(bad)
