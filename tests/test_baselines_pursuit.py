"""Tests of the Chapter 4 pursuit baselines (baselines/pursuit.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mozzie_baselines.pursuit import (
    PURSUIT_LAWS,
    BioInspired,
    Naive,
    PartialStability,
    PursuitLaw,
    SlidingMode,
    desired_relative_acceleration,
    minimal_gains,
    primed_gains,
    robust_gains,
    saturated_desired_relative_acceleration,
)
from mozzie_envs.core.los import los_rates
from mozzie_envs.pursuit.batch import PursuitBatch
from mozzie_envs.pursuit.config import FIG_4_6_INITIAL_STATE, PursuitConfig

V_CL, KAPPA = -2.0, 400.0
N_R, N_THETA = 0.25, 5.0  # (4.24) with N'_r = N'_θ = 0.5 (§4.2.4)


def all_laws() -> dict[str, PursuitLaw]:
    """Every registered law with its defaults, plus the text's other variants."""
    laws = {name: cls() for name, cls in PURSUIT_LAWS.items()}
    laws["BioInspired(unsaturated)"] = BioInspired(saturated=False)
    laws["Naive 2"] = Naive(mu_star=0.7)
    return laws


def run_episodes(law: PursuitLaw, config: PursuitConfig, num_envs: int = 1):
    """Run one batch of episodes to its end; return (metrics, pursuer obs per step (T, B, 5))."""
    batch = PursuitBatch(config, num_envs)
    obs = batch.reset(seed=0)
    trace = [obs[:, 0]]
    done = np.zeros(num_envs, bool)
    for _ in range(config.max_steps):
        res = batch.step(law(obs[:, 0]))
        obs = res.obs
        trace.append(obs[:, 0])
        done |= res.terminated | res.truncated
        if done.all():
            break
    return batch.metrics, np.array(trace)


FIG_4_6 = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE)


@pytest.fixture(scope="module")
def fig_4_6_metrics() -> dict[str, dict[str, float]]:
    """Table-4.2 metrics of every law in the ideal Fig. 4.6 scenario (intercept mode)."""
    return {name: {k: float(v[0]) for k, v in run_episodes(law, FIG_4_6)[0].items()}
            for name, law in all_laws().items()}


# ----------------------------------------------------------------------------- capture
def test_every_law_captures_the_fig_4_6_target(fig_4_6_metrics):
    for name, m in fig_4_6_metrics.items():
        assert m["captured"] == 1.0, name
        assert m["T_cap"] <= FIG_4_6.max_time, name


# ---------------------------------------------------------------------------- Lyapunov
def lyapunov(x: np.ndarray) -> np.ndarray:
    """V of (4.5)."""
    return 0.5 * KAPPA * x[..., 2] ** 2 + 0.5 * (x[..., 1] - V_CL) ** 2


def known_target_acceleration(t: float) -> np.ndarray:
    """A bounded target maneuver in the LOS frame, known to the pursuer in this test."""
    return 0.5 * np.array([np.sin(0.4 * np.pi * t + 0.3 * np.pi), np.sin(np.pi * t + 0.4 * np.pi)])


def closed_loop_rates(t: float, x: np.ndarray) -> np.ndarray:
    """(4.2) with u_P = u_T − u_des, so that u = u_T − u_P = u_des of (4.6)."""
    u_T = known_target_acceleration(t)
    u_P = u_T - desired_relative_acceleration(x, N_R, N_THETA, V_CL)
    return los_rates(x, u_T - u_P)


@pytest.mark.parametrize("x0", [(2.0, -0.5, 0.7), (3.0, 1.0, -0.5), (1.5, 0.5, 0.2),
                                (5.0, -3.0, 1.0), (4.0, 2.0, 0.05)])
