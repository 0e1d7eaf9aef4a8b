"""The task suite, policies by spec, and mozzie_eval.benchmark.evaluate (Python API and CLI
agree)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.mosquito import MatingModelConfig
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.tasks import METRICS, TASKS, get_task
from mozzie_eval.benchmark import evaluate as evaluate_cli
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import make_policy, model_algorithm, parse_spec, policy_label
from mozzie_eval.common.rollout import rollout
from mozzie_eval.common.sweep import capture_probability

SHORT_GUARDIANS = {"warmup": 2.0, "arrival_spread": 0.5, "intruder_distance": 3.0}


def _same(a: dict, b: dict) -> bool:
    """Equal metric dicts, NaN equal to NaN (a capture time without captures)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


# ------------------------------------------------------------------------------------ tasks
def test_suite_has_the_issue_tasks_with_valid_configs():
    expected = {"pursuit-intercept", "pursuit-noisy", "pursuit-tracking", "guardians-gamma0.9",
                "guardians-gamma0.5", "guardians-latency", "guardians-vs-intruders"}
    assert expected <= set(TASKS)
    config_types = {"pursuit": PursuitConfig, "guardians": GuardiansConfig,
                    "game": GuardiansConfig, "mating": MatingModelConfig}
    for task in TASKS.values():
        assert isinstance(task.config, config_types[task.family])
        assert task.id == f"{task.name}-v{task.version}"
        assert all(side.metric in METRICS for side in task.sides)
        json.dumps(task.to_dict(), default=str)  # JSON-friendly
        for side in task.sides:
            for spec in side.baselines:
                assert callable(make_policy(spec, side.team, task.config))


def test_tasks_fix_the_dissertation_conditions():
    assert get_task("guardians-gamma0.9").config.gamma == pytest.approx(0.9)
    assert get_task("guardians-gamma0.5").config.gamma == pytest.approx(0.5)
    slow = get_task("guardians-gamma0.5").config  # §5.3.3: Table 5.1's guardians, faster intruder
    assert slow.accel_limit == 2.7 and slow.intruder_speed == pytest.approx(4.02, abs=0.005)
    assert get_task("guardians-latency").config.latency == pytest.approx(0.17)
    noisy = get_task("pursuit-noisy").config
    assert noisy.accel_limit == 1.0 and noisy.noise == "hovercraft"
    assert get_task("pursuit-tracking").config.mode == "tracking"
    game = get_task("guardians-vs-intruders")
    assert game.teams == ("guardians", "intruders")
    assert game.config.intruders == "agents" and game.config.reward == "payoff"


def test_get_task_by_name_and_id_and_bad_names():
    assert get_task("pursuit-noisy") is get_task("pursuit-noisy-v1")
    with pytest.raises(ValueError, match="pursuit-noisy-v1"):
        get_task("pursuit-noisy-v7")
    for name, task in TASKS.items():  # every v0 id of a v1 or v2 task is stale, with the reason
        if task.version in (1, 2):
            with pytest.raises(ValueError, match=rf"stale version.*{name}-v{task.version}"
                                                 r".*perceived"):
                get_task(f"{name}-v0")
        if task.version == 2:  # the superseded v1 stays loadable, with a warning
            with pytest.warns(DeprecationWarning, match=rf"superseded by {name}-v2"):
                assert get_task(f"{name}-v1").version == 1
    assert get_task("mating-swarm-v0") is get_task("mating-swarm")
    with pytest.raises(ValueError, match="mating-swarm-v0"):
        get_task("mating-swarm-v1")
    with pytest.raises(ValueError, match="must be one of"):
        get_task("no-such-task")
    with pytest.raises(ValueError, match="team='target'"):
        get_task("pursuit-noisy").side("target")


# --------------------------------------------------------------------------------- policies
def test_parse_spec_and_policy_errors():
    assert parse_spec("RandomSwarming:k_r=0.2,w=1.0") == ("RandomSwarming",
                                                          {"k_r": 0.2, "w": 1.0})
    assert parse_spec("Static") == ("Static", {})
    with pytest.raises(ValueError, match="key=value"):
        parse_spec("Static:oops")
    with pytest.raises(ValueError, match="must be a model path or one of"):
        make_policy("NoSuchLaw", "pursuer")
    with pytest.raises(ValueError, match="no such model file"):
        model_algorithm("missing/model.zip")
    assert policy_label("runs/x/ppo_seed0/model.zip") == "ppo_seed0/model"


