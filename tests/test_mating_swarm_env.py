"""mozzie/mating_swarm-v0: PettingZoo conformance, rewards and termination, bad input."""

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test

import mozzie_envs  # noqa: F401  (registers the ids)
from mozzie_envs import mating_swarm_v0
from mozzie_envs.mosquito import MatingModelConfig, MatingSwarm

SMALL = {"n_males": 5, "n_learners": 2, "max_time": 3.0}


def test_pettingzoo_conformance():
    parallel_api_test(mating_swarm_v0.parallel_env(**SMALL), num_cycles=200)
    api_test(mating_swarm_v0.env(**SMALL), num_cycles=100)
    parallel_seed_test(lambda: mating_swarm_v0.parallel_env(**SMALL))
    seed_test(lambda: mating_swarm_v0.env(**SMALL))


def test_registered_and_spaces():
    env = pettingzoo.make("parallel", "mozzie/mating_swarm-v0", n_learners=3)
    obs, infos = env.reset(seed=0)
    assert env.agents == ["male_0", "male_1", "male_2"]
    cfg = env.config
    assert obs["male_0"].shape == (cfg.obs_size,) == env.observation_space("male_0").shape
    assert env.action_space("male_0").shape == (3,)
    assert env.state().shape == env.state_space.shape
    assert infos["male_0"]["success_time"] == -1.0 and infos["male_0"]["pursuits"] == 0


def coupling_env():
    """One learner and no scripted male, placed on a slow female: it couples after T_dur."""
    env = mating_swarm_v0.parallel_env(n_males=1, n_learners=1, noise=0.0, c_f=0.0, t_dur=0.5,
                                       max_time=5.0)
    env.reset(seed=0)
    swarm = env._swarm
    swarm.male_pos[0, 0] = 0.0
    swarm.male_vel[0, 0] = 0.0
    swarm.female_pos[0, 0] = [0.1, 0.0, 0.0]
    swarm.female_vel[0, 0] = 0.0
    return env


def test_the_male_that_couples_gets_the_reward_and_the_episode_ends():
    env = coupling_env()
    total, steps = 0.0, 0
    while env.agents:
        _, rewards, terminated, truncated, infos = env.step({"male_0": np.zeros(3)})
        total += rewards["male_0"]
        steps += 1
    assert total == 1.0 and terminated["male_0"] and not truncated["male_0"]
    assert infos["male_0"]["success"] and infos["male_0"]["success_time"] > 0.5
    assert steps == pytest.approx(0.5 / env.config.dt, abs=2)
    assert env.episode_metrics()["longest_pursuit"] > 0.5


def test_truncation_at_max_time_without_a_female():
    env = mating_swarm_v0.parallel_env(n_females=0, n_learners=1, max_time=0.2)
    env.reset(seed=1)
    for _ in range(10):
        _, _, terminated, truncated, _ = env.step({"male_0": np.ones(3)})
    assert truncated["male_0"] and not terminated["male_0"] and env.agents == []


def test_actions_are_clipped_and_bad_actions_name_the_agent():
    env = mating_swarm_v0.parallel_env(n_males=2, n_learners=2, noise=0.0, n_females=0,
                                       c_s=0.0, d=0.0)
    env.reset(seed=0)
    before = env._swarm.male_vel[0, 0].copy()
    env.step({"male_0": np.array([9.0, 0.0, 0.0]), "male_1": np.zeros(3)})
    gained = env._swarm.male_vel[0, 0] - before
    assert gained[0] == pytest.approx(env.config.accel_limit * env.config.dt)  # clipped to 1
    with pytest.raises(ValueError, match="male_1"):
        env.step({"male_0": np.zeros(3), "male_1": np.array([np.nan, 0, 0])})
    with pytest.raises(ValueError, match="male_0"):
        env.step({"male_0": np.zeros(2), "male_1": np.zeros(3)})
    with pytest.raises(ValueError, match="no action given for agent 'male_1'"):
        env.step({"male_0": np.zeros(3)})
    with pytest.raises(ValueError, match="unknown agents"):
        env.step({"male_0": np.zeros(3), "male_1": np.zeros(3), "female_0": np.zeros(3)})


def test_bad_configuration():
    with pytest.raises(ValueError, match="unknown parameter"):
        mating_swarm_v0.parallel_env(n_malez=3)
    with pytest.raises(ValueError, match="needs at least one learner"):
        mating_swarm_v0.parallel_env(n_learners=0, n_female_learners=0)
    with pytest.raises(ValueError, match="n_learners"):
        MatingModelConfig(n_males=2, n_learners=3)
    with pytest.raises(ValueError, match="render_mode"):
        mating_swarm_v0.parallel_env(render_mode="human")


def test_pursuit_metrics_at_the_close_encounter():
    """A male 0.1 m behind a female, both flying along +x, she faster: he flies at her
    (Λ_MP = 1), she flies away from him (Λ_FP = −1), and their distance grows (Λ_MC = +1)."""
    env = coupling_env()
    env._swarm.female_vel[0, 0] = [0.2, 0.0, 0.0]
    env._swarm.male_vel[0, 0] = [0.05, 0.0, 0.0]
    _, _, _, _, infos = env.step({"male_0": np.zeros(3)})
    info = infos["male_0"]
    assert info["pursuits"] == 1
    assert info["male_pursuit"] == pytest.approx(1.0)
    assert info["female_pursuit"] == pytest.approx(-1.0)
    assert info["motion_camouflage"] == pytest.approx(1.0)  # the distance grows: Λ_MC > 0


