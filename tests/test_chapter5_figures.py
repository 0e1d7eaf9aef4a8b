"""Figs. 5.9 and 5.11 under the default protocol, with the dissertation's claims as oracles.

Both figures are steady-state results (docs/model.md): the default start, at rest uniform in a disc
the formed swarm's size, must give the P_cap of a long warm-up, whichever strategy plays. The
trial budgets are small; each bound is one the claim makes and a wrong default would break
(measured at 200–300 trials in docs/results.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mozzie_baselines.guardians import RandomSwarming, VelocityAlignment
from mozzie_envs.guardians import layout
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import DISC_RADIUS_PER_SQRT_N, GuardiansConfig
from mozzie_eval.common.sweep import capture_probability

#: A warm-up long enough for the swarm formed from the ring at rest to be stationary (s).
LONG_WARMUP = 40.0


def cell(strategy: str, k_r: float, gamma: float, n_guardians: int = 10, trials: int = 60,
         **env):
    """P_cap (a Proportion) of one cell of Fig. 5.9 (random) or Fig. 5.11 (alignment)."""
    config = GuardiansConfig.from_nondimensional(gamma, 0.5, n_guardians,
                                                 alert=strategy == "alignment", **env)
    policy = RandomSwarming(k_r=k_r) if strategy == "random" else VelocityAlignment(k_r=k_r)
    return capture_probability(config, policy, trials, seed=7, chunk=trials).p_cap


def test_default_start_is_at_rest_uniform_in_the_disc_and_the_ring_on_request():
    config = GuardiansConfig()
    radius = DISC_RADIUS_PER_SQRT_N * config.rho_s * np.sqrt(config.n_guardians)
    assert config.start_radius == pytest.approx(radius)
    batch = GuardiansBatch(config, 400)
    batch.reset(seed=0)
    pos, vel = batch.pos[:, :10], batch.vel[:, :10]
    assert np.all(vel == 0) and np.all(np.linalg.norm(pos, axis=-1) <= radius)
    r2 = (pos**2).sum(-1)
    assert r2.mean() == pytest.approx(radius**2 / 2, rel=0.05)  # uniform in the disc: E r² = R²/2
    assert abs(np.arctan2(pos[..., 1], pos[..., 0]).mean()) < 0.05  # and isotropic
    assert not np.allclose(pos[0], pos[1])  # drawn per episode
    ring = GuardiansBatch(dataclasses.replace(config, initial_layout="ring"), 2)
    ring.reset(seed=0)
    np.testing.assert_allclose(np.linalg.norm(ring.pos[:, :10], axis=-1), config.rho_p)


@pytest.mark.parametrize("bad, rule", [({"initial_layout": "square"}, "initial_layout"),
                                       ({"initial_radius": -1.0}, "initial_radius")])
def test_bad_layouts_are_refused_naming_the_parameter(bad, rule):
    with pytest.raises(ValueError, match=rule):
        GuardiansConfig(**bad)


@pytest.mark.parametrize("strategy, k_r", [("alignment", 0.0), ("random", 0.3)])
def test_default_start_gives_the_p_cap_of_a_long_warm_up(strategy, k_r):
    """The disc start with the default 10 s warm-up and the ring at rest with a 40 s warm-up
    agree (overlapping 95 % intervals), at Γ = 0.9, N_P = 10."""
    disc = cell(strategy, k_r, 0.9, trials=40)
    long = cell(strategy, k_r, 0.9, trials=40, initial_layout="ring", warmup=LONG_WARMUP)
    assert disc.ci[0] <= long.ci[1] and long.ci[0] <= disc.ci[1], (disc, long)


def test_a_swarm_still_forming_is_a_different_experiment(monkeypatch):
    """The ring at rest is symmetric: the K_r = 0 swarm leaves it only as rounding breaks the
    symmetry, so what velocity alignment captures at Γ = 0.7 after the 10 s warm-up depends on
    the arithmetic (200 trials: 0.585 with the float32 observations, 0.000 with float64 ones),
    and falls short of the steady state's ≈ 1 (the next test) either way. The disc start
    captures as in steady state with either (0.995 at 200 trials)."""
    assert cell("alignment", 0.0, 0.7, trials=40, initial_layout="ring").ci[1] < 0.9
    monkeypatch.setattr(layout, "OBS_DTYPE", np.float64)
    assert cell("alignment", 0.0, 0.7, trials=40, initial_layout="ring").estimate <= 0.2
    assert cell("alignment", 0.0, 0.7, trials=40).estimate >= 0.9


@pytest.mark.parametrize("gamma, n_guardians", [(0.9, 10), (0.7, 10), (0.7, 14)])
def test_fig_5_11_alignment_captures_every_intruder_at_k_r_zero(gamma, n_guardians):
    """§5.3.5: P_cap = 1.0 at K_r = 0 for Γ ≥ 0.7 with N_P = 10, and for N_P > 10 at Γ = 0.7."""
    assert cell("alignment", 0.0, gamma, n_guardians).estimate >= 0.9


@pytest.mark.parametrize("gamma", [0.5, 0.7, 0.9])
def test_fig_5_9_crystallised_formation_does_not_capture_below_gamma_one(gamma):
    """Fig. 5.9 and Prop. 5.1: random swarming with K_r = 0 gives P_cap ≈ 0 for Γ < 1."""
    assert cell("random", 0.0, gamma).estimate <= 0.05


def test_fig_5_9_interior_optimum_that_moves_to_larger_k_r_as_gamma_falls():
    """Fig. 5.9-a: at Γ = 0.9 some randomness (K_r = 0.3) beats both the crystallised formation
    (previous test) and too much of it (K_r = 0.9); the optimum moves to larger K_r as Γ falls
    (§5.3.3: "if the intruder is expected to be fast ... increase their speed"): K_r = 0.3 beats
    K_r = 0.7 at Γ = 0.9, and loses to it at Γ = 0.5."""
    best, most, more = (cell("random", k_r, 0.9) for k_r in (0.3, 0.9, 0.7))
    assert best.ci[0] > most.ci[1] and best.estimate > more.estimate
    slow, fast = (cell("random", k_r, 0.5, trials=100) for k_r in (0.3, 0.7))
    assert fast.estimate > slow.estimate
