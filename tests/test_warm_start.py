"""mozzie_train.warm_start: behaviour cloning with DAgger from a scripted teacher, the critic
warm-up, and their path through mozzie-train. Tiny networks and budgets keep it to seconds."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from mozzie_envs.sb3 import SharedVecEnv  # noqa: E402
from mozzie_eval.policies import make_policy  # noqa: E402
from mozzie_train.warm_start import (  # noqa: E402
    WARM_START_DEFAULTS,
    FrozenActor,
    Kickstart,
    actor_parameters,
    behaviour_clone,
    check_warm_start,
    teacher_spec,
)
from tests.test_train import quick, short  # noqa: E402

torch.set_num_threads(1)

TASK = "guardians-strategy-gamma0.9"
SMALL = {"teacher": "VelocityAlignment", "samples": 600, "dagger_rounds": 1, "epochs": 30,
         "batch_size": 200, "learning_rate": 3e-3, "log_std": -2.0}


def _model(task):
    venv = SharedVecEnv(task.config, 2, seed=0, action_repeat=task.action_repeat)
    return PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
               policy_kwargs={"net_arch": [32]})


def _teacher(task):
    return make_policy("VelocityAlignment", "guardians", task.config).bind(task.config)


def _gap(model, teacher, obs):
    """Mean squared distance of the policy's mean action from the teacher's."""
    with torch.no_grad():
        mean = model.policy.get_distribution(torch.as_tensor(obs)).mode().numpy()
    return float(np.mean((np.clip(mean, -1, 1) - teacher.reset(0)(obs)) ** 2))


# --------------------------------------------------------------------------------- settings
def test_settings_fill_their_defaults_and_refuse_bad_ones():
    assert check_warm_start(None, "ppo") is None
    full = check_warm_start({"teacher": "Orbiting"}, "ppo")
    assert full == {**WARM_START_DEFAULTS, "teacher": "Orbiting"}
    for bad, match in (({"teacher": "Orbiting", "round": 2}, r"\['round'\]"),
                       ({}, "warm_start.teacher=None"),
                       ({"teacher": "Orbiting", "samples": 0}, "warm_start.samples=0"),
                       ({"teacher": "Orbiting", "epochs": 1.5}, "warm_start.epochs=1.5"),
                       ({"teacher": "Orbiting", "learning_rate": -1}, "learning_rate=-1"),
                       ({"teacher": "Orbiting", "log_std": float("nan")}, "log_std=nan"),
                       ("Orbiting", "must be a mapping")):
        with pytest.raises(ValueError, match=match):
            check_warm_start(bad, "ppo")
    with pytest.raises(ValueError, match="PPO, not 'sac'"):
        check_warm_start({"teacher": "Orbiting"}, "sac")
    both = check_warm_start({"teacher": {"guardians": "Circling", "intruders": "BreakAway"}},
                            "ppo")
    assert teacher_spec(both, "intruders") == "BreakAway"
    assert teacher_spec(full, "guardians") == "Orbiting"
    with pytest.raises(ValueError, match="no teacher for team 'pursuer'"):
        teacher_spec(both, "pursuer")
    with pytest.raises(ValueError, match="mapping of team names"):
        check_warm_start({"teacher": {"guardians": 3}}, "ppo")


# ------------------------------------------------------------------------ behaviour cloning
def test_cloning_brings_the_policy_to_the_teacher_and_sets_the_noise():
    task = short(TASK)
    model, teacher = _model(task), _teacher(task)
    obs = SharedVecEnv(task.config, 4, seed=123, action_repeat=task.action_repeat).reset()
    before = _gap(model, teacher, obs)
    report = behaviour_clone(model, teacher, check_warm_start(SMALL, "ppo"), seed=0)
    after = _gap(model, teacher, obs)
    assert after < 0.5 * before, (before, after)
    assert [r["pairs"] for r in report["rounds"]] == [600, 1200]  # DAgger aggregates
    assert report["rounds"][0]["student_mse"] is None
    assert report["rounds"][1]["student_mse"] >= 0
    assert torch.allclose(model.policy.log_std, torch.full_like(model.policy.log_std, -2.0))


def test_the_same_seed_clones_the_same_policy():
    task = short(TASK)
    settings = check_warm_start({**SMALL, "epochs": 2}, "ppo")
    params = []
    for _ in range(2):
        model = _model(task)
        behaviour_clone(model, _teacher(task), settings, seed=5)
        params.append(torch.cat([p.detach().flatten() for p in model.policy.parameters()]))
    assert torch.equal(params[0], params[1])


# ------------------------------------------------------------------------- critic warm-up
def test_the_critic_warm_up_changes_only_the_value_function():
    task = short(TASK)
    model = _model(task)
    policy = model.policy
    actor = actor_parameters(policy)
    value = [p for p in policy.parameters() if all(p is not a for a in actor)]
    assert value and any(p is policy.log_std for p in actor)
    assert all(any(p is v for v in value) for p in policy.value_net.parameters())
    before_actor = [p.detach().clone() for p in actor]
    before_value = [p.detach().clone() for p in value]
    model.learn(128, callback=FrozenActor(until=10_000))
    assert all(torch.equal(a, b) for a, b in zip(actor, before_actor, strict=True))
    assert any(not torch.equal(v, b) for v, b in zip(value, before_value, strict=True))
    assert all(p.requires_grad for p in policy.parameters())  # thawed at the end


def test_the_actor_learns_again_after_the_warm_up():
    task = short(TASK)
    model = _model(task)
    actor = actor_parameters(model.policy)
    before = [p.detach().clone() for p in actor]
    model.learn(256, callback=FrozenActor(until=64))  # frozen for the first of 4 rollouts
    assert any(not torch.equal(a, b) for a, b in zip(actor, before, strict=True))


# ---------------------------------------------------------------------------- kickstarting
def test_the_kickstart_weight_fades_linearly_to_zero():
    kick = Kickstart(None, check_warm_start({**SMALL, "kickstart_timesteps": 1000}, "ppo"), 0)
    assert [kick.weight(t) for t in (0, 250, 1000, 5000)] == [1.0, 0.75, 0.0, 0.0]
    off = Kickstart(None, check_warm_start(SMALL, "ppo"), 0)
    assert off.weight(0) == 0.0


def test_kickstarting_pulls_the_policy_to_the_teacher_between_ppo_updates():
    """PPO itself barely moves (learning rate 1e-12): what brings the policy to the teacher is
    the cloning loss on the rollouts; during the critic warm-up it waits."""
    task = short(TASK)
    obs = SharedVecEnv(task.config, 4, seed=123, action_repeat=task.action_repeat).reset()
    settings = check_warm_start({**SMALL, "kickstart_timesteps": 10_000, "kickstart_epochs": 20},
                                "ppo")
    model = _model(task)
    model.learning_rate = 1e-12
    model._setup_lr_schedule()
    before = _gap(model, _teacher(task), obs)
    model.learn(256, callback=[FrozenActor(until=64), Kickstart(_teacher(task), settings, 0)])
    after = _gap(model, _teacher(task), obs)
    alone = _model(task)
    alone.learning_rate = 1e-12
    alone._setup_lr_schedule()
    alone.learn(256)
    assert after < 0.7 * before and _gap(alone, _teacher(task), obs) > 0.95 * before


# ---------------------------------------------------------------------------- mozzie-train
def test_a_warm_started_run_records_the_clone_and_validates_it_first(tmp_path):
    hp = {"warm_start": {**SMALL, "critic_timesteps": 128}}
    result = quick(short(TASK), run_dir=tmp_path / "run", hyperparams=hp)
    meta = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    assert meta["hyperparams"]["warm_start"]["teacher"] == "VelocityAlignment"
    assert meta["hyperparams"]["warm_start"]["critic_timesteps"] == 128
    assert [r["round"] for r in meta["warm_start"]["rounds"]] == [0, 1]
    curve = json.loads((result.run_dir / "evaluations.json").read_text(encoding="utf-8"))
    assert [r["timesteps"] for r in curve["evaluations"]][:1] == [0]  # the clone, before PPO
    assert result.num_timesteps >= 256


def test_a_pursuer_clones_a_pursuit_law(tmp_path):
    hp = {"warm_start": {**SMALL, "teacher": "SlidingMode"}}
    result = quick(short("pursuit-intercept"), run_dir=tmp_path / "run", hyperparams=hp)
    meta = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    rounds = meta["warm_start"]["rounds"]
    assert rounds[-1]["fit_mse"] < 0.1 and rounds[-1]["pairs"] == 1200


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_the_game_clones_each_team_from_its_own_teacher(tmp_path):
    from mozzie_train.game import train_game
    from tests.test_train_game import SHORT_GAME, TINY

    teachers = {"guardians": "Circling", "intruders": "BreakAway"}
    hp = {**TINY, "warm_start": {**SMALL, "teacher": teachers, "dagger_rounds": 0}}
    train_game(SHORT_GAME, "ppo", rounds=1, timesteps=64, run_dir=tmp_path / "game",
               hyperparams=hp, tensorboard=False, episodes=2)
    for team in teachers:
        meta = json.loads((tmp_path / "game" / f"round0_{team}" / "run.json").read_text(
            encoding="utf-8"))
        assert meta["warm_start"]["rounds"][0]["pairs"] == 600


def test_a_warm_start_is_refused_for_off_policy_algorithms_and_unknown_teachers(tmp_path):
    with pytest.raises(ValueError, match="PPO, not 'sac'"):
        quick(short(TASK), "sac", run_dir=tmp_path / "a",
              hyperparams={"warm_start": {"teacher": "VelocityAlignment"}})
    with pytest.raises(ValueError, match="Teleport"):
        quick(short(TASK), run_dir=tmp_path / "b",
              hyperparams={"warm_start": {"teacher": "Teleport"}})
    assert not (tmp_path / "b").exists()  # refused before the run directory is made
