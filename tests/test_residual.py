"""Residual policies (mozzie_envs.residual, mozzie_train.residual): a scripted base plus a
learned correction, trained by mozzie-train's ``residual`` hyperparameter and played back as the
composed policy. Tiny budgets keep it to seconds."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from mozzie_envs.residual import (  # noqa: E402
    RESIDUAL_ATTRIBUTE,
    ResidualPolicy,
    compose,
    residual_settings,
)
from mozzie_envs.sb3 import SharedVecEnv  # noqa: E402
from mozzie_envs.tasks import get_task  # noqa: E402
from mozzie_eval.benchmark.evaluate import evaluate  # noqa: E402
from mozzie_eval.benchmark.policies import make_policy  # noqa: E402
from mozzie_eval.common.sweep import prepare_policy  # noqa: E402
from mozzie_train.residual import ResidualVecEnv, check_residual, zero_residual  # noqa: E402
from mozzie_train.sb3 import check_hyperparams  # noqa: E402
from tests.test_train import quick, short  # noqa: E402

torch.set_num_threads(1)

#: A pursuit task whose episodes end within 2 s, with the Replanner (a base with memory).
TASK = "pursuit-noisy"


def _base(task, spec="Replanner", seed=0):
    return prepare_policy(make_policy(spec, "pursuer", task.config), task.config, seed)


def _zero_model(task):
    model = PPO("MlpPolicy", SharedVecEnv(task.config, 2, seed=0), n_steps=16, batch_size=16,
                seed=0, policy_kwargs={"net_arch": [16]})
    zero_residual(model, "Replanner", 0.2)
    return model


def test_compose_adds_the_scaled_correction_and_clips_to_the_action_box():
    base = np.array([[0.5, -0.9], [1.0, 0.0]])
    out = compose(base, np.array([[1.0, -1.0], [0.5, 0.25]]), 0.2)
    np.testing.assert_allclose(out, [[0.7, -1.0], [1.0, 0.05]], atol=1e-7)
    assert out.dtype == np.float64


def test_a_zero_residual_plays_exactly_its_base():
    task = short(TASK)
    policy = prepare_policy(ResidualPolicy(make_policy("Replanner", "pursuer", task.config),
                                           _zero_model(task), 0.2), task.config, 3)
    base = _base(task, seed=3)
    obs = np.random.default_rng(0).normal(size=(6, 5)).astype(np.float32)
    for _ in range(3):  # the base's memory moves on the same way in both
        np.testing.assert_array_equal(policy(obs), compose(base(obs), np.zeros((6, 2)), 0.2))


def test_the_training_environment_applies_the_base_at_every_step_with_its_memory_per_row():
    """Zero corrections in ResidualVecEnv give the trajectory of the base played directly
    (with its memory restarted for each row's new episode), through the autoresets."""
    task = short(TASK)
    wrapped = ResidualVecEnv(SharedVecEnv(task.config, 4, seed=0), _base(task), 0.2)
    direct, base = SharedVecEnv(task.config, 4, seed=0), _base(task)
    obs_w, obs_d = wrapped.reset(), direct.reset()
    ends = 0
    for _ in range(400):  # 2 s episodes of 200 steps: every row resets at least once
        if direct._started.any():
            base.reset_rows(direct._started)
        obs_w, rew_w, done_w, _ = wrapped.step(np.zeros((4, 2), np.float32))
        obs_d, rew_d, done_d, _ = direct.step(np.clip(base(obs_d), -1, 1))
        np.testing.assert_array_equal(obs_w, obs_d)
        np.testing.assert_array_equal(rew_w, rew_d)
        ends += int(done_d.sum())
    assert ends >= 4


def test_a_full_correction_moves_the_action_by_its_scale():
    task = short(TASK)
    env = SharedVecEnv(task.config, 1, seed=0)
    wrapped, base = ResidualVecEnv(env, _base(task), 0.5), _base(task)
    obs = wrapped.reset()
    wrapped.step_async(np.ones((1, 2), np.float32))
    applied = env.physics_hook(obs.reshape(1, 1, -1), np.ones(1, bool), 0)
    np.testing.assert_allclose(applied.reshape(1, 2),
                               np.clip(base(obs) + 0.5, -1, 1), atol=1e-6)


def test_training_starts_at_the_base_and_the_saved_model_plays_the_composed_policy(tmp_path):
    task = short(TASK)
    result = quick(task, run_dir=tmp_path / "run", timesteps=64, eval_episodes=4,
                   hyperparams={"residual": {"base": "Replanner", "scale": 0.25}})
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["residual"] == {"base": "Replanner", "scale": 0.25, "critic_timesteps": 0}
    first = result.evaluations[0]
    assert first["timesteps"] == 0 and first["base_only"] is True
    best_record = json.loads((tmp_path / "run" / "evaluations.json").read_text())["best"]
    assert best_record["timesteps"] == 64  # the base alone never becomes best_model.zip
    alone = evaluate(task, "Replanner", episodes=4, seed=first_seed(task))
    assert first["score"] == pytest.approx(alone["score"]["estimate"], abs=1e-12)
    policy = make_policy(result.model_path, "pursuer", task.config)
    assert isinstance(policy, ResidualPolicy) and policy.scale == 0.25
    assert residual_settings(policy.residual.model) == {"base": "Replanner", "scale": 0.25}
    best = make_policy(tmp_path / "run" / "best_model.zip", "pursuer", task.config)
    assert isinstance(best, ResidualPolicy)


def first_seed(task):
    from mozzie_envs.tasks import VALIDATION_OFFSET

    return task.seed + VALIDATION_OFFSET


def test_a_plain_model_stays_a_plain_policy():
    task = short(TASK)
    model = PPO("MlpPolicy", SharedVecEnv(task.config, 1, seed=0), n_steps=16, batch_size=16)
    assert not hasattr(model, RESIDUAL_ATTRIBUTE)
    assert type(make_policy(model, "pursuer", task.config)).__name__ == "FrozenPolicy"


@pytest.mark.parametrize("value, message", [
    ({"base": "Replanner", "scale": 0.0}, "residual.scale"),
    ({"base": "Replanner", "scale": float("nan")}, "residual.scale"),
    ({"scale": 0.2}, "residual.base"),
    ({"base": "Replanner", "gain": 1}, "residual keys"),
    ({"base": "Replanner", "critic_timesteps": -1}, "residual.critic_timesteps"),
    ({"base": "Replanner", "critic_timesteps": 1.5}, "residual.critic_timesteps"),
    ("Replanner", "must be a mapping"),
])
def test_bad_residual_settings_are_refused_naming_the_key(value, message):
    with pytest.raises(ValueError, match=message):
        check_residual(value, "ppo")


def test_residual_is_ppo_only_and_not_beside_a_warm_start():
    with pytest.raises(ValueError, match="trained with PPO"):
        check_residual({"base": "Replanner"}, "sac")
    hp = {"n_timesteps": 10, "n_envs": 1, "policy": "MlpPolicy",
          "residual": {"base": "Replanner"}, "warm_start": {"teacher": "Replanner"}}
    with pytest.raises(ValueError, match="cannot be combined"):
        check_hyperparams(hp, "ppo")


def test_a_hooked_environment_is_refused():
    task = short(TASK)
    env = SharedVecEnv(task.config, 1, seed=0)
    ResidualVecEnv(env, _base(task), 0.2)
    with pytest.raises(ValueError, match="already hooked"):
        ResidualVecEnv(env, _base(task), 0.2)


def test_an_unknown_base_is_refused_before_the_run_directory_exists(tmp_path):
    with pytest.raises(ValueError, match="NoSuchLaw"):
        quick(get_task(TASK), run_dir=tmp_path / "run",
              hyperparams={"residual": {"base": "NoSuchLaw"}})
    assert not (tmp_path / "run").exists()


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_a_game_gives_each_team_its_own_base_and_plays_the_residual_models_composed(tmp_path):
    """mozzie-game shares hyperparameters between its phases: residual.base maps each team to
    its base, and the frozen guardian model the intruders train against is played composed."""
    from mozzie_train.game import load_frozen, train_game
    from tests.test_train_game import SHORT_GAME, TINY

    bases = {"guardians": "VelocityAlignment", "intruders": "BreakAway"}
    train_game(SHORT_GAME, "ppo", rounds=1, timesteps=64, seed=0, run_dir=tmp_path / "game",
               episodes=1, hyperparams={**TINY, "residual": {"base": bases, "scale": 0.2}},
               tensorboard=False)
    for team, base in bases.items():
        meta = json.loads((tmp_path / "game" / f"round0_{team}" / "run.json").read_text())
        assert meta["residual"]["base"] == base
        frozen = load_frozen(tmp_path / "game" / f"round0_{team}" / "model.zip", SHORT_GAME,
                             team)
        assert isinstance(frozen, ResidualPolicy)
    with pytest.raises(ValueError, match="names no base for team 'guardians'"):
        quick(SHORT_GAME, run_dir=tmp_path / "bad",
              hyperparams={"residual": {"base": {"intruders": "BreakAway"}}})


def test_mozzie_game_reads_a_hyperparameter_file_with_set_over_it(tmp_path):
    from mozzie_train.game import parse_args

    path = tmp_path / "game.yml"
    path.write_text("n_envs: 4\nresidual: {base: {guardians: Circling, intruders: BreakAway}}\n")
    args = parse_args(["--hyperparams", str(path), "--set", "n_envs=8",
                       "--set", "residual.scale=0.1"])
    assert args.hyperparams == {"n_envs": 8, "residual": {
        "base": {"guardians": "Circling", "intruders": "BreakAway"}, "scale": 0.1}}
    assert parse_args([]).hyperparams is None


def test_the_published_residual_recipes_are_valid_hyperparameters():
    from pathlib import Path

    from mozzie_train.hyperparameters import load_yaml
    from mozzie_train.sb3 import effective_hyperparams

    folder = Path(__file__).resolve().parents[1] / "train" / "hyperparams" / "residual"
    recipes = sorted(folder.glob("*.yml"))
    assert len(recipes) >= 6
    for path in recipes:
        hp = effective_hyperparams("ppo", get_task(path.stem), load_yaml(path))
        assert hp["residual"]["scale"] > 0 and not hp.get("warm_start")


def test_a_critic_burn_in_keeps_the_correction_at_zero_while_the_critic_learns(tmp_path):
    task = short(TASK)
    result = quick(task, run_dir=tmp_path / "run", timesteps=64, eval_episodes=1,
                   hyperparams={"residual": {"base": "Replanner", "critic_timesteps": 10**6},
                                "n_epochs": 2})
    model = PPO.load(result.model_path)
    assert torch.count_nonzero(model.policy.action_net.weight) == 0  # the actor never moved
    assert torch.count_nonzero(model.policy.action_net.bias) == 0
