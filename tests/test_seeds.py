"""Learned results over training seeds: recipes, IQM with its bootstrap interval, the
probability of improvement and the normalised score (mozzie_eval.benchmark.seeds)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rliable")

from mozzie_eval.benchmark import seeds  # noqa: E402


def _row(folder, estimate, low, high, higher=True):
    return {"kind": "learned", "run": str(folder), "policy": f"PPO ({folder.name})",
            "higher_is_better": higher,
            "score": {"estimate": estimate, "ci": [low, high]}}


def test_a_recipe_is_its_runs_without_their_seed():
    assert seeds.recipe_name("runs/t/ppo_guardians_seed12") == "ppo_guardians"
    assert seeds.recipe_name("planner_dagger_seed0") == "planner_dagger"
    assert seeds.recipe_name("no_suffix") == "no_suffix"


def test_iqm_is_the_interquartile_mean_and_its_interval_holds_the_seeds():
    scores = np.array([0.1, 0.5, 0.52, 0.55, 0.9, 0.6, 0.58, 0.51])
    iqm, (low, high) = seeds.iqm_interval(scores)
    ordered = np.sort(scores)
    assert iqm == pytest.approx(ordered[2:6].mean())
    assert ordered[0] <= low <= iqm <= high <= ordered[-1]
    assert seeds.iqm_interval(scores) == (iqm, [low, high])  # seeded: reproducible


def test_probability_of_improvement_counts_seeds_above_the_reference():
    assert seeds.probability_of_improvement(np.array([0.7, 0.8, 0.2]), 0.5, True) == \
        pytest.approx(2 / 3)
    assert seeds.probability_of_improvement(np.array([3.0, 5.0]), 4.0, False) == 0.5
    assert seeds.probability_of_improvement(np.array([0.5]), 0.5, True) == 0.5


def test_recipe_rows_group_seeds_and_compare_with_the_best_bio_inspired(tmp_path):
    for name, warm in (("dagger_seed0", {"teacher": "Planner"}), ("dagger_seed1",
                                                                   {"teacher": "Planner"}),
                       ("scratch_seed0", None)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "run.json").write_text(json.dumps({"warm_start": warm}))
    rows = [_row(tmp_path / "dagger_seed0", 0.75, 0.70, 0.80),
            _row(tmp_path / "dagger_seed1", 0.65, 0.60, 0.70),
            _row(tmp_path / "scratch_seed0", 0.30, 0.25, 0.35),
            {"kind": "scripted", "policy": "Orbiting", "higher_is_better": True,
             "score": {"estimate": 0.36, "ci": [0.33, 0.39]}}]
    scripted = rows[-1]
    out = {s["recipe"]: s for s in seeds.recipe_rows(rows, scripted, {"estimate": 1.0})}
    dagger, scratch = out["dagger"], out["scratch"]
    assert dagger["seeds"] == 2 and dagger["iqm"] == pytest.approx(0.70)
    assert dagger["warm_start"] == ["DAgger from Planner"]
    assert dagger["poi"] == 1.0 and dagger["clear"] == 2
    assert dagger["normalised_iqm"] == pytest.approx((0.70 - 0.36) / (1.0 - 0.36))
    assert scratch["warm_start"] == ["from scratch"] and scratch["clear"] == 0
    table = seeds.recipe_table(list(out.values()), scripted)
    assert any(line.startswith("| dagger | DAgger from Planner | 2 |") for line in table)
    assert seeds.recipe_table([], scripted) == []
