"""The §2.3 swarm models: physics, the interaction's damper, determinism, and Figs. 2.3 / 2.7."""

import numpy as np
import pytest

from mozzie_envs.mosquito import MosquitoSwarm, SwarmModelConfig, random_walk, simulate_swarm
from mozzie_envs.swarm_analysis import R_STAR, correlation_matrix

QUIET = {"noise": (0.0, 0.0, 0.0)}


def above_threshold(trajectories):
    """Pair correlations C_ij(t) (i < j, finite) and the fraction above r*."""
    value, _ = correlation_matrix(trajectories)
    i, j = np.triu_indices(trajectories.n_agents, 1)
    values = value[i, j].ravel()
    values = values[np.isfinite(values)]
    return values, float((values > R_STAR).mean())


def test_undamped_spring_oscillates_at_sqrt_k():
    cfg = SwarmModelConfig(n_males=2, interaction=False, damping=(0.0, 0.0, 0.0), **QUIET)
    model = MosquitoSwarm(cfg, seed=0)
    model.pos[:] = [[0.1, 0.0, 0.0], [0.0, 0.0, 0.1]]
    model.vel[:] = 0.0
    period = 2 * np.pi / np.sqrt(cfg.spring[0])
    for _ in range(round(period / cfg.dt)):
        model.step()
    # One period later (to the frame), back near the start; the z male's slower spring lags.
    assert model.pos[0, 0, 0] == pytest.approx(0.1, abs=0.01)
    assert model.pos[0, 1, 2] < 0.1 * np.cos(np.sqrt(10.0) * period) + 0.02


def test_radial_damping_takes_energy_out():
    cfg = SwarmModelConfig(n_males=2, interaction=False, **QUIET)
    model = MosquitoSwarm(cfg, seed=0)
    start = np.abs(model.pos).max()
    for _ in range(200):
        model.step()
    assert np.abs(model.pos).max() < 0.2 * start  # only the radial motion is damped (2.6)


def test_interaction_damper_aligns_the_follower_and_stays_stable():
    cfg = SwarmModelConfig(n_males=2, spring=(0.0, 0.0, 0.0), damping=(0.0, 0.0, 0.0), **QUIET)
    model = MosquitoSwarm(cfg, seed=0)
    model.pos[:] = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]
    model.vel[:] = [[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]]  # approaching along the line
    model.follows[:] = [[False, True], [False, False]]  # 0 follows 1
    model._update_topology = lambda: None  # hold the pair fixed for this test
    model.step()
    # Backward Euler on the damper: the radial relative velocity shrinks by 1 / (1 + c), no
    # overshoot (an explicit step with c = λ b^int Δt ≈ 3.4 would reverse it).
    c = cfg.interaction_gain * cfg.interaction_damping * cfg.dt
    assert model.vel[0, 0, 0] - 0.5 == pytest.approx(0.5 / (1 + c))
    assert model.vel[0, 1, 0] == 0.5  # the leader feels nothing


def test_followers_appear_only_with_interaction_and_runs_repeat_under_a_seed():
    quiet = simulate_swarm(SwarmModelConfig(interaction=False), frames=50, seed=3, warmup=10)
    model = MosquitoSwarm(SwarmModelConfig(), seed=3)
    seen = False
    for _ in range(300):
        model.step()
        assert not (model.follows & np.swapaxes(model.follows, 1, 2)).any()  # one follower
        seen |= bool(model.follows.any())
    assert seen
    again = simulate_swarm(SwarmModelConfig(interaction=False), frames=50, seed=3, warmup=10)
    np.testing.assert_array_equal(quiet.positions, again.positions)
    assert quiet.positions.shape == (10, 50, 3) and quiet.dt == 0.04


def test_figs_2_3_and_2_7_interaction_raises_the_mass_above_r_star():
    for seed in (0, 1):
        _, without = above_threshold(simulate_swarm(SwarmModelConfig(interaction=False), 2000,
                                                    seed=seed))
        _, with_ = above_threshold(simulate_swarm(SwarmModelConfig(interaction=True), 2000,
                                                  seed=seed))
        assert with_ > without + 0.02


def test_fig_2_3_random_walk_is_nearly_uniform():
    values, fraction = above_threshold(random_walk(20, 3000, seed=0))
    density, _ = np.histogram(values, bins=10, range=(-1, 1), density=True)
    assert np.all(np.abs(density - 0.5) < 0.1)  # uniform on [−1, 1] is 0.5
    assert fraction == pytest.approx((1 - R_STAR) / 2, abs=0.02)


@pytest.mark.parametrize("field, value, rule", [
    ("n_males", 1, "n_males"), ("interaction_gain", 1.5, "interaction_gain"),
    ("interaction_gain", 0.0, "interaction_gain"), ("window", 3, "window"),
    ("spring", (1.0, 2.0), "spring"), ("dt", -0.04, "dt"), ("threshold", 1.0, "threshold"),
    ("interaction", 1, "interaction")])
def test_bad_configuration_names_the_field(field, value, rule):
    with pytest.raises(ValueError, match=rule):
        SwarmModelConfig(**{field: value})