def test_shared_vec_env_trains_the_males_with_sb3():
    from stable_baselines3 import PPO

    from mozzie_envs.sb3 import SharedVecEnv

    cfg = MatingModelConfig(n_learners=2, max_time=0.5)
    vec = SharedVecEnv(cfg, 3, seed=0)
    obs = vec.reset()
    assert obs.shape == (6, cfg.obs_size) and vec.action_space.shape == (3,)
    total_done = 0
    for _ in range(30):  # 25 steps an episode: the environments truncate and autoreset
        obs, rewards, dones, infos = vec.step(np.zeros((6, 3), np.float32))
        total_done += int(dones.sum())
    assert total_done >= 6 and all("alive" in info for info in infos)
    assert rewards.dtype == np.float32 and obs.shape == (6, cfg.obs_size)
    PPO("MlpPolicy", vec, n_steps=16, batch_size=48, n_epochs=1, seed=0).learn(96)
    with pytest.raises(ValueError, match="team='guardians' must be one of"):
        SharedVecEnv(cfg, 2, team="guardians")


def test_shared_vec_env_rewards_the_male_that_couples():
    from mozzie_envs.sb3 import SharedVecEnv

    cfg = MatingModelConfig(n_males=1, n_learners=1, noise=0.0, c_f=0.0, t_dur=0.1,
                            max_time=5.0)
    vec = SharedVecEnv(cfg, 1, seed=0)
    vec.reset()
    swarm = vec.batch
    swarm.male_pos[0, 0], swarm.male_vel[0, 0] = 0.0, 0.0
    swarm.female_pos[0, 0], swarm.female_vel[0, 0] = [0.1, 0.0, 0.0], 0.0
    for _ in range(10):
        _, rewards, dones, infos = vec.step(np.zeros((1, 3), np.float32))
        if dones[0]:
            break
    assert rewards[0] == 1.0 and not infos[0]["TimeLimit.truncated"]
    assert infos[0]["metrics"]["success"] == 1.0


def test_two_sided_variant_learning_females():
    env = mating_swarm_v0.parallel_env(n_learners=1, n_female_learners=1, max_time=1.0)
    obs, infos = env.reset(seed=0)
    assert env.agents == ["male_0", "female_0"]
    cfg = env.config
    assert obs["female_0"].shape == (cfg.female_obs_size,) == env.observation_space(
        "female_0").shape
    assert "mated" in infos["female_0"] and "pursuing" in infos["male_0"]
    parallel_api_test(mating_swarm_v0.parallel_env(n_males=4, n_learners=1,
                                                   n_female_learners=1, max_time=2.0),
                      num_cycles=100)
    with pytest.raises(ValueError, match="female_0"):
        env.step({"male_0": np.zeros(3), "female_0": np.full(3, np.inf)})


def test_a_female_that_couples_is_rewarded_with_her_male():
    env = mating_swarm_v0.parallel_env(n_males=1, n_learners=1, n_female_learners=1,
                                       noise=0.0, t_dur=0.3, max_time=5.0)
    env.reset(seed=0)
    swarm = env._swarm
    swarm.male_pos[0, 0], swarm.male_vel[0, 0] = 0.0, 0.0
    swarm.female_pos[0, 0], swarm.female_vel[0, 0] = [0.1, 0.0, 0.0], 0.0
    totals = {"male_0": 0.0, "female_0": 0.0}
    while env.agents:
        _, rewards, terminated, _, infos = env.step({a: np.zeros(3) for a in env.agents})
        for a, r in rewards.items():
            totals[a] += r
    assert totals == {"male_0": 1.0, "female_0": 1.0}
    assert terminated["female_0"] and infos["female_0"]["mated"]


def test_female_observations_see_the_males_within_rho_f_and_the_pursuit():
    cfg = MatingModelConfig(n_males=2, n_female_learners=1, noise=0.0, k_neighbors=2)
    swarm = MatingSwarm(cfg, 1, seed=0)
    swarm.female_pos[0, 0] = 0.0
    swarm.male_pos[0] = [[0.5, 0.0, 0.0], [cfg.rho_f + 1.0, 0.0, 0.0]]
    obs = swarm.female_observations()[0, 0]
    d = cfg.dims
    np.testing.assert_allclose(obs[2 * d:2 * d + d], [0.5, 0.0, 0.0])  # the near male
    assert obs[2 * d + 2 * d] == 1.0 and obs[2 * d + (2 * d + 1) + 2 * d] == 0.0  # far: empty
    assert obs[-1] == 0.0
    swarm.target[0, 0] = 0
    assert swarm.female_observations()[0, 0, -1] == 1.0


def test_shared_vec_env_trains_females_against_scripted_males():
    from mozzie_envs.sb3 import SharedVecEnv

    cfg = MatingModelConfig(n_female_learners=1, max_time=0.5)
    vec = SharedVecEnv(cfg, 2, team="females", seed=0)
    assert vec.reset().shape == (2, cfg.female_obs_size)
    vec.step(np.zeros((2, 3), np.float32))
    with pytest.raises(ValueError, match="the other sex learns too"):
        SharedVecEnv(MatingModelConfig(n_learners=1, n_female_learners=1), 2)