def test_pursuit_laws_get_the_command_limit_of_the_task():
    config = PursuitConfig(command_limit=4.0)
    assert make_policy("BioInspired", "pursuer", config).command_limit == 4.0


# --------------------------------------------------------------------------------- evaluate
def test_pursuit_evaluation_matches_a_direct_rollout():
    task = get_task("pursuit-noisy")
    result = evaluate(task, "BioInspired", episodes=20)
    direct = rollout(task.config, make_policy("BioInspired", "pursuer", task.config),
                     num_envs=20, seed=task.seed)
    assert result["score"]["estimate"] == pytest.approx(direct.returns.mean())
    assert result["metrics"]["p_cap"]["estimate"] == pytest.approx(
        direct.metrics["captured"].mean())
    assert result["metric"] == "return" and result["seed"] == task.seed


def test_guardian_evaluation_matches_capture_probability_for_any_worker_count():
    task = get_task("guardians-gamma0.9").with_config(**SHORT_GUARDIANS)
    one = evaluate(task, "RandomSwarming:k_r=0.2", episodes=6)
    two = evaluate(task, "RandomSwarming:k_r=0.2", episodes=6, workers=2)
    direct = capture_probability(task.config, make_policy("RandomSwarming:k_r=0.2", "guardians"),
                                 6, seed=task.seed, chunk=100)
    assert _same(one["metrics"], two["metrics"])
    assert one["score"]["estimate"] == direct.p_cap.estimate
    lo, hi = one["score"]["ci"]
    assert 0.0 <= lo <= one["score"]["estimate"] <= hi <= 1.0


def test_game_evaluation_is_zero_sum_and_sides_agree():
    task = get_task("guardians-vs-intruders").with_config(**SHORT_GUARDIANS)
    g = evaluate(task, "VelocityAlignment", team="guardians", opponent="BreakAway", episodes=4)
    i = evaluate(task, "BreakAway", team="intruders", opponent="VelocityAlignment", episodes=4)
    assert g["metric"] == "J_G" and i["metric"] == "J_I"
    assert g["score"]["estimate"] == pytest.approx(-i["score"]["estimate"])
    assert _same(g["metrics"], i["metrics"])


def test_cli_reproduces_the_python_api(tmp_path):
    for name, team, policy, opponent in [
            ("pursuit-tracking", None, "Naive:mu_star=0.4", None),
            ("guardians-latency", None, "VelocityAlignment", None),
            ("guardians-vs-intruders", "intruders", "Straight", "RandomSwarming:k_r=0.2")]:
        argv = ["--task", name, "--policy", policy, "--episodes", "3", "--out", str(tmp_path)]
        argv += ["--team", team] if team else []
        argv += ["--opponent", opponent] if opponent else []
        cli = evaluate_cli.main(argv)
        api = evaluate(name, policy, team=team, opponent=opponent, episodes=3)
        assert _same(cli["metrics"], api["metrics"])
        stem = evaluate_cli.output_stem(cli)
        saved = json.loads((tmp_path / "evaluate" / cli["task"] / f"{stem}.json").read_text())
        assert saved["score"]["estimate"] == pytest.approx(api["score"]["estimate"], nan_ok=True)
        rows = (tmp_path / "evaluate" / cli["task"] / f"{stem}.csv").read_text().splitlines()
        assert len(rows) == 1 + len(api["metrics"])


def test_evaluate_bad_input():
    with pytest.raises(ValueError, match="episodes"):
        evaluate("pursuit-noisy", "BioInspired", episodes=-1)
    with pytest.raises(ValueError, match="team"):
        evaluate("pursuit-noisy", "BioInspired", team="guardians")
    with pytest.raises(ValueError, match="intruders"):
        evaluate("guardians-vs-intruders", "VelocityAlignment", opponent="NoSuchIntruder",
                 episodes=1)


def test_metric_intervals_are_wilson_for_proportions():
    result = evaluate("pursuit-noisy", "PurePursuit", episodes=40)
    p = result["metrics"]["p_cap"]
    assert p["kind"] == "proportion" and p["n"] == 40
    assert p["ci"][0] < p["estimate"] < p["ci"][1] or p["estimate"] in (0.0, 1.0)
    assert np.isfinite(result["metrics"]["return"]["ci"]).all()