def test_lyapunov_decrease_under_known_target_acceleration(x0):
    dt, t, x = 1e-3, 0.0, np.array(x0)
    states, times = [x], [t]
    while t < 4.0 and x[0] > 0.2:  # stop before the range reaches zero (A4)
        k1 = closed_loop_rates(t, x)
        k2 = closed_loop_rates(t + dt / 2, x + dt / 2 * k1)
        k3 = closed_loop_rates(t + dt / 2, x + dt / 2 * k2)
        k4 = closed_loop_rates(t + dt, x + dt * k3)
        x, t = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
        states.append(x)
        times.append(t)
    xs = np.array(states)
    v = lyapunov(xs)
    assert np.all(np.diff(v) <= 1e-12 * max(v[0], 1.0))  # non-increasing along the solution
    # (4.7) pointwise: V̇ = ∇V·ẋ = −κN_θ x3² − N_r (x2 − v_cl)².
    rates = np.array([closed_loop_rates(s, xi) for s, xi in zip(times, xs, strict=True)])
    v_dot = KAPPA * xs[:, 2] * rates[:, 2] + (xs[:, 1] - V_CL) * rates[:, 1]
    expected = -KAPPA * N_THETA * xs[:, 2] ** 2 - N_R * (xs[:, 1] - V_CL) ** 2
    np.testing.assert_allclose(v_dot, expected, rtol=1e-9, atol=1e-9)
    # ... and it is the derivative of V along the integrated trajectory.
    np.testing.assert_allclose(np.gradient(v, dt)[1:-1], expected[1:-1], rtol=1e-4, atol=1e-6)


def test_saturated_desired_acceleration_keeps_v_dot_nonpositive():
    # With u = u_des of (4.24): V̇ = −N'_r x̃2 sat(x̃2/|v_cl|) − κ N'_θ x3 sat(√κ x3/|v_cl|) ≤ 0.
    x = np.random.default_rng(1).uniform([0.1, -6, -3], [5, 6, 3], size=(1000, 3))
    u = saturated_desired_relative_acceleration(x, 0.5, 0.5, V_CL, KAPPA)
    rates = los_rates(x, u)
    v_dot = KAPPA * x[:, 2] * rates[:, 2] + (x[:, 1] - V_CL) * rates[:, 1]
    assert np.all(v_dot <= 1e-12)


@pytest.mark.parametrize("saturated", [True, False])
def test_realisable_law_ends_closing_against_the_sinusoid_target(saturated):
    # (4.8) with u_T unknown (the bounded Fig. 4.6 sinusoid): the episodes end at capture with
    # x2 < 0, from the Fig. 4.6 start and from random starts, about half of them with x2(0) > 0
    # (Remark 4.3: u_A is robust to an opening start).
    law = BioInspired(saturated=saturated)
    for config, n in ((FIG_4_6, 1), (PursuitConfig(), 64)):
        metrics, trace = run_episodes(law, config, n)
        assert np.all(metrics["captured"] == 1.0)
        steps = np.round(metrics["T_cap"] / config.dt).astype(int)
        assert np.all(trace[steps, np.arange(n), 1] < 0)
    assert np.mean(trace[0, :, 1] > 0) > 0.25  # the random starts did include opening ones


# ------------------------------------------------------------------- §4.2.4 comparison
def test_radial_effort_bio_inspired_below_partial_stability_and_sliding_mode(fig_4_6_metrics):
    # §4.2.4: "in the radial component, the bio-inspired control law has the smallest maximum
    # acceleration and energy consumption". Simulation confirms it against u_B, u_C and Naive 2;
    # NOT against Naive 1 (μ* = 0.4): its μ_max = 0.4 and its E_μ are smaller than u_A's.
    a = fig_4_6_metrics["BioInspired"]
    for other in ("PartialStability", "SlidingMode", "Naive 2"):
        assert a["mu_max"] < fig_4_6_metrics[other]["mu_max"], other
        assert a["E_mu"] < fig_4_6_metrics[other]["E_mu"], other


