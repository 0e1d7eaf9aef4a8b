"""The dissertation's closed-form claims of Chapter 5 as oracles for the simulation."""

import numpy as np
import pytest

from mozzie_envs import analysis
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig
from tests.waiting_pursuers import pursuit_policy


def static_config(gamma, alpha=0.5, **kwargs):
    base = dict(n_guardians=1, guardian_init={"positions": [[0.0, 0.0]]}, warmup=3.0,
                arrival_spread=0.0, intruder_distance=3.0, hold_time=3.0)
    base.update(kwargs)
    return GuardiansConfig.from_nondimensional(gamma, alpha, **base)


def run(cfg, policy, num_envs=1, seed=0, trace=False):
    batch = GuardiansBatch(cfg, num_envs)
    obs = batch.reset(seed=seed)
    values = []
    done = np.zeros(num_envs, bool)
    for _ in range(cfg.max_steps):
        res = batch.step(policy(obs))
        obs = res.obs
        if trace:
            NP = cfg.n_guardians
            r = batch.pos[:, NP] - batch.pos[:, 0]
            v = batch.vel[:, NP] - batch.vel[:, 0]
            values.append((batch.lock[:, 0, 0].copy(),
                           analysis.capture_certificate(r, v, cfg.certificate_gain)))
        done |= res.terminated | res.truncated
        if done.all():
            break
    return batch.metrics(), values


@pytest.mark.parametrize("capture", ["energy", "hold"])
@pytest.mark.parametrize("law", ["pursuit", "bang"])
@pytest.mark.parametrize("gamma", [0.6, 0.9, 0.99])
def test_static_guardian_met_head_on_never_captures_below_gamma_one(gamma, law, capture):
    """Prop. 5.1: with Γ < 1 no control captures a head-on intruder from rest (5.1)."""
    cfg = static_config(gamma, capture=capture, intruder_azimuth=1.0)
    assert analysis.static_never_captures(cfg.accel_limit, cfg.intruder_speed, cfg.rho_s,
                                          cfg.rho_p)
    metrics, _ = run(cfg, pursuit_policy(cfg, law))
    assert metrics["encounter"][0, 0] and not metrics["captured"][0, 0]


@pytest.mark.parametrize("gamma", [1.1, 1.3])
def test_the_threshold_is_sharp_for_the_easiest_case(gamma):
    """Prop. 5.1's proof is tight: just above Γ = 1 a head-on guardian that accelerates fully
    along the intruder's velocity keeps it within ρ_s (Definition 5.1, "hold")."""
    cfg = static_config(gamma, capture="hold", intruder_azimuth=1.0)
    assert run(cfg, pursuit_policy(cfg, "bang"))[0]["captured"][0, 0]


def test_latency_moves_the_static_threshold_to_gamma_prime():
    """(5.28): the same guardian that captures without delay fails once Γ′ < 1."""
    gamma = 4.5  # above Cor. 5.1's 2/(1 − α) = 4: capture guaranteed without latency
    fast = {"accel_limit": 13.5}  # and v_T = 3 m/s: then τ = 0.4 s gives Γ′ = 0.9 (5.28)
    quick = static_config(gamma, capture="hold", intruder_azimuth=2.0, **fast)
    assert run(quick, pursuit_policy(quick))[0]["captured"][0, 0]
    for latency in (0.4, 0.44):
        slow = static_config(gamma, capture="hold", intruder_azimuth=2.0, latency=latency, **fast)
        assert slow.gamma_prime < 1
        for law in ("pursuit", "bang"):
            metrics, _ = run(slow, pursuit_policy(slow, law))
            assert metrics["encounter"][0, 0] and not metrics["captured"][0, 0], (latency, law)


def test_delayed_bang_threshold_is_gamma_prime_one():
    """§5.4.3's testbed (ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, τ = 0.17 s, head-on, static guardian):
    the fastest intruder the easiest-case guardian still holds is the root of Γ′ = 1 (5.28),
    v_T ≈ 2.591 m/s (the text: "v_T < 2.6"). Bisected to 1 mm/s at dt = 0.005 s; recognition
    on the step grid lags the crossing of ρ_p by dt/2 on average, about −0.011 m/s here
    (−0.025 at dt = 0.01, −0.002 at dt = 0.002), so the tolerance is 0.02 m/s: it rules out
    the 0.16 s delay that rounding gave (2.635) and the latency-blind dead-beat law (2.648)."""
    def holds(v_t):
        cfg = GuardiansConfig(n_guardians=1, accel_limit=6.0, rho_s=0.6, rho_p=0.4,
                              intruder_speed=v_t, latency=0.17, dt=0.005, capture="hold",
                              hold_time=2.0, guardian_init={"positions": [[0.0, 0.0]]},
                              intruder_azimuth=1.0, warmup=3.0, arrival_spread=0.0,
                              intruder_distance=3.0)
        return bool(run(cfg, pursuit_policy(cfg, "bang"))[0]["captured"][0, 0])

    lo, hi = 2.4, 2.8
    assert holds(lo) and not holds(hi)
    while hi - lo > 1e-3:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    u, rho, tau = 6.0, 1.0, 0.17  # Γ′ = 2uρ/v² − 2uτ/v = 1  ⇔  v² + 2uτ v − 2uρ = 0
    v_crit = -u * tau + np.sqrt((u * tau) ** 2 + 2 * u * rho)
    assert v_crit == pytest.approx(2.591, abs=5e-4)
    assert analysis.gamma_prime(analysis.gamma(u, 0.6, 0.4, v_crit), u, tau, v_crit) == (
        pytest.approx(1.0))
    assert (lo + hi) / 2 == pytest.approx(v_crit, abs=0.02)


