"""Tests for the closed-form results of Chapter 5 and Appendix A (mozzie_envs.analysis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mozzie_envs import analysis as an

pos = st.floats(0.05, 20.0, allow_nan=False, allow_infinity=False)
alphas = st.floats(0.01, 0.99, allow_nan=False)
gammas = st.floats(0.01, 50.0, allow_nan=False)
FAST = settings(max_examples=200, deadline=None)


# ------------------------------------------------------------------ nondimensional parameters


def test_table_5_1_gives_table_5_2():
    assert an.gamma(2.7, 1.0, 0.5, 3.0) == pytest.approx(0.9)
    assert an.alpha(1.0, 0.5) == pytest.approx(0.5)


def test_nominal_inverse_gives_table_5_1():
    speed, rho_p = an.speed_from_nondimensional(0.9, 0.5)
    assert speed == pytest.approx(3.0)
    assert rho_p == pytest.approx(0.5)


def test_gamma_is_varied_through_the_intruder_speed():
    """§5.3.3: Table 5.1's guardians (ū_P = 2.7, ρ_s = 1, ρ_p = 0.5) at Γ = 0.5 meet an
    intruder at v_T = √(2·2.7·1.5/0.5) = √16.2 ≈ 4.02 m/s (5.2)."""
    speed, rho_p = an.speed_from_nondimensional(0.5, 0.5)
    assert speed == pytest.approx(4.02, abs=0.005)
    assert an.gamma(2.7, 1.0, rho_p, speed) == pytest.approx(0.5)


@FAST
@given(gammas, alphas, pos, pos)
def test_round_trip_dimensional(g, a, accel, rho_s):
    vt, rho_p = an.speed_from_nondimensional(g, a, accel, rho_s)
    assert an.gamma(accel, rho_s, rho_p, vt) == pytest.approx(g, rel=1e-9)
    assert an.alpha(rho_s, rho_p) == pytest.approx(a, rel=1e-12)


@FAST
@given(pos, pos, st.floats(0.01, 1.0), pos)
def test_round_trip_nondimensional(accel, rho_s, ratio, vt):
    rho_p = ratio * rho_s
    g, a = an.gamma(accel, rho_s, rho_p, vt), an.alpha(rho_s, rho_p)
    vt2, rho_p2 = an.speed_from_nondimensional(g, a, accel, rho_s)
    assert vt2 == pytest.approx(vt, rel=1e-9)
    assert rho_p2 == pytest.approx(rho_p, rel=1e-12)


def test_vectorised_shapes():
    g = np.linspace(0.5, 3.0, 6).reshape(2, 3)
    a = np.array([0.3, 0.5, 0.7])
    for fn in (
        an.static_guaranteed,
        an.circling_guaranteed,
        an.theta_star,
        an.required_circling_guardians,
        an.circling_speed,
    ):
        assert np.shape(fn(g, a)) == (2, 3)
    assert np.shape(an.v0(g, a, 3.0)) == (2, 3)
    assert np.ndim(an.v0(0.9, 0.5, 3.0)) == 0


def test_gamma_prime_example_5_4_3():
    g = an.gamma(6.0, 0.6, 0.4, 2.6)
    assert g == pytest.approx(1.78, abs=0.005)
    assert an.alpha(0.6, 0.4) == pytest.approx(0.67, abs=0.005)
    assert an.gamma_prime(g, 6.0, 0.17, 2.6) == pytest.approx(0.99, abs=0.005)


def test_gamma_prime_example_5_4_4_and_inverse():
    g = an.gamma(2.0, 1.0, 0.5, 2.23)
    assert an.gamma_prime(g, 2.0, 0.17, 2.23) == pytest.approx(0.90, abs=0.005)
    speed, rho_p = an.speed_from_nondimensional(0.9, 0.5, 2.0, 1.0, latency=0.17)
    assert speed == pytest.approx(2.23, abs=0.005)
    gp = an.gamma_prime(an.gamma(2.0, 1.0, rho_p, speed), 2.0, 0.17, speed)
    assert gp == pytest.approx(0.9, rel=1e-12)


@FAST
@given(pos, pos, pos, st.floats(0.0, 1.0))
def test_gamma_prime_is_delayed_escape_condition(accel, vt, rho_s, tau):
    # §5.4.3: escape iff v_T (v_T/ū + τ) > ρ_s + ρ_p + v_T²/(2ū), with ρ_p = ρ_s/2 here.
    rho_p = 0.5 * rho_s
    gp = an.gamma_prime(an.gamma(accel, rho_s, rho_p, vt), accel, tau, vt)
    lhs = vt * (vt / accel + tau)
    rhs = rho_s + rho_p + vt**2 / (2 * accel)
    assume(abs(lhs - rhs) > 1e-9 * rhs and abs(gp - 1) > 1e-9)
    assert (lhs > rhs) == (gp < 1)


# ------------------------------------------------------------------ capture conditions


@FAST
@given(pos, pos, pos, st.floats(0.01, 1.0))
def test_prop_5_1_iff_gamma_below_one(accel, vt, rho_s, ratio):
    rho_p = ratio * rho_s
    g = an.gamma(accel, rho_s, rho_p, vt)
    assume(abs(g - 1.0) > 1e-9)
    assert bool(an.static_never_captures(accel, vt, rho_s, rho_p)) == (g < 1.0)


@FAST
@given(gammas, alphas, pos)
def test_cor_5_1_iff_v0_exceeds_vt(g, a, vt):
    assume(abs(g * (1 - a) - 2.0) > 1e-9)
    assert bool(an.static_guaranteed(g, a)) == (an.v0(g, a, vt) > vt)


@FAST
@given(gammas, alphas, pos, pos)
def test_cor_5_2_is_radius_condition(g, a, accel, rho_s):
    vt, rho_p = an.speed_from_nondimensional(g, a, accel, rho_s)
    v0 = an.v0(g, a, vt)
    lhs = float(np.sqrt(g / 2) * (np.sqrt(a / (1 + a)) + np.sqrt(1 - a)))
    assume(abs(lhs - 1.0) > 1e-9)
    guaranteed = bool(an.circling_guaranteed(g, a))
    # The general statement: the fastest circle of radius ρ_p reaches speed v_T − v0.
    assert guaranteed == (rho_p > max(vt - v0, 0.0) ** 2 / accel)
    if v0 <= vt:  # the proof's squared form is equivalent only here
        assert guaranteed == (rho_p > (vt - v0) ** 2 / accel)


def test_squared_form_fails_beyond_static_region():
    # small α, large Γ: (5.8) holds but ρ_p > (v_T − v0)²/ū_P does not (v0 ≫ v_T).
    g, a, accel = 40.0, 0.05, 2.7
    vt, rho_p = an.speed_from_nondimensional(g, a, accel)
    assert an.circling_guaranteed(g, a)
    assert not rho_p > (vt - an.v0(g, a, vt)) ** 2 / accel


@FAST
@given(gammas, alphas)
def test_fig_5_3_region_ordering(g, a):
    # R_3 ⊂ R_2 ∪ R_3: (5.7) ⇒ (5.8); and circling never helps where a static guardian fails by
    # more than the circling bound allows: (5.8) ⇒ Γ > min over α of its boundary (≈ 1.153).
    if an.static_guaranteed(g, a):
        assert an.circling_guaranteed(g, a)
    if an.circling_guaranteed(g, a):
        assert g > 1.15


def test_nominal_point_in_region_1():
    assert not an.circling_guaranteed(0.9, 0.5)
    assert not an.static_guaranteed(0.9, 0.5)
    speed, rho_p = an.speed_from_nondimensional(0.9, 0.5)
    assert an.static_never_captures(2.7, speed, 1.0, rho_p)


@FAST
@given(pos, pos, st.floats(0.01, 0.99), st.floats(0.01, 0.999))
def test_v0_is_certified_speed_supremum(accel, rho_s, a, frac):
    rho_p = a * rho_s
    vt = 3.0
    g = an.gamma(accel, rho_s, rho_p, vt)
    c = frac * accel / rho_s  # (5.3)
    v_c = an.certified_relative_speed(c, rho_s, rho_p)
    assert v_c < an.v0(g, a, vt)
    assert an.certified_relative_speed(accel / rho_s, rho_s, rho_p) == pytest.approx(
        an.v0(g, a, vt), rel=1e-12
    )
    # The certificate at close encounter equals ½ρ_s² exactly at the certified speed.
    r = np.array([rho_p, 0.0])
    v = np.array([0.0, v_c])
    assert an.capture_certificate(r, v, c) == pytest.approx(0.5 * rho_s**2, rel=1e-12)


def test_certificate_values():
    r = np.array([[0.3, 0.4], [1.0, 0.0]])
    v = np.array([[0.0, 1.0], [2.0, 0.0]])
    V = an.capture_certificate(r, v, 2.0)
    np.testing.assert_allclose(V, [0.125 + 0.25, 0.5 + 1.0])
    np.testing.assert_array_equal(an.certificate_captures(r, v, 2.0, 1.0), [True, False])


# ------------------------------------------------------------------ β* and the pursuit force


def _random_pursuit(seed, n=4000, violate=False):
    rng = np.random.default_rng(seed)
    accel = rng.uniform(0.5, 5.0, n)
    rho_s = rng.uniform(0.2, 2.0, n)
    c = rng.uniform(0.01, 0.999, n) * accel / rho_s
    b = rng.uniform(0.01, 20.0, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    rad = rho_s * np.sqrt(rng.uniform(0, 1, n)) * (3.0 if violate else 1.0)
    r = np.stack([rad * np.cos(ang), rad * np.sin(ang)], -1)
    v = rng.normal(0, 3.0, (n, 2))
    return r, v, c, b, accel


def test_beta_star_saturates_exactly():
    r, v, c, b, accel = _random_pursuit(0)
    beta = an.beta_star(r, v, c, b, accel)
    assert beta.shape == (len(c),)
    assert np.all(beta > 0) and np.all(beta <= 1)
    full = np.linalg.norm(c[:, None] * r + b[:, None] * v, axis=-1)
    sat = full > accel
    assert sat.any() and (~sat).any()
    np.testing.assert_array_equal(beta[~sat], 1.0)
    got = np.linalg.norm(c[:, None] * r + (beta * b)[:, None] * v, axis=-1)
    np.testing.assert_allclose(got[sat], accel[sat], rtol=1e-9)
    # it is the largest such β: a little more damping exceeds the bound
    more = np.linalg.norm(c[:, None] * r + (1.001 * beta * b)[:, None] * v, axis=-1)
    assert np.all(more[sat] > accel[sat])
    force = an.pursuit_force(r, v, c, b, accel)
    np.testing.assert_allclose(np.linalg.norm(force, axis=-1)[sat], accel[sat], rtol=1e-9)
    np.testing.assert_allclose(force[~sat], (c[:, None] * r + b[:, None] * v)[~sat])


def test_beta_star_matches_stewart_formula_and_batch_dims():
    r = np.array([0.3, -0.2])
    v = np.array([-2.0, 1.5])
    c, b, u = 1.0, 4.0, 2.0
    A = np.linalg.norm(b * v)
    B = np.linalg.norm(c * r)
    C = np.linalg.norm(c * r + b * v)
    E = A**2 + B**2 - C**2
    F = 4 * A**2 * (u**2 - B**2)
    expected = (E + math.sqrt(E**2 + F)) / (2 * A**2)  # (A.3)
    assert an.beta_star(r, v, c, b, u) == pytest.approx(expected, rel=1e-12)
    # Stewart's theorem (A.1) with n = β* A, m = (1 − β*) A, D = ū_P
    n, m = expected * A, (1 - expected) * A
    assert B**2 * m + C**2 * n == pytest.approx(A * (u**2 + m * n), rel=1e-12)
    rr = np.broadcast_to(r, (3, 5, 2))
    vv = np.broadcast_to(v, (3, 5, 2))
    out = an.beta_star(rr, vv, c, b, u)
    assert out.shape == (3, 5)
    np.testing.assert_allclose(out, expected, rtol=1e-12)
    assert an.pursuit_force(rr, vv, c, b, u).shape == (3, 5, 2)


def test_beta_star_guards_and_unsaturated():
    assert an.beta_star([0.5, 0.0], [0.0, 0.0], 1.0, 5.0, 2.0) == 1.0  # A = 0
    assert an.beta_star([0.5, 0.0], [0.1, 0.0], 1.0, 1.0, 2.0) == 1.0  # ‖cr + bv‖ ≤ ū
    # on the boundary exactly
    assert an.beta_star([1.0, 0.0], [1.0, 0.0], 1.0, 1.0, 2.0) == 1.0


def test_beta_star_when_constraint_5_3_violated():
    r, v, c, b, accel = _random_pursuit(1, violate=True)
    beta = an.beta_star(r, v, c, b, accel)
    assert np.all(np.isfinite(beta)) and np.all((beta >= 0) & (beta <= 1))
    force = an.pursuit_force(r, v, c, b, accel)
    assert np.all(np.linalg.norm(force, axis=-1) <= accel * (1 + 1e-12))
    # damping along c r: the formula's root is negative, clipped to 0; force = sat(c r)
    r1, v1 = np.array([3.0, 0.0]), np.array([1.0, 0.0])
    assert an.beta_star(r1, v1, 1.0, 1.0, 2.0) == 0.0
    np.testing.assert_allclose(an.pursuit_force(r1, v1, 1.0, 1.0, 2.0), [2.0, 0.0])


# ------------------------------------------------------------------ Appendix A.2


def test_circling_speeds_formulas():
    g, a, vt = 2.0, 0.5, 3.0
    v0 = an.v0(g, a, vt)
    assert an.circling_speed_tangent(g, a, vt) == pytest.approx(math.sqrt(vt**2 - v0**2))
    accel, rho_p = g * vt**2 / (2 * (1 + a)), a  # (5.2) with ρ_s = 1
    assert an.circling_speed_max(g, a, vt) == pytest.approx(math.sqrt(rho_p * accel))
    assert an.circling_speed(g, a, vt) == pytest.approx(min(math.sqrt(vt**2 - v0**2), 3**0.5))
    assert an.v_p1 is an.circling_speed_tangent
    assert an.circling_speed_tangent(5.0, 0.5) == 0.0  # v0 > v_T: no tangent, rest is optimal


@FAST
@given(st.floats(0.05, 0.95), st.floats(0.05, 0.999))
def test_tangent_speed_maximises_theta(a, frac):
    # choose Γ with v0/v_T = frac < 1, so a tangent exists
    g = 2 * frac**2 / (1 - a)
    vt = 1.0
    vp = np.linspace(1e-4, 2.5, 20001)
    th = an.theta_star(g, a, vp, vt)
    v1 = an.circling_speed_tangent(g, a, vt)
    th1 = an.theta_star(g, a, v1, vt)
    assert th1 == pytest.approx(math.asin(frac), rel=1e-9, abs=1e-12)
    assert np.all(th <= th1 + 1e-12)
    assert vp[np.argmax(th)] == pytest.approx(v1, abs=5e-3)


def test_theta_star_clipping():
    g, a = 2.0, 0.5  # v0 = v_T/√2
    v0 = an.v0(g, a)
    assert an.theta_star(g, a, 1 - v0 - 1e-3) == 0.0  # too slow for B_v0
    assert an.theta_star(g, a, 1 + v0 + 1e-3) == 0.0  # too fast
    assert an.theta_star(g, a, 1 - v0 + 1e-9) == pytest.approx(0.0, abs=1e-3)
    g3 = 5.0  # v0 > v_T
    assert an.theta_star(g3, a, 0.01) == pytest.approx(math.pi)
    assert an.theta_star(g3, a) == pytest.approx(math.pi)  # v_P = 0: at rest
    assert an.theta_star(g, a, 0.0) == 0.0


def test_required_guardians_spot_values():
    # α = 0.5, Γ = 3: v0 = (√3/2) v_T, v_P^(1) = v_T/2 < v_P^(2) = v_T/√2, θ* = π/3 (Fig. A.3),
    # so N_P > 3, N_P = 4.
    assert an.circling_speed(3.0, 0.5) == pytest.approx(0.5)
    assert an.theta_star(3.0, 0.5) == pytest.approx(math.pi / 3)
    assert an.required_circling_guardians(3.0, 0.5) == 4
    # α = 0.5, Γ = 2: v0² = v_T²/2, v_P = v_P^(2) = v_T/√3, cos θ* = (1/3 + 1/2)/(2/√3) = 5√3/12,
    # θ* ≈ 0.76456 rad, π/θ* ≈ 4.109, N_P = 5.
    th = math.acos(5 * math.sqrt(3) / 12)
    assert an.theta_star(2.0, 0.5) == pytest.approx(th, rel=1e-12)
    assert th == pytest.approx(0.76456, abs=1e-5)
    assert an.required_circling_guardians(2.0, 0.5) == 5
    # nominal point (Γ = 0.9, α = 0.5) is outside (5.8): no number suffices
    assert an.required_circling_guardians(0.9, 0.5) == np.inf


def test_required_guardians_grid():
    a = np.array([0.3, 0.5, 0.7])[:, None]
    g = np.array([0.5, 0.9, 1.5, 3.0])[None, :]
    expected = np.array(
        [
            [np.inf, np.inf, 5, 2],
            [np.inf, np.inf, 7, 4],
            [np.inf, np.inf, 15, 5],
        ]
    )
    np.testing.assert_array_equal(an.required_circling_guardians(g, a), expected)


@FAST
@given(gammas, alphas)
def test_finite_guardians_iff_circling_guaranteed(g, a):
    lhs = float(np.sqrt(g / 2) * (np.sqrt(a / (1 + a)) + np.sqrt(1 - a)))
    assume(abs(lhs - 1) > 1e-6)
    n = an.required_circling_guardians(g, a)
    assert np.isfinite(n) == bool(an.circling_guaranteed(g, a))
    if np.isfinite(n):
        th = an.theta_star(g, a)
        assert n > math.pi / th and n - 1 <= math.pi / th * (1 + 1e-9)
        assert n >= 2


def test_limit_near_boundary_2_diverges():
    # ∂_2: the (5.8) boundary, Γ_2(α) = 2 / (√(α/(1+α)) + √(1−α))²
    a = 0.5
    g2 = 2 / (math.sqrt(a / (1 + a)) + math.sqrt(1 - a)) ** 2
    ns = [an.required_circling_guardians(g2 * (1 + d), a) for d in (1e-1, 1e-2, 1e-4, 1e-6)]
    assert all(np.isfinite(ns)) and ns == sorted(ns) and ns[-1] > 1000
    assert an.theta_star(g2 * (1 + 1e-8), a) < 1e-3
    assert an.required_circling_guardians(g2 * (1 - 1e-6), a) == np.inf


def test_limit_near_boundary_3():
    # ∂_3: the (5.7) boundary Γ_3 = 2/(1−α). From inside R_2, θ* → π/2 and π/θ* → 2 (N_P → 3);
    # on the far side a guardian at rest is certified in every direction: θ* = π, N_P = 2.
    a = 0.5
    g3 = 2 / (1 - a)
    th_in = an.theta_star(g3 * (1 - 1e-8), a)
    assert th_in == pytest.approx(math.pi / 2, abs=1e-3)
    assert math.pi / th_in == pytest.approx(2.0, abs=1e-3)
    assert an.required_circling_guardians(g3 * (1 - 1e-8), a) == 3
    assert an.theta_star(g3 * (1 + 1e-8), a) == pytest.approx(math.pi)
    assert an.required_circling_guardians(g3 * (1 + 1e-8), a) == 2
    assert an.required_circling_guardians(g3, a) == 2  # on ∂_3: v0 = v_T, rest is in the ball
    # θ* → π gives N_P → 2 (the (A.8) bound π/θ* → 1⁺)
    assert an.required_circling_guardians(np.array([10.0, 100.0]), 0.3).tolist() == [2.0, 2.0]


# ------------------------------------------------------------------ orbits (5.11)-(5.13)


def test_orbit_energy_and_potential():
    assert an.orbit_energy(2.0, 0.5, 3.0) == pytest.approx(2.0 + 1.5)
    # Remark 5.1: quadratic inside ū/k, linear (continuous) outside
    assert an.potential(0.5, 2.0, k_c=1.0) == pytest.approx(0.125)
    assert an.potential(3.0, 2.0, k_c=1.0) == pytest.approx(2.0 * (3.0 - 1.0))
    lo = an.potential(2.0 - 1e-9, 2.0, k_c=1.0)
    hi = an.potential(2.0 + 1e-9, 2.0, k_c=1.0)
    assert lo == pytest.approx(hi, abs=1e-8)


def test_baseline_energy():
    g, a, u, vt = 0.9, 0.5, 2.7, 3.0
    v0 = an.v0(g, a, vt)
    assert an.baseline_orbit_energy(g, a, u, vt) == pytest.approx(0.5 * (vt - v0) ** 2 + u * 0.5)
    eps, _ = an.orbit_parameters(vt - v0, 0.5, g, a, u, vt)
    assert eps == pytest.approx(1.0)


def test_orbit_roundness_extremes():
    g, a, u, vt = 0.9, 0.5, 2.7, 3.0
    v = np.array([0.5, 1.0, 2.5])
    _, w_circ = an.orbit_parameters(v, v**2 / u, g, a, u, vt)
    np.testing.assert_allclose(w_circ, 1.0)
    eps_rad, w_rad = an.orbit_parameters(v, 0.0, g, a, u, vt)
    np.testing.assert_array_equal(w_rad, 0.0)
    e0 = an.baseline_orbit_energy(g, a, u, vt)
    np.testing.assert_allclose(eps_rad, 0.5 * v**2 / e0)
    # Remark 5.2: the origin maps to ε = 0 (ω undefined); ε = 0 maps back to the origin
    eps0, w0 = an.orbit_parameters(0.0, 0.0, g, a, u, vt)
    assert eps0 == 0.0 and np.isnan(w0)
    for w in (0.0, 0.4, 1.0):
        assert an.orbit_from_parameters(0.0, w, g, a, u, vt) == (0.0, 0.0)


@FAST
@given(
    st.floats(0.05, 5.0),
    st.floats(0.0, 1.0),
    st.floats(0.3, 3.0),
    st.floats(0.1, 0.9),
    st.sampled_from([None, 0.5, 2.0, 50.0]),
)
def test_orbit_round_trip(v, w, g, a, k_c):
    u, vt = 2.7, 3.0
    r_min = w**2 * v**2 / u  # any R_min ∈ [0, v²/ū]
    eps, omega = an.orbit_parameters(v, r_min, g, a, u, vt, k_c=k_c)
    assert 0.0 <= omega <= 1.0 + 1e-12
    v2, r2 = an.orbit_from_parameters(eps, omega, g, a, u, vt, k_c=k_c)
    assert v2 == pytest.approx(v, rel=1e-8)
    assert r2 == pytest.approx(r_min, rel=1e-8, abs=1e-12)


def test_orbit_vectorised():
    g, a, u, vt = 0.5, 0.5, 2.7, 3.0
    eps = np.linspace(0.1, 3.0, 7)[:, None]
    w = np.linspace(0.0, 1.0, 5)[None, :]
    v, r = an.orbit_from_parameters(eps, w, g, a, u, vt)
    assert v.shape == r.shape == (7, 5)
    eps2, w2 = an.orbit_parameters(v, r, g, a, u, vt)
    np.testing.assert_allclose(eps2, np.broadcast_to(eps, (7, 5)), rtol=1e-12)
    np.testing.assert_allclose(w2, np.broadcast_to(w, (7, 5)), rtol=1e-12, atol=1e-15)
