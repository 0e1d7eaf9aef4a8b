"""Closed-form results of Chapter 5 (guardians against a fast intruder) and Appendix A.

Every function is vectorised with numpy: it takes scalars or arrays (broadcast against each
other) and returns the broadcast shape, a numpy scalar for scalar input. Nothing here imports
gymnasium or pettingzoo. Equation numbers are the dissertation's.

Notation: ū_P (``accel_limit``) is the guardian's acceleration bound (A1), ρ_s (``rho_s``) the
perceptual range (A2), ρ_p (``rho_p``) the pursuit-activation distance (A3), v_T
(``intruder_speed``) the intruder's constant speed, τ (``latency``) the command-to-acceleration
delay (§5.4.1). Relative quantities are those of the target with respect to the pursuer:
``r_rel = r_T − r_P`` and ``v_rel = v_T − v_P`` (Definition 5.1).

Places where the printed text needs a reading (each is repeated at the function concerned):

* Prop. 5.2 / (5.6): the certificate guarantees capture for ‖v_T/P(t0)‖ ≤ √(c(ρ_s² − ρ_p²)),
  which is *strictly less* than v0 for every gain c allowed by (5.3). So v0 is the supremum over
  admissible c (reached as c ↑ ū_P/ρ_s), not a bound that holds "independent of the choice of
  c": a given c certifies only :func:`certified_relative_speed`.
* Cor. 5.2's proof squares ρ_p > (v_T − v0)²/ū_P; that is equivalent to (5.8) only while
  v0 ≤ v_T. For v0 > v_T (inside (5.7)) a slow circle suffices and (5.8) is the right statement;
  the squared form fails there for small α and large Γ.
* A.2, last sentence: "close to ∂_3, θ* → π and N → 2". Approaching ∂_3 = {(5.7)} from the
  circling region, (A.4) with (A.5) gives θ* = arcsin(v0/v_T) → π/2 (so π/θ* → 2 and the smallest
  N_P > π/θ* tends to 3); θ* = π (and N_P = 2 by the strict (A.8)) holds only on and beyond ∂_3,
  where a stationary guardian is certified whatever the direction. We take "N → 2" to be the
  limit of the bound π/θ* and "θ* → π" to be a slip for π/2 (or a statement about the far side).
* (5.12) uses U(ρ) = ū_P ρ while Remark 5.1's general U is ū_P(ρ − ū_P/(2k_c)) in the saturated
  zone: the two differ by a constant, and ε_orb, a ratio, depends on which one is used.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "gamma",
    "alpha",
    "gamma_prime",
    "speed_from_nondimensional",
    "static_never_captures",
    "v0",
    "certified_relative_speed",
    "static_guaranteed",
    "circling_guaranteed",
    "circling_speed_tangent",
    "circling_speed_max",
    "circling_speed",
    "v_p1",
    "v_p2",
    "v_p",
    "theta_star",
    "required_circling_guardians",
    "beta_star",
    "pursuit_force",
    "potential",
    "orbit_energy",
    "baseline_orbit_energy",
    "orbit_parameters",
    "orbit_from_parameters",
    "capture_certificate",
    "certificate_level",
    "certificate_captures",
]


def _out(x):
    """Return a numpy scalar for 0-d results, the array otherwise."""
    x = np.asarray(x)
    return x[()] if x.ndim == 0 else x


def _f(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", x, x))


# --------------------------------------------------------------------------------------------
# Nondimensional parameters (5.2), (5.28)
# --------------------------------------------------------------------------------------------


def gamma(accel_limit, rho_s, rho_p, intruder_speed):
    """Nondimensional guardian acceleration Γ = 2 ū_P (ρ_s + ρ_p) / v_T² (5.2).

    Table 5.1's nominal values (ū_P = 2.7, ρ_s = 1, ρ_p = 0.5, v_T = 3) give Γ = 0.9 (Table 5.2).
    """
    u, rs, rp, vt = _f(accel_limit), _f(rho_s), _f(rho_p), _f(intruder_speed)
    return _out(2.0 * u * (rs + rp) / vt**2)


def alpha(rho_s, rho_p):
    """Pursuit activation distance α = ρ_p / ρ_s ∈ (0, 1] (5.2)."""
    return _out(_f(rho_p) / _f(rho_s))


def gamma_prime(gamma, accel_limit, latency, intruder_speed):
    """Latency-augmented guardian acceleration Γ′ = Γ − 2 ū_P τ / v_T (5.28).

    From the escape condition v_T (v_T/ū_P + τ) > ρ_s + ρ_p + v_T²/(2ū_P) of §5.4.3 (the guardian
    idles for τ, then accelerates for t_f = v_T/ū_P): a static guardian with Γ′ < 1 never
    captures. §5.4.3: ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, v_T = 2.6, τ = 0.17 give Γ ≈ 1.78, Γ′ ≈ 0.99.
    """
    g, u, tau, vt = _f(gamma), _f(accel_limit), _f(latency), _f(intruder_speed)
    return _out(g - 2.0 * u * tau / vt)


def speed_from_nondimensional(gamma, alpha, accel_limit=2.7, rho_s=1.0, latency=0.0):
    """Invert (5.2) through the intruder: the (v_T, ρ_p) that realise (Γ, α), returned as
    ``(intruder_speed, rho_p)``.

    The guardians are held fixed (defaults: Table 5.1's ū_P = 2.7, ρ_s = 1) and Γ varies through
    the intruder speed, as §5.3.3 does ("for intruders with different speeds, the value of Γ will
    be different ... even if the guardians' capabilities are fixed"): ρ_p = α ρ_s and
    v_T = √(2 ū_P ρ_s (1 + α) / Γ). Table 5.2's Γ = 0.9, α = 0.5 give back Table 5.1's v_T = 3,
    ρ_p = 0.5; Γ = 0.5 gives v_T = √16.2 ≈ 4.02 m/s.

    With ``latency`` τ > 0, ``gamma`` is read as Γ′ of (5.28), a quadratic in v_T:
    Γ′ v_T² + 2 ū_P τ v_T − 2 ū_P (1 + α) ρ_s = 0, whose positive root is returned (§5.4.4:
    Γ′ = 0.9, α = 0.5, ρ_s = 1, ū_P = 2.0, τ = 0.17 give v_T ≈ 2.23).
    """
    g, a, u, rs, tau = _f(gamma), _f(alpha), _f(accel_limit), _f(rho_s), _f(latency)
    lag = u * tau
    speed = (np.sqrt(lag**2 + 2.0 * g * u * (1.0 + a) * rs) - lag) / g
    return _out(speed), _out(a * rs)


# --------------------------------------------------------------------------------------------
# Capture conditions: Prop. 5.1, Prop. 5.2, Cor. 5.1, Cor. 5.2
# --------------------------------------------------------------------------------------------


def static_never_captures(accel_limit, intruder_speed, rho_s, rho_p):
    """Prop. 5.1 (5.1): a guardian at rest at close encounter never captures if
    ū_P < v_T² / (2 (ρ_p + ρ_s)), which is Γ < 1 (region R_1 of Fig. 5.3)."""
    u, vt, rs, rp = _f(accel_limit), _f(intruder_speed), _f(rho_s), _f(rho_p)
    return _out(u < vt**2 / (2.0 * (rp + rs)))


def v0(gamma, alpha, intruder_speed=1.0):
    """Radius of the capture ball B_v0(v_T): v0 = v_T √(Γ (1 − α) / 2) (5.6).

    Prop. 5.2: a pursuer under (5.5) with (5.3) captures if ‖v_T/P(t0)‖ ≤ v0 at close encounter.
    Strictly, a given gain c certifies ‖v_T/P(t0)‖ ≤ √(c(ρ_s² − ρ_p²)) < v0
    (:func:`certified_relative_speed`); v0 is its supremum as c ↑ ū_P/ρ_s, reached by no
    admissible c. With the default ``intruder_speed=1`` the result is v0 / v_T.
    """
    g, a, vt = _f(gamma), _f(alpha), _f(intruder_speed)
    return _out(vt * np.sqrt(g * (1.0 - a) / 2.0))


def certified_relative_speed(c, rho_s, rho_p):
    """Largest ‖v_T/P(t0)‖ that the certificate of Prop. 5.2 certifies for the gain c:
    √(c (ρ_s² − ρ_p²)), from ½ρ_p² + ‖v‖²/(2c) ≤ ½ρ_s² (proof of Prop. 5.2).

    Under (5.3), c < ū_P/ρ_s, this is below v0 of (5.6) and tends to it as c ↑ ū_P/ρ_s.
    """
    c, rs, rp = _f(c), _f(rho_s), _f(rho_p)
    return _out(np.sqrt(c * (rs**2 - rp**2)))


def static_guaranteed(gamma, alpha):
    """Cor. 5.1 (5.7): a guardian at rest at close encounter is guaranteed to capture if
    Γ > 2 / (1 − α), i.e. v0 > v_T (region R_3 of Fig. 5.3). False for α = 1."""
    g, a = _f(gamma), _f(alpha)
    return _out(g * (1.0 - a) > 2.0)


def circling_guaranteed(gamma, alpha):
    """Cor. 5.2 (5.8): circling O (radius < ρ_p) with enough guardians guarantees capture if
    √(Γ/2) (√(α/(1 + α)) + √(1 − α)) > 1 (region R_2 ∪ R_3 of Fig. 5.3).

    (5.8) says √(ρ_p ū_P) > v_T − v0: the fastest circle of radius ρ_p reaches the near edge of
    B_v0(v_T). The proof's squared form ρ_p > (v_T − v0)²/ū_P agrees with it only while v0 ≤ v_T;
    (5.7) implies (5.8).
    """
    g, a = _f(gamma), _f(alpha)
    return _out(np.sqrt(g / 2.0) * (np.sqrt(a / (1.0 + a)) + np.sqrt(1.0 - a)) > 1.0)


# --------------------------------------------------------------------------------------------
# Appendix A.2: required number of circling guardians
# --------------------------------------------------------------------------------------------


def circling_speed_tangent(gamma, alpha, intruder_speed=1.0):
    """v_P^(1) = √(v_T² − v0²) = v_T √(1 − Γ (1 − α)/2) (A.5): the speed whose velocity can be
    tangent to B_v0(v_T), which maximises θ* of (A.4) over v_P.

    Where v0 ≥ v_T (Cor. 5.1, R_3) there is no tangent: the origin of velocity space lies in
    B_v0 and standing still is certified in every direction, so this returns 0 there.
    """
    g, a, vt = _f(gamma), _f(alpha), _f(intruder_speed)
    return _out(vt * np.sqrt(np.maximum(1.0 - g * (1.0 - a) / 2.0, 0.0)))


def circling_speed_max(gamma, alpha, intruder_speed=1.0):
    """v_P^(2) = √(ρ_p ū_P) = v_T √(Γ α / (2 (1 + α))) (A.6): the fastest circle of radius ρ_p
    that the acceleration bound can hold against the centrifugal acceleration."""
    g, a, vt = _f(gamma), _f(alpha), _f(intruder_speed)
    return _out(vt * np.sqrt(g * a / (2.0 * (1.0 + a))))


def circling_speed(gamma, alpha, intruder_speed=1.0):
    """Chosen circling speed v_P = min(v_P^(1), v_P^(2)) (A.7)."""
    return _out(
        np.minimum(
            _f(circling_speed_tangent(gamma, alpha, intruder_speed)),
            _f(circling_speed_max(gamma, alpha, intruder_speed)),
        )
    )


#: Short aliases with the dissertation's symbols.
v_p1 = circling_speed_tangent
v_p2 = circling_speed_max
v_p = circling_speed


def theta_star(gamma, alpha, v_p=None, intruder_speed=1.0):
    """Largest heading error θ* for which a guardian of speed v_P lies in B_v0(v_T) (A.4):
    θ* = arccos((v_P² + v_T² − v0²) / (2 v_P v_T)).

    ``v_p`` defaults to the circling speed (A.7); pass it in the units of ``intruder_speed``
    (default 1, i.e. speeds normalised by v_T). Where the arccos argument leaves [−1, 1] we clip
    it, which is the exact geometry: above 1 no heading puts a speed v_P inside B_v0 (v_P < v_T −
    v0 or v_P > v_T + v0), so θ* = 0 (and :func:`required_circling_guardians` is inf); below −1
    every heading does (v_P < v0 − v_T, only in R_3), so θ* = π. For v_P = 0, θ* = π if
    v0 ≥ v_T (a guardian at rest is in the closed ball) and 0 otherwise.

    Over v_P the maximum is arcsin(v0/v_T), reached at the tangent speed (A.5) when v0 < v_T.
    """
    g, a, vt = _f(gamma), _f(alpha), _f(intruder_speed)
    vp = _f(circling_speed(g, a, vt)) if v_p is None else _f(v_p)
    r0 = _f(v0(g, a, vt))
    vp, vt, r0 = np.broadcast_arrays(vp, vt, r0)
    den = 2.0 * vp * vt
    pos = den > 0.0
    arg = np.where(pos, (vp**2 + vt**2 - r0**2) / np.where(pos, den, 1.0), 0.0)
    theta = np.arccos(np.clip(arg, -1.0, 1.0))
    at_rest = np.where(r0 >= vt, np.pi, 0.0)
    return _out(np.where(pos, theta, at_rest))


def required_circling_guardians(gamma, alpha):
    """Smallest integer N_P with N_P > π/θ* (A.8), θ* from (A.4) at the speed (A.7).

    Uniformly spaced circling guardians then always include one whose heading is within θ* of
    v_T when the intruder reaches O. Returned as float: inf where θ* = 0 (no circling speed lies
    in B_v0, i.e. (5.8) fails), 2 where θ* = π (on and beyond ∂_3, by the strict (A.8), although
    one static guardian is certified there by Cor. 5.1). N_P tends to inf near ∂_2 (the (5.8)
    boundary) and to 3 approaching ∂_3 from inside R_2 (θ* → π/2, π/θ* → 2). A ratio π/θ* within
    1e-9 (relative) of an integer k is taken as k itself, so N_P = k + 1 (the conservative side);
    e.g. α = 0.5, Γ = 3: v_P = v_T/2, θ* = π/3 (Fig. A.3) and N_P = 4.
    """
    th = _f(theta_star(gamma, alpha))
    pos = th > 0.0
    ratio = np.pi / np.where(pos, th, 1.0)
    n = np.floor(ratio * (1.0 + 1e-9)) + 1.0
    return _out(np.where(pos, n, np.inf))


# --------------------------------------------------------------------------------------------
# Pursuit law (5.4)-(5.5) with the saturation factor of Appendix A.1
# --------------------------------------------------------------------------------------------


def beta_star(r_rel, v_rel, c, b, accel_limit):
    """Saturation factor β of the pursuit force (5.5), from Stewart's theorem (A.1)–(A.3).

    ``r_rel = r_T − r_P`` and ``v_rel = v_T − v_P`` are shaped ``(..., 2)``; ``c``, ``b`` and
    ``accel_limit`` broadcast against the leading dims; the result has the leading shape.
    β = 1 where ‖c r + b v‖ ≤ ū_P, and where A = ‖b v‖ = 0 (nothing to saturate). Otherwise, with
    A = ‖b v‖, B = ‖c r‖, C = ‖c r + b v‖, D = ū_P, E = A² + B² − C², F = 4A²(D² − B²),
    β* = (E + √(E² + F)) / (2A²) (A.3): the largest β with ‖c r + β b v‖ = ū_P, evaluated in the
    cancellation-free form F / (2A²(√(E² + F) − E)) when E < 0.

    Under (5.3) (‖c r‖ < ū_P, guaranteed while ‖r‖ ≤ ρ_s and c < ū_P/ρ_s), F > 0 and β* ∈ (0, 1).
    If (5.3) is violated (‖c r‖ ≥ ū_P), the formula's root may be negative or complex: β is then
    clipped to [0, 1] (a complex root gives 0), so that the force never pushes against the
    damping, and :func:`pursuit_force` norm-saturates the result as (5.19) does.
    """
    r, v = _f(r_rel), _f(v_rel)
    c, b, d = _f(c), _f(b), _f(accel_limit)
    cr = c[..., None] * r
    bv = b[..., None] * v
    a_ = _norm(bv)
    b_ = _norm(cr)
    c_ = _norm(cr + bv)
    a_, b_, c_, d = np.broadcast_arrays(a_, b_, c_, d)
    e = a_**2 + b_**2 - c_**2
    f = 4.0 * a_**2 * (d**2 - b_**2)
    disc = e**2 + f
    real = disc >= 0.0
    sq = np.sqrt(np.where(real, disc, 0.0))
    a2 = np.where(a_ > 0.0, a_**2, 1.0)
    plus = (e + sq) / (2.0 * a2)
    den = 2.0 * a2 * (sq - e)
    stable = np.where(den > 0.0, f / np.where(den > 0.0, den, 1.0), 0.0)
    root = np.where(e >= 0.0, plus, stable)
    root = np.where(real, np.clip(root, 0.0, 1.0), 0.0)
    beta = np.where((c_ <= d) | (a_ == 0.0), 1.0, root)
    return _out(beta)


def pursuit_force(r_rel, v_rel, c, b, accel_limit):
    """Saturated damped-spring pursuit force F = c r_T/P + β b v_T/P (5.5), β from
    :func:`beta_star` (A.3); shape ``(..., 2)``.

    Under (5.3) ‖F‖ ≤ ū_P holds with equality whenever β < 1. If (5.3) is violated the clipped β
    can leave ‖F‖ > ū_P; the result is then scaled to ‖F‖ = ū_P keeping its direction (5.19), so
    the returned force always satisfies (A1).
    """
    r, v = _f(r_rel), _f(v_rel)
    c, b, d = _f(c), _f(b), _f(accel_limit)
    beta = _f(beta_star(r, v, c, b, d))
    force = c[..., None] * r + (beta * b)[..., None] * v
    norm = _norm(force)
    scale = np.minimum(1.0, d / np.maximum(norm, 1e-300))
    return force * scale[..., None]


# --------------------------------------------------------------------------------------------
# Orbiting strategy (5.10)-(5.13)
# --------------------------------------------------------------------------------------------


def potential(rho, accel_limit, k_c=None):
    """Potential U(ρ) of the central force (5.10): ū_P ρ when k_c is None (always saturated, as
    §5.3.1 assumes), else Remark 5.1's k_c ρ²/2 for abs(ρ) < ū_P/k_c and ū_P (ρ − ū_P/(2k_c))
    beyond (continuous at ρ = ū_P/k_c)."""
    rho, u = _f(rho), _f(accel_limit)
    if k_c is None:
        return _out(u * rho)
    k = _f(k_c)
    inner = 0.5 * k * rho**2
    outer = u * (rho - u / (2.0 * k))
    return _out(np.where(np.abs(rho) < u / k, inner, outer))


def orbit_energy(v, rho, accel_limit, k_c=None):
    """Orbit energy E(v, ρ) = v²/2 + U(ρ) (5.11), U from :func:`potential` (Remark 5.1)."""
    v = _f(v)
    return _out(0.5 * v**2 + _f(potential(rho, accel_limit, k_c)))


def _rho_p(gamma, alpha, accel_limit, intruder_speed):
    """ρ_p from (5.2) given Γ, α, ū_P and v_T: ρ_p = α Γ v_T² / (2 ū_P (1 + α))."""
    g, a, u, vt = _f(gamma), _f(alpha), _f(accel_limit), _f(intruder_speed)
    return a * g * vt**2 / (2.0 * u * (1.0 + a))


def baseline_orbit_energy(gamma, alpha, accel_limit, intruder_speed, k_c=None):
    """Baseline energy E_0 = E(v_T − v0, ρ_p) of the circling motion of Cor. 5.2 (§5.3.1, (5.12)).

    Taken literally, also where v0 > v_T (then the speed argument is negative and enters squared).
    """
    vt = _f(intruder_speed)
    speed = vt - _f(v0(gamma, alpha, vt))
    rho = _rho_p(gamma, alpha, accel_limit, vt)
    return _out(_f(orbit_energy(speed, rho, accel_limit, k_c)))


def orbit_parameters(v_max, r_min, gamma, alpha, accel_limit, intruder_speed, k_c=None):
    """Nondimensional orbit parameters ``(eps_orb, omega_orb)`` of (5.12)–(5.13).

    ε_orb = E(v_max, R_min) / E_0 (5.12), with E_0 = E(v_T − v0, ρ_p) and ρ_p = α ρ_s recovered
    from (Γ, α, ū_P, v_T) by (5.2); ω_orb = √(ū_P R_min) / v_max (5.13), 1 for a circular orbit
    (R_min = v_max²/ū_P) and 0 for a radial one (R_min = 0); NaN at v_max = 0, where it is
    undefined (Remark 5.2: the origin maps to the line ε_orb = 0). ``k_c`` selects Remark 5.1's
    general U (default: U = ū_P ρ as in (5.12)); ω_orb does not depend on it.
    """
    v, rm, u = _f(v_max), _f(r_min), _f(accel_limit)
    e0 = _f(baseline_orbit_energy(gamma, alpha, u, intruder_speed, k_c))
    eps = _f(orbit_energy(v, rm, u, k_c)) / e0
    num = np.sqrt(u * rm)
    num, v = np.broadcast_arrays(num, v)
    pos = v > 0.0
    omega = np.where(pos, num / np.where(pos, v, 1.0), np.nan)
    return _out(eps), _out(omega)


def orbit_from_parameters(eps_orb, omega_orb, gamma, alpha, accel_limit, intruder_speed, k_c=None):
    """Invert (5.12)–(5.13): ``(v_max, r_min)`` from (ε_orb, ω_orb) (Remark 5.2).

    With R_min = ω² v_max² / ū_P, E = v_max² (½ + ω²) for U = ū_P ρ, so
    v_max = √(ε E_0 / (½ + ω²)); the map is one-to-one except ε = 0 → the origin. With ``k_c``
    (Remark 5.1) E is increasing in v_max² on each branch of U and the matching branch is solved
    in closed form (a quadratic in v_max² inside ū_P/k_c, linear outside). ω ∈ [0, 1] is expected.
    """
    eps, w, u = _f(eps_orb), _f(omega_orb), _f(accel_limit)
    target = eps * _f(baseline_orbit_energy(gamma, alpha, u, intruder_speed, k_c))
    if k_c is None:
        s = target / (0.5 + w**2)
    else:
        k = _f(k_c)
        # Saturated branch: s (½ + ω²) − ū²/(2k) = target, valid where ω² s / ū ≥ ū / k.
        s_out = (target + u**2 / (2.0 * k)) / (0.5 + w**2)
        # Quadratic branch: (k ω⁴ / (2ū²)) s² + s/2 = target.
        # Positive root (−½ + √(¼ + 4qT)) / (2q), written without cancellation.
        q = k * w**4 / (2.0 * u**2)
        s_quad = 2.0 * target / (0.5 + np.sqrt(0.25 + 4.0 * q * np.maximum(target, 0.0)))
        s = np.where(w**2 * s_out / u >= u / k, s_out, s_quad)
    s = np.maximum(s, 0.0)
    v = np.sqrt(s)
    return _out(v), _out(w**2 * s / u)


# --------------------------------------------------------------------------------------------
# Capture certificate (proof of Prop. 5.2)
# --------------------------------------------------------------------------------------------


def capture_certificate(r_rel, v_rel, c):
    """Energy V = ½‖r_T/P‖² + ‖v_T/P‖² / (2c) of the proof of Prop. 5.2; ``(..., 2)`` arrays in,
    leading shape out. Under (5.5) with (5.3) and a non-accelerating target, V̇ = −β b ‖v‖²/c ≤ 0.
    """
    r, v = _f(r_rel), _f(v_rel)
    c = _f(c)
    rr = np.einsum("...i,...i->...", r, r)
    vv = np.einsum("...i,...i->...", v, v)
    return _out(0.5 * rr + vv / (2.0 * c))


def certificate_level(rho_s, c, intruder_accel=0.0):
    """The capture threshold on V: ½(ρ_s − ū_T/c)², which is ½ρ_s² for ū_T = 0 (Prop. 5.2).

    See :func:`certificate_captures` for where the margin ū_T/c comes from; it is 0 (a level
    that accepts nothing) when ū_T ≥ cρ_s.
    """
    margin = np.maximum(_f(rho_s) - _f(intruder_accel) / _f(c), 0.0)
    return _out(0.5 * margin**2)


def certificate_captures(r_rel, v_rel, c, rho_s, intruder_accel=0.0):
    """The capture criterion V < ½(ρ_s − ū_T/c)²: "energy" (ū_T = 0, §5.3.3/§5.4.4) or
    "robust" (an intruder with ‖a_T‖ ≤ ū_T).

    ū_T = 0 is the proof of Prop. 5.2: under (5.5) with (5.3) and a non-accelerating target,
    cV̇ = −βb‖v‖² ≤ 0, so ½‖r(t)‖² ≤ V(t0) < ½ρ_s². An accelerating target adds v·a_T:
    cV̇ = v·a_T − βb‖v‖², which is positive where ‖v‖ < ū_T/b (near a velocity match, exactly
    where a capture is certified), so V alone proves nothing and the old threshold is not valid
    (``tests/test_capture_certificate.py`` has an intruder escaping from V < ½ρ_s²). Instead:

    (i) Unsaturated (β = 1), the relative motion is the forced linear spring
        r̈ + b ṙ + c r = a_T. Split r = r_h + r_f: the free part r_h keeps its V nonincreasing
        (Prop. 5.2's proof), so ‖r_h(t)‖ ≤ √(2V(t0)); the forced part is r_f = h ∗ a_T with the
        impulse response h, which for an over-damped spring (b² ≥ 4c, as §5.2.2 asks) is ≥ 0
        with ∫h = 1/c, so ‖r_f(t)‖ ≤ ū_T/c for any ‖a_T‖ ≤ ū_T (equality for a constant push:
        the spring's steady lag). Hence ‖r(t)‖ ≤ √(2V(t0)) + ū_T/c < ρ_s when
        V(t0) < ½(ρ_s − ū_T/c)².

    (ii) Saturated (β < 1), ‖βbv‖ ≥ ū_P − c‖r‖, so cV̇ ≤ ‖v‖(ū_T − ū_P + c‖r‖) < 0 wherever
         ‖r‖ < (ū_P − ū_T)/c (≥ ρ_s − ū_T/c under (5.3)): full thrust only drains V.

    The two bound each regime; that their alternation keeps ‖r‖ < ρ_s is checked by
    simulation against the worst intruders we could script (pushing away along r, pumping
    along v, turning), from states across the accepted set. Needs ū_T < cρ_s.
    """
    level = certificate_level(rho_s, c, intruder_accel)
    return _out(_f(capture_certificate(r_rel, v_rel, c)) < _f(level))