@pytest.mark.parametrize("capture", ["energy", "hold"])
def test_static_guardian_captures_every_intruder_within_rho_p_above_cor_5_1(capture):
    """Cor. 5.1: Γ > 2/(1 − α) ⇒ every intruder passing within ρ_p is captured (5.7)."""
    rng = np.random.default_rng(0)
    for alpha in (0.3, 0.5):
        gamma = 1.1 * 2 / (1 - alpha)
        assert analysis.static_guaranteed(gamma, alpha)
        for offset in rng.uniform(0, 0.99, size=4) * alpha:
            cfg = static_config(gamma, alpha, capture=capture, intruder_offset=float(offset))
            metrics, _ = run(cfg, pursuit_policy(cfg), num_envs=6, seed=int(rng.integers(1e6)))
            assert metrics["captured"].all(), (alpha, offset)


def test_certificate_is_non_increasing_under_the_pursuit_law():
    """Prop. 5.2's proof: V = ½‖r‖² + ‖v‖²/(2c) never increases under (5.5) against a
    non-accelerating intruder (up to the integration error of the step)."""
    for gamma in (0.9, 2.0, 5.0):
        cfg = static_config(gamma, capture="hold", hold_time=2.0, dt=0.005, intruder_offset=0.2)
        _, trace = run(cfg, pursuit_policy(cfg), num_envs=8, seed=3, trace=True)
        locked = np.array([t[0] for t in trace])
        V = np.array([t[1] for t in trace])
        both = locked[1:] & locked[:-1]
        assert both.any()
        assert np.max(np.where(both, np.diff(V, axis=0), -np.inf)) < 1e-4


def _circling_capture_rate(gamma, alpha, n_guardians, capture, num_envs=48):
    from mozzie_baselines.guardians import Circling

    cfg = GuardiansConfig.from_nondimensional(gamma, alpha, n_guardians=n_guardians, warmup=6.0,
                                              intruder_distance=4.0, arrival_spread=3.0,
                                              capture=capture)
    cfg = GuardiansConfig.from_kwargs(cfg, guardian_init=Circling.guardian_init(cfg))
    policy = Circling().bind(cfg).reset(seed=0)
    batch = GuardiansBatch(cfg, num_envs)
    obs = batch.reset(seed=1)
    done = np.zeros(num_envs, bool)
    for _ in range(cfg.max_steps):
        res = batch.step(policy(obs))
        obs, done = res.obs, done | res.terminated | res.truncated
        if done.all():
            break
    return batch.metrics()["captured"].mean()


@pytest.mark.parametrize("alpha, gamma", [(0.5, 3.0), (0.5, 1.5), (0.3, 1.5), (0.7, 3.0)])
def test_circling_with_the_appendix_count_captures_from_every_direction(alpha, gamma):
    """Cor. 5.2 with Appendix A.2: when (5.8) holds, N_P > π/θ* circling guardians capture
    intruders from every azimuth and at every arrival time."""
    assert analysis.circling_guaranteed(gamma, alpha)
    n = int(analysis.required_circling_guardians(gamma, alpha))
    for capture in ("energy", "hold"):
        assert _circling_capture_rate(gamma, alpha, n, capture) == 1.0, (n, capture)


def test_a_single_circling_guardian_is_not_enough():
    """The count matters: one guardian on the same circle misses part of the directions."""
    assert _circling_capture_rate(1.5, 0.5, 1, "hold") < 0.8


def test_crystallised_formation_does_not_capture_below_gamma_one():
    """Prop. 5.1 / Fig. 5.9: random swarming with K_r = 0 (the crystallised formation, nearly
    static) at Γ = 0.9, N_P = 10 captures almost never. It captured 0.46 of the trials while the
    perceived, unrecognised intruder counted as a neighbour in (5.16) and pushed the lattice
    along its path."""
    from mozzie_baselines.guardians import RandomSwarming
    from mozzie_eval.common.sweep import capture_probability

    cfg = GuardiansConfig.from_nondimensional(0.9, 0.5, n_guardians=10)
    result = capture_probability(cfg, RandomSwarming(k_r=0.0), trials=100, seed=0)
    assert result.p_enctr.estimate == 1.0
    assert result.p_cap.estimate <= 0.03
