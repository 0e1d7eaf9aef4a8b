"""mozzie-tune: the K_r grid and CMA-ES search, resume, common random numbers, bounds, the
task-baselines file, and Orbiting/Circling as task baselines."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mozzie_envs.tasks import VALIDATION_OFFSET, get_task, tuned_baselines
from mozzie_eval import tune as tune_mod
from mozzie_eval.evaluate import evaluate
from mozzie_eval.policies import make_policy, parse_spec

TASK = get_task("guardians-gamma0.9")
#: A tiny budget: 2 episodes per evaluation, 2 generations of 3 candidates.
TINY = {"episodes": 2, "generations": 2, "popsize": 3, "seed": 7}


@pytest.fixture
def short_grid(monkeypatch):
    monkeypatch.setattr(tune_mod, "K_R_GRID", (0.1, 0.6))


def _without_time(result):
    return {k: v for k, v in result.items() if k != "seconds"}


def test_grid_and_cma_give_a_valid_spec_within_bounds(tmp_path, short_grid):
    result = tune_mod.tune(TASK, "RandomSwarming", tmp_path, **TINY)
    phases = [r["phase"] for r in result["history"]]
    assert phases[:3] == ["default", "grid", "grid"]
    assert phases.count("cma0") + phases.count("cma1") <= 6 and "cma1" in phases
    assert result["budget"]["evaluations_planned"] == 1 + 2 + 2 * 3
    name, kwargs = parse_spec(result["spec"])
    assert name == "RandomSwarming" and kwargs == result["params"]
    make_policy(result["spec"], "guardians", TASK.config).bind(TASK.config)  # playable
    space = tune_mod.search_space("RandomSwarming", TASK.config)
    for record in result["history"]:
        for key, value in record["params"].items():
            low, high = space[key]
            assert low <= value <= high, (key, value)
    best = max(r["estimate"] for r in result["history"])
    assert result["score"]["estimate"] == best
    assert result["validation_seed"] == TASK.seed + VALIDATION_OFFSET
    written = json.loads((tmp_path / "tune" / TASK.id / "RandomSwarming.json").read_text())
    assert written["spec"] == result["spec"]


def test_common_random_numbers_same_candidate_same_score():
    spec = "RandomSwarming:k_r=0.3,w=1.1"
    first = tune_mod.score_candidate(TASK, spec, "guardians", 3, 1)
    second = tune_mod.score_candidate(TASK, spec, "guardians", 3, 1)
    assert first == second
    # and it is the validation episodes, not the test episodes
    val = evaluate(TASK, spec, episodes=3, seed=TASK.seed + VALIDATION_OFFSET)
    assert first["estimate"] == val["score"]["estimate"]


def test_resume_continues_and_matches_an_uninterrupted_run(tmp_path, short_grid, monkeypatch):
    whole = tune_mod.tune(TASK, "Orbiting", tmp_path / "whole", **TINY)
    real = tune_mod.score_candidate
    calls = {"n": 0}

    def crashing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:  # inside the first CMA-ES generation
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_mod, "score_candidate", crashing)
    with pytest.raises(KeyboardInterrupt):
        tune_mod.tune(TASK, "Orbiting", tmp_path / "cut", **TINY)
    monkeypatch.setattr(tune_mod, "score_candidate", real)
    before = len(json.loads(json.dumps(_state_history(tmp_path / "cut"))))
    assert before == 2
    counted = {"n": 0}

    def counting(*args, **kwargs):
        counted["n"] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_mod, "score_candidate", counting)
    resumed = tune_mod.tune(TASK, "Orbiting", tmp_path / "cut", **TINY)
    assert counted["n"] == len(whole["history"]) - before  # continued, not restarted
    assert _without_time(resumed) == _without_time(whole)


def _state_history(out):
    import pickle

    with open(out / "tune" / TASK.id / "Orbiting.state.pkl", "rb") as handle:
        return pickle.load(handle)["history"]


def test_resume_with_other_settings_is_refused(tmp_path):
    tune_mod.tune(TASK, "Circling", tmp_path, episodes=2, generations=0, popsize=2)
    with pytest.raises(ValueError, match="other settings"):
        tune_mod.tune(TASK, "Circling", tmp_path, episodes=3, generations=0, popsize=2)


def test_decode_respects_bounds_and_feasibility():
    config = TASK.config
    for strategy in tune_mod.TUNABLE:
        space = tune_mod.search_space(strategy, config)
        for x in ([-1.0] * len(space), [2.0] * len(space), [0.5] * len(space)):
            params = tune_mod.decode(strategy, x, config)
            assert set(params) == set(space)
            for key, value in params.items():
                assert space[key][0] <= value <= space[key][1]
            make_policy(tune_mod.spec_string(strategy, params), "guardians",
                        config).bind(config)  # feasible: the strategy accepts it
    assert tune_mod.search_space("RandomSwarming", config)["c"][1] == pytest.approx(
        config.accel_limit / config.rho_s)  # (5.3)


def test_write_task_baselines_feeds_the_tasks(tmp_path):
    tune_mod.tune(TASK, "Circling", tmp_path, episodes=2, generations=1, popsize=2)
    path = tune_mod.write_task_baselines(tmp_path, tmp_path / "tuned.json")
    data = json.loads(path.read_text())
    spec = data["tasks"][TASK.name]["baselines"][0]["spec"]
    assert tuned_baselines(TASK.id, path) == (spec,)
    assert tuned_baselines("guardians-gamma0.9-v7", path) == ()  # another version: ignored
    with pytest.raises(ValueError, match="no tuning results"):
        tune_mod.collect_tuned(tmp_path / "empty")


@pytest.mark.parametrize("spec", ["Orbiting", "Circling"])
def test_orbiting_and_circling_are_task_baselines(spec):
    for name in ("guardians-gamma0.9", "guardians-gamma0.5", "guardians-latency"):
        assert spec in get_task(name).side().baselines
    result = evaluate(TASK, spec, episodes=4, seed=TASK.seed + VALIDATION_OFFSET)
    assert result["score"]["n"] == 4  # from the task's own start, through evaluate
    assert 0.0 <= result["score"]["estimate"] <= 1.0


@pytest.mark.parametrize("argv", [
    ["--task", "guardians-gamma0.9", "--strategy", "Nope"],
    ["--task", "no-such-task"],
    ["--task", "guardians-gamma0.9", "--episodes", "0"],
    ["--task", "pursuit-noisy"],
])
def test_bad_arguments_exit_2_with_one_line(argv, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mozzie_eval.tune", *argv, "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0], proc.stderr