def test_radial_extra_terms_match_g_of_4_27_to_4_31():
    # G = μ_P − x3²/x1 (4.27) with minimal gains: (4.28)–(4.31). Checks the signs of (4.25)-(4.26).
    rng = np.random.default_rng(2)
    obs = rng.uniform([0.2, -4, -2, -2, -2], [4, 2, 2, 2, 2], size=(50, 5))
    x1, x2, x3 = obs[:, 0], obs[:, 1], obs[:, 2]
    centrifugal = x3**2 / x1
    expected = {
        BioInspired(): 0.5 * np.clip(x2 / 2 + 1, -1, 1),
        PartialStability(): -0.1 * x2 + 0.5,
        SlidingMode(): 0.5 * np.clip((x2 + 2) / 0.1, -1, 1),
        Naive(): 0.4 - centrifugal,
    }
    for law, g in expected.items():
        np.testing.assert_allclose(law.acceleration(obs)[:, 0] - centrifugal, g, atol=1e-12)


# ------------------------------------------------------------------------------- gains
def test_minimal_gains_of_4_17_at_the_section_4_2_4_values():
    n_r, n_theta = minimal_gains(0.5, V_CL, KAPPA)
    assert (n_r, n_theta) == pytest.approx((N_R, N_THETA))
    assert primed_gains(n_r, n_theta, V_CL, KAPPA) == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize("u_T_bar, v_cl, kappa, omega", [(0.5, -2.0, 400.0, 1.0),
                                                         (0.3, -1.0, 10.0, 2.0)])
def test_robust_gains_reduce_to_minimal_gains_without_error(u_T_bar, v_cl, kappa, omega):
    assert robust_gains(u_T_bar, v_cl, kappa, 0.0, 0.0, omega) == pytest.approx(
        minimal_gains(u_T_bar, v_cl, kappa))
    # Error only raises the required gains.
    robust = robust_gains(u_T_bar, v_cl, kappa, 0.1, 0.01, omega)
    assert all(r > m for r, m in zip(robust, minimal_gains(u_T_bar, v_cl, kappa), strict=True))


def test_robust_gains_check_assumption_a7():
    with pytest.raises(ValueError, match="A7"):
        robust_gains(0.5, -2.0, 10.0, 2.5, 0.1, 1.0)


def test_unsaturated_defaults_follow_the_primed_gains():
    law = BioInspired(saturated=False)
    assert (law.n_r, law.n_theta) == pytest.approx((N_R, N_THETA))


# ---------------------------------------------------------------------------- interface
@pytest.mark.parametrize("name", sorted(all_laws()))
def test_batched_single_row_and_normalisation(name):
    law = all_laws()[name]
    obs = np.random.default_rng(3).uniform([0.05, -3, -2, -2, -2], [4, 3, 2, 2, 2], size=(9, 5))
    batched = law.acceleration(obs)
    assert batched.shape == (9, 2)
    np.testing.assert_allclose(batched, np.stack([law.acceleration(row) for row in obs]))
    assert law.acceleration(obs[0]).shape == (2,)
    np.testing.assert_allclose(law(obs), batched / law.command_limit)
    law.reset(seed=0)  # part of the policy interface; memoryless, so nothing changes
    np.testing.assert_allclose(law.acceleration(obs), batched)


def test_command_limit_and_range_floor():
    law = BioInspired(command_limit=4.0, range_floor=0.2)
    row = np.array([0.01, -1.0, 0.5, 1.0, 0.0])
    floored = row.copy()
    floored[0] = 0.2
    np.testing.assert_allclose(law.acceleration(row), law.acceleration(floored))
    np.testing.assert_allclose(law(row), law.acceleration(row) / 4.0)
    assert np.all(np.isfinite(law.acceleration(np.array([0.0, -1.0, 0.5, 1.0, 0.0]))))


def test_bad_observation_shape_raises():
    with pytest.raises(ValueError, match="5 numbers"):
        BioInspired()(np.zeros((3, 4)))


def test_bio_inspired_is_minus_u_des():
    # (4.8) with (4.6): u_P = −u_des.
    x = np.array([[2.0, -0.5, 0.7], [1.0, 0.3, -0.2]])
    obs = np.concatenate([x, np.zeros((2, 2))], axis=1)
    law = BioInspired(saturated=False)
    np.testing.assert_allclose(law.acceleration(obs),
                               -desired_relative_acceleration(x, N_R, N_THETA, V_CL))
    assert math.isclose(law.n_theta, 0.5 * math.sqrt(KAPPA) / abs(V_CL))
