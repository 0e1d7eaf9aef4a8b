"""Chapter3Male: the §3.4 male as a policy flies like the model's scripted males."""

import dataclasses

import numpy as np
import pytest

from mozzie_baselines.mosquito import Chapter3Male
from mozzie_envs import mating_swarm_v0
from mozzie_envs.mosquito import MatingModelConfig, MatingSwarm

# Every other male in view and no saturation: the policy sees what a scripted male uses.
FULL_VIEW = {"n_learners": 10, "k_neighbors": 9, "accel_limit": 50.0}


def paired_swarms(alignment=True, seed=3):
    base = MatingModelConfig(nu_a=0.3 if alignment else 0.0)
    scripted = MatingSwarm(base, 4, seed)
    learned_cfg = dataclasses.replace(base, **FULL_VIEW)
    learned = MatingSwarm(learned_cfg, 4, seed)
    return scripted, learned, Chapter3Male(learned_cfg, alignment=alignment)


@pytest.mark.parametrize("alignment", [True, False])
def test_policy_reproduces_the_scripted_males_step_by_step(alignment):
    scripted, learned, policy = paired_swarms(alignment)
    cfg = learned.config
    for _ in range(25):  # the same noise draws; float32 observations round at ~1e-7
        scripted.step()
        obs = learned.observations().reshape(-1, cfg.obs_size)
        learned.step(policy(obs).reshape(4, cfg.n_learners, cfg.dims))
    np.testing.assert_allclose(learned.male_pos, scripted.male_pos, atol=1e-4)
    np.testing.assert_array_equal(learned.state, scripted.state)


def test_policy_pursues_the_female_when_the_flag_is_set():
    cfg = MatingModelConfig(n_learners=1)
    obs = np.zeros(cfg.obs_size)
    female = 2 * cfg.dims + (2 * cfg.dims + 1) * cfg.k_neighbors
    obs[female:female + 3] = [0.2, 0.0, 0.0]  # the female 0.2 m ahead, at rest relative
    obs[female + 6] = 1.0
    obs[-2] = 1.0
    action = Chapter3Male(cfg)(obs)
    np.testing.assert_allclose(action, [cfg.c_p * 0.2 / cfg.accel_limit, 0.0, 0.0])
    assert Chapter3Male(cfg)(np.stack([obs, obs])).shape == (2, 3)


def test_policy_plays_the_environment_and_refuses_other_observations():
    env = mating_swarm_v0.parallel_env(n_learners=2, max_time=1.0)
    obs, _ = env.reset(seed=0)
    policy = Chapter3Male(env.config)
    while env.agents:
        obs, *_ = env.step({a: policy(obs[a]) for a in env.agents})
    with pytest.raises(ValueError, match="observations of size 7"):
        policy(np.zeros(7))
    assert repr(Chapter3Male(alignment=False)) == "Chapter3Male(alignment=False)"
    assert Chapter3Male(alignment=False).config.nu_a == 0.0
    assert policy.reset(seed=1) is policy  # stateless: a teacher for warm_start
    bound = Chapter3Male(alignment=False).bind(env.config)
    assert bound.config.k_neighbors == env.config.k_neighbors and bound.config.nu_a == 0.0
