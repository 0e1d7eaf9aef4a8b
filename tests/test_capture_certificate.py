"""Capture criteria against intruders that accelerate (‖a_T‖ ≤ ū_T): the "robust" certificate
V < ½(ρ_s − ū_T/c)² holds the intruder under (5.5) where the "energy" one of Prop. 5.2 does
not; the defaults pick a valid criterion; "hold" captures are dated at the start of the hold."""

import math
import re

import numpy as np
import pytest

from mozzie_envs import analysis, guardians_vs_intruders_v1
from mozzie_envs.guardians import GuardiansConfig
from tests.test_payoff_game import ENTRY, one_pass, play, pursue

U_P, RHO_S = 2.7, 1.0
C = U_P / RHO_S  # the bound of (5.3), as the baselines use
B = 4 * math.sqrt(C)  # the baselines' over-damped b (damping ratio 2)


def _worst_excursion(r, v, u_t, mode, horizon=20.0, dt=0.005):
    """Largest ‖r_T/P‖ over ``horizon`` s of the relative motion under (5.5) with β* (A.3),
    against an intruder accelerating at ū_T: "away" along r (pushes the spring's lag), "pump"
    along v (maximises V̇ = v·a_T/c − …), "turn" perpendicular to r. Semi-implicit Euler."""
    r, v = np.array(r, float), np.array(v, float)
    worst = np.linalg.norm(r, axis=-1)
    for _ in range(int(horizon / dt)):
        if mode == "away":
            push = r
        elif mode == "pump":
            push = np.where(np.linalg.norm(v, axis=-1, keepdims=True) > 1e-9, v, r)
        else:
            push = np.stack([-r[..., 1], r[..., 0]], axis=-1)
        a_t = u_t * push / np.maximum(np.linalg.norm(push, axis=-1, keepdims=True), 1e-12)
        v = v + (a_t - analysis.pursuit_force(r, v, C, B, U_P)) * dt
        r = r + v * dt
        worst = np.maximum(worst, np.linalg.norm(r, axis=-1))
    return worst


def _accepted_states(level, n, seed):
    """n relative states on the boundary V = 0.999·level, spread over how V splits between
    ‖r‖ and ‖v‖ and over the direction of v (the worst starts: nothing to spare)."""
    rng = np.random.default_rng(seed)
    share = np.linspace(0.0, 1.0, n)
    heading = rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(2 * 0.999 * level * share)[:, None] * np.array([1.0, 0.0])
    speed = np.sqrt(2 * C * 0.999 * level * (1 - share))
    return r, speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)


@pytest.mark.parametrize("u_t", [0.5, 1.35, 2.0])
def test_robust_certificate_holds_against_accelerating_intruders(u_t):
    level = analysis.certificate_level(RHO_S, C, u_t)
    assert level == pytest.approx(0.5 * (RHO_S - u_t / C) ** 2)
    r, v = _accepted_states(level, 64, seed=int(10 * u_t))
    assert np.all(analysis.certificate_captures(r, v, C, RHO_S, u_t))
    for mode in ("away", "pump", "turn"):
        assert np.all(_worst_excursion(r, v, u_t, mode) < RHO_S), mode


@pytest.mark.parametrize("u_t", [0.5, 1.35, 2.0])
def test_energy_certificate_is_not_valid_against_an_accelerating_intruder(u_t):
    """From states the "energy" certificate accepts (V < ½ρ_s², r and v outward), an intruder
    pushing away at ū_T leaves ρ_s: (5.6) assumes it does not accelerate."""
    share = np.linspace(0.05, 0.95, 10)
    r = np.sqrt(0.999 * share)[:, None] * np.array([1.0, 0.0])
    v = np.sqrt(0.999 * C * (1 - share))[:, None] * np.array([1.0, 0.0])
    assert np.all(analysis.certificate_captures(r, v, C, RHO_S))
    assert not np.any(analysis.certificate_captures(r, v, C, RHO_S, u_t))
    assert np.max(_worst_excursion(r, v, u_t, "away")) > RHO_S


def test_the_margin_is_the_springs_steady_lag():
    """The margin ū_T/c cannot shrink: a constant push at ū_T from a velocity match settles the
    (over-damped) pursuer ū_T/c behind, and never beyond it."""
    worst = _worst_excursion(np.array([[1e-9, 0.0]]), np.zeros((1, 2)), 1.35, "away", 40.0)
    assert worst[0] == pytest.approx(1.35 / C, rel=1e-3)
    assert analysis.certificate_level(RHO_S, C, 0.0) == 0.5 * RHO_S**2  # ū_T = 0: Prop. 5.2
    assert analysis.certificate_level(RHO_S, C, U_P) == 0.0  # ū_T = cρ_s: nothing certified


