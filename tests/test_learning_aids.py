"""What the learners get beyond the printed model: action repeat and station-keeping shaping."""

from __future__ import annotations

import re

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig  # noqa: E402
from mozzie_envs.pursuit import PursuitBatch, PursuitConfig  # noqa: E402
from mozzie_envs.sb3 import FrozenPolicy, SharedVecEnv  # noqa: E402
from mozzie_envs.tasks import get_task  # noqa: E402

# Closing at full command from 0.3–2 m: some envs intercept mid-repeat, the others time out.
QUICK_PURSUIT = PursuitConfig(initial_range=(0.3, 2.0), max_time=0.5, initial_target_speed=0.0,
                              target="constant_velocity")


@pytest.mark.parametrize("repeat", [1, 3, 7])
def test_action_repeat_is_k_core_steps_settled_where_each_episode_ends(repeat):
    B, seed = 6, 3
    macro_steps = -(-70 // repeat)  # past the 50-step horizon, through autoresets
    venv = SharedVecEnv(QUICK_PURSUIT, B, seed=seed, action_repeat=repeat)
    obs = venv.reset()
    singles = [PursuitBatch(QUICK_PURSUIT, 1) for _ in range(B)]
    for b, single in enumerate(singles):
        single.reset(seed=seed + b)
    kinds = set()
    for _ in range(macro_steps):
        action = np.tile([1.0, 0.0], (B, 1))
        obs, rewards, dones, infos = venv.step(action)
        for b, single in enumerate(singles):
            total, ended = 0.0, None
            for _ in range(repeat):
                r = single.step(action[b:b + 1])
                total += float(r.reward[0, 0])
                if r.terminated[0] or r.truncated[0]:
                    ended = r
                    break
            assert rewards[b] == pytest.approx(total, rel=1e-6, abs=1e-6)
            assert dones[b] == (ended is not None)
            if ended is not None:
                np.testing.assert_allclose(infos[b]["terminal_observation"], ended.obs[0, 0],
                                           rtol=1e-6)
                assert infos[b]["TimeLimit.truncated"] == bool(ended.truncated[0])
                kinds.add("truncated" if ended.truncated[0] else "terminated")
                np.testing.assert_array_equal(obs[b], single.reset()[0, 0].astype(np.float32))
            else:
                np.testing.assert_array_equal(obs[b], r.obs[0, 0].astype(np.float32))
    assert kinds == {"truncated", "terminated"}


class CountingModel:
    """A stand-in SB3 model: counts predict calls, acts with the call number."""

    def __init__(self):
        self.calls = 0

    def predict(self, obs, deterministic=True):
        self.calls += 1
        return np.full((len(obs), 2), float(self.calls)), None


def test_frozen_policy_holds_its_action_between_decisions():
    model = CountingModel()
    policy = FrozenPolicy(model, action_repeat=3)
    obs = np.zeros((4, 2, 5))
    seen = [policy(obs)[0, 0, 0] for _ in range(7)]
    assert seen == [1, 1, 1, 2, 2, 2, 3]
    policy.reset()
    assert policy(obs)[0, 0, 0] == 4  # a new episode decides at once
    assert FrozenPolicy(model)(obs).shape == (4, 2, 2)


@pytest.mark.parametrize("value", [0, -1, 1.5, True])
def test_bad_action_repeat_raises_naming_it(value):
    with pytest.raises(ValueError, match="action_repeat"):
        SharedVecEnv(QUICK_PURSUIT, 2, action_repeat=value)
    with pytest.raises(ValueError, match="action_repeat"):
        FrozenPolicy(CountingModel(), action_repeat=value)


def test_station_cost_is_the_mean_squared_range_per_second():
    cfg = GuardiansConfig(n_guardians=4, k_neighbors=3, station_cost=0.5, initial_layout="ring")
    batch = GuardiansBatch(cfg, 2)
    batch.reset(seed=0)
    result = batch.step(np.zeros((2, 4, 2)))  # the warm-up: no intruder, no other reward
    ring = cfg.rho_p  # the ring start: at rest on a ring of radius ρ_p
    expected = -0.5 * cfg.dt * (ring / cfg.rho_s) ** 2
    np.testing.assert_allclose(result.reward, expected, rtol=1e-9)
    assert np.all(result.intruder_reward == 0)  # shaping, not part of the zero-sum game
    plain = GuardiansBatch(GuardiansConfig(n_guardians=4, k_neighbors=3, initial_layout="ring"), 2)
    plain.reset(seed=0)
    assert np.all(plain.step(np.zeros((2, 4, 2))).reward == 0)


def test_station_cost_is_validated_and_off_in_the_payoff_game():
    with pytest.raises(ValueError, match=re.escape("station_cost")):
        GuardiansConfig(station_cost=-1.0)
    game = GuardiansConfig(n_guardians=3, k_neighbors=3, reward="payoff", station_cost=1.0)
    batch = GuardiansBatch(game, 1)
    batch.reset(seed=0)
    assert batch.step(np.zeros((1, 3, 2))).reward[0] == 0


def test_guardian_tasks_declare_their_learning_aids():
    with pytest.warns(DeprecationWarning, match="guardians-gamma0.9-v2"):
        v1 = get_task("guardians-gamma0.9-v1")
    assert v1.action_repeat == 5 and v1.config.station_cost > 0
    task = get_task("guardians-gamma0.9")  # v2: every step, no station cost, Ng's shaping
    assert task.action_repeat == 1 and task.config.station_cost == 0
    assert task.config.shaping_potential == "absorbing" and task.config.shaping_gamma < 1
    assert get_task("pursuit-noisy").action_repeat == 1


def test_certificate_shaping_is_potential_based():
    """Φ telescopes: a missed intruder's shaping sums to 0 over its episode, a captured one's to
    +10 (from −10, unseen, to 0, captured), whatever happened in between."""
    from mozzie_baselines.guardians import RandomSwarming

    task = get_task("guardians-gamma0.9").with_config(
        certificate_shaping=1.0, station_cost=0.0, encounter_reward=0.0, capture_reward=0.0,
        shaping_gamma=1.0, shaping_potential="escape",  # version 1's form
        warmup=2.0, arrival_spread=0.5, intruder_distance=3.0)
    B = 16
    batch = GuardiansBatch(task.config, B)
    obs = batch.reset(seed=0)
    policy = RandomSwarming(k_r=0.2).bind(task.config)
    policy.reset(seed=0)
    total, done = np.zeros(B), np.zeros(B, bool)
    while not done.all():
        result = batch.step(policy(obs))
        obs = result.obs
        total += np.where(done, 0.0, result.reward)
        done |= result.terminated | result.truncated
    captured = batch.metrics()["captured"][:, 0] > 0
    assert captured.any() and not captured.all()
    np.testing.assert_allclose(total[captured], 10.0, atol=1e-9)
    np.testing.assert_allclose(total[~captured], 0.0, atol=1e-9)
    with pytest.raises(ValueError, match="certificate_shaping"):
        GuardiansConfig(certificate_shaping=-0.5)