def test_defaults_pick_a_criterion_valid_for_the_intruders():
    assert GuardiansConfig().capture_rule == "energy"  # Chapter 5's straight intruder
    for intruders in ("random", "schedule", "grouped"):
        cfg = GuardiansConfig(intruders=intruders, intruder_schedule=(
            {"arrival_times": [10.0], "azimuths": [0.0]} if intruders == "schedule" else None))
        assert cfg.capture_rule == "energy"
    assert GuardiansConfig(intruders="adaptive").capture_rule == "hold"
    assert GuardiansConfig(intruders="agents").capture_rule == "hold"
    assert GuardiansConfig(intruders="adaptive", intruder_accel_limit=0.0).capture_rule == "energy"
    assert guardians_vs_intruders_v1.parallel_env().config.capture_rule == "hold"
    robust = GuardiansConfig(intruders="agents", capture="robust", intruder_accel_limit=1.0)
    assert robust.certificate_level == pytest.approx(0.5 * (1 - 1 / 2.7) ** 2)
    assert GuardiansConfig(capture="energy", intruders="agents").certificate_level == 0.5


@pytest.mark.parametrize("kwargs, name", [
    ({"capture": "robust"}, "intruder_accel_limit"),  # ū_T = ū_P = cρ_s by default
    ({"capture": "robust", "intruder_accel_limit": 3.0}, "intruder_accel_limit"),
    ({"capture": "robust", "intruder_accel_limit": 1.0, "capture_gain": 3.0}, "capture_gain"),
    ({"capture": "strong"}, "capture"),
])
def test_bad_capture_configuration_raises(kwargs, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        GuardiansConfig(**kwargs)


def test_robust_criterion_runs_in_the_game():
    """With ū_T < cρ_s the "robust" criterion certifies the waiting pursuer's captures later
    (a tighter sublevel set) than "energy" on the same pass."""
    times = {}
    for capture in ("energy", "robust"):
        cfg = one_pass(guardian_x=-0.6, capture=capture, intruder_accel_limit=1.0)
        m, *_ = play(cfg, pursue(cfg))
        assert m["captured"][0, 0]
        times[capture] = m["capture_time"][0, 0]
    assert times["robust"] > times["energy"]


def test_hold_capture_is_dated_at_the_start_of_the_hold_and_voids_a_later_intrusion():
    """A guardian waiting 0.6 m before O locks on before the intruder reaches O and holds it:
    the capture, confirmed hold_time later, dates from before the intrusion, so Fig. 6.1 gives
    J_i = −η. The intruders were paid V_int at the intrusion and it is taken back with −η at the
    confirmation, so the return equals the payoff."""
    cfg = one_pass(guardian_x=0.6, capture="hold", hold_time=1.0)
    m, j_g, j_i, steps = play(cfg, pursue(cfg))
    v_int = math.exp(-(5.0 - ENTRY - cfg.warmup) / cfg.payoff_tau)  # (6.2)
    assert m["captured"][0, 0] and m["captured_before"][0, 0] and not m["captured_after"][0, 0]
    assert m["capture_time"][0, 0] < 5.0 - ENTRY  # the hold began before the intrusion
    assert not m["intruded"][0, 0] and np.isnan(m["intrusion_time"][0, 0])
    assert m["payoff_intrusion"][0, 0] == 0.0 and m["payoff"][0, 0] == -cfg.eta
    intruder_rewards = np.array([s[1][0] for s in steps])
    paid = intruder_rewards[intruder_rewards != 0]
    np.testing.assert_allclose(paid, [v_int, -cfg.eta - v_int])
    assert j_i[0] == pytest.approx(-cfg.eta) and j_g[0] == pytest.approx(cfg.eta)


def test_hold_captures_before_intrusion_happen():
    """Under "hold", waiting pursuers on the path capture before intrusion (P > 0), and a
    capture after intrusion keeps V_int − η."""
    cfg = GuardiansConfig.from_nondimensional(4.5, 0.5, n_intruders=3, reward="payoff",
                                              intruders="random", capture="hold",
                                              initial_layout="ring", initial_radius=0.6,
                                              warmup=3.0, arrival_spread=1.0,
                                              intruder_distance=3.0, payoff_tau=math.inf)
    m, _, j_i, _ = play(cfg, pursue(cfg), num_envs=16, seed=2)
    assert m["captured_before"].mean() > 0.2
    assert not (m["captured_before"] & m["intruded"]).any()
    np.testing.assert_allclose(j_i, m["payoff"].sum(axis=1))
    after = m["captured_after"]
    np.testing.assert_allclose(m["payoff"][after], 1.0 - cfg.eta)
