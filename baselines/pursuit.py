"""Scripted pursuer policies for the ``pursuit`` environment (Chapter 4).

Every policy maps pursuer observations ``[x1, x2, x3, vPr, vPt]`` -- the measured LOS state
x = [r, ṙ, rθ̇] of (4.2) and the pursuer's own velocity in the LOS frame -- to a normalised
action u_P / command_limit. Shapes: (B, 5) -> (B, 2), a single (5,) row -> (2,).

Sign conventions (docs/model.md): u = u_T − u_P is the relative acceleration of (4.1)–(4.2); a law
returns the pursuer's own acceleration u_P = [μ_P, σ_P] in the LOS frame, e.g. u_A = −u_des (4.8).
(4.25) and (4.26) are printed as the pursuer's acceleration already: their radial extra terms G
of (4.27) are (4.29)–(4.30).

Range floor: the terms x3²/x1, x2x3/x1 (and θ̇ = x3/x1) blow up in near misses (Remark 4.2,
Fig. 4.7), so every law evaluates them with x1 replaced by max(x1, range_floor); the default
0.1 m equals the collision range r0 of PursuitConfig. The floor never binds in "intercept"
episodes (they end at r < r0) but does in "tracking" runs: in the Fig. 4.7 near miss (dt =
0.0002 s) floors of 0.05 / 0.1 / 0.2 m give E_tot 3.87 / 3.58 / 3.38 for u_A, 6.09 / 5.94 / 5.73
for u_B, 3.63 / 3.43 / 3.12 for Naive1, and decide whether u_C keeps the target (832 / 27.8 / 5.8).

Defaults are the §4.2.4 gains: v_cl = −2, κ = 400, ν = 0.1, N = 2, ε = 0.1, ū_T = 0.5, which
give N'_r = N'_θ = η1 = η2 = 0.5 (the limiting values of (4.17) and of η > ū_T).
"""

from __future__ import annotations

import math

import numpy as np

from mozzie_baselines.pursuit_planner import Replanner
from mozzie_envs.core.validation import (
    require,
    require_bool,
    require_bounded,
    require_nonnegative,
    require_positive,
)
from mozzie_envs.pursuit import OBS_DIM

# §4.2.4 parameters
V_CL = -2.0
KAPPA = 400.0
U_T_BAR = 0.5


def require_closing_speed(v_cl: float) -> float:
    """v_cl must be a finite number < 0 (a closing speed, m/s); returns it as a float."""
    v_cl = require_bounded("v_cl", v_cl)
    require(v_cl < 0, "v_cl", v_cl, "be < 0 (a closing speed)")
    return v_cl


def sat(x: np.ndarray) -> np.ndarray:
    """Saturation (4.23): x for |x| ≤ 1, sign(x) otherwise (docs/model.md's reading)."""
    return np.clip(x, -1.0, 1.0)


# ---------------------------------------------------------------------------- gain conditions
def minimal_gains(u_T_bar: float, v_cl: float, kappa: float) -> tuple[float, float]:
    """Limiting gains (N_r*, N_θ*) of (4.17): N_r > ū_T/|v_cl|, N_θ > √κ ū_T/|v_cl|.

    These are the robustness conditions to an unknown target acceleration bounded by ū_T when
    measurement error is ignored; §4.2.5 names them N_r*, N_θ*.
    """
    speed = abs(v_cl)
    return u_T_bar / speed, math.sqrt(kappa) * u_T_bar / speed


def robust_gains(u_T_bar: float, v_cl: float, kappa: float, e2: float, e3: float,
                 omega: float) -> tuple[float, float]:
    """Limiting gains (N_r, N_θ) of (4.15)–(4.16), robust to target acceleration and error.

    (4.15): N_r > (ū_T + 2ω e3*) / (|v_cl| − e2*);
    (4.16): N_θ > √κ (2ū_T + 2ω e2* + ω e3* + 4κω e3*) / (2|v_cl| − 2√κ e3*),
    valid under (A7): e2* < |v_cl| and e3* < |v_cl|/√κ. With e2* = e3* = 0 they reduce to (4.17).

    As printed these do NOT reproduce §4.3.1's N'_r = 1.1, N'_θ = 12.4 (κ = 10, e2* = 0.56,
    e3* = 0.30, ω = 1, ū_T = 0.5, v_cl = −2): they give N_r = 0.764, N_θ = 21.7, i.e.
    N'_r = 1.53, N'_θ = 13.7 by (4.24). The printed N'_r = 1.1 equals ū_T + 2ω e3*, the bound of
    the saturated-region argument of §4.2.3; we keep the formulas as printed.
    """
    speed, root = abs(v_cl), math.sqrt(kappa)
    if not (e2 < speed and root * e3 < speed):
        raise ValueError(f"(A7) needs e2 < |v_cl| and e3 < |v_cl|/sqrt(kappa); got e2={e2}, "
                         f"e3={e3}, v_cl={v_cl}, kappa={kappa}")
    n_r = (u_T_bar + 2 * omega * e3) / (speed - e2)
    n_theta = (root * (2 * u_T_bar + 2 * omega * e2 + omega * e3 + 4 * kappa * omega * e3)
               / (2 * speed - 2 * root * e3))
    return n_r, n_theta


def primed_gains(n_r: float, n_theta: float, v_cl: float, kappa: float) -> tuple[float, float]:
    """Saturated-law gains of (4.24): N'_r = N_r |v_cl|, N'_θ = N_θ |v_cl| / √κ."""
    return n_r * abs(v_cl), n_theta * abs(v_cl) / math.sqrt(kappa)


# --------------------------------------------------------------- desired relative acceleration
def desired_relative_acceleration(x: np.ndarray, n_r: float, n_theta: float,
                                  v_cl: float = V_CL) -> np.ndarray:
    """u_des of (4.6) for LOS states x (..., ≥3); returns (..., 2).

    u_des = [−x3²/x1 − N_r (x2 − v_cl), (x2/x1 − N_θ) x3]. With u = u_des the Lyapunov function
    V = κ/2 x3² + ½(x2 − v_cl)² of (4.5) decreases as V̇ = −κN_θ x3² − N_r (x2 − v_cl)² (4.7).
    No range floor here: this is the exact expression of the theory.
    """
    x = np.asarray(x, dtype=float)
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([-x3**2 / x1 - n_r * (x2 - v_cl), (x2 / x1 - n_theta) * x3], axis=-1)


def saturated_desired_relative_acceleration(x: np.ndarray, n_r_prime: float,
                                            n_theta_prime: float, v_cl: float = V_CL,
                                            kappa: float = KAPPA) -> np.ndarray:
    """u_des of (4.24) for LOS states x (..., ≥3); returns (..., 2).

    u_des = [−x3²/x1 − N'_r sat(x2/|v_cl| + 1), x2x3/x1 − N'_θ sat(√κ x3/|v_cl|)]; the
    nonlinear terms stay outside sat so that f(x) of (4.2) is still cancelled.
    """
    x = np.asarray(x, dtype=float)
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    speed = abs(v_cl)
    return np.stack([-x3**2 / x1 - n_r_prime * sat(x2 / speed + 1.0),
                     x2 * x3 / x1 - n_theta_prime * sat(math.sqrt(kappa) * x3 / speed)], axis=-1)


# ------------------------------------------------------------------------------------ policies
class PursuitLaw:
    """Base class: a memoryless pursuer policy that uses nothing but its observation.

    Subclasses implement :meth:`_law` on the floored state. ``acceleration`` returns u_P in
    m/s² (LOS [μ_P, σ_P]); calling the policy returns u_P / command_limit, not clipped -- the
    environment clips to [−1, 1] and rescales by its ``command_limit`` (keep the two equal).
    Inside the laws x1 is replaced by max(x1, range_floor) (m), because the x3²/x1 and x2x3/x1
    terms blow up in near misses (docs/model.md).
    """

    def __init__(self, *, command_limit: float = 10.0, range_floor: float = 0.1):
        # Every gain is checked here, as the environments check their fields, so that a bad
        # one fails alike from Python and from a spec ("Naive:mu_star=inf"), naming it.
        self.command_limit = require_positive("command_limit", command_limit)
        self.range_floor = require_positive("range_floor", range_floor)

    def acceleration(self, obs: np.ndarray) -> np.ndarray:
        """Pursuer acceleration u_P (m/s², LOS [μ_P, σ_P]) for observations (..., 5)."""
        obs = np.asarray(obs, dtype=float)
        if obs.shape[-1:] != (OBS_DIM,):
            raise ValueError(f"observations must end in {OBS_DIM} numbers "
                             f"[x1, x2, x3, vPr, vPt]; got shape {obs.shape}")
        x1 = np.maximum(obs[..., 0], self.range_floor)
        return self._law(x1, obs[..., 1], obs[..., 2], obs[..., 3], obs[..., 4])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised action u_P / command_limit (unclipped; the environment clips)."""
        return self.acceleration(obs) / self.command_limit

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode; a no-op for these memoryless laws (part of the interface)."""

    def _law(self, x1, x2, x3, v_r, v_t) -> np.ndarray:
        raise NotImplementedError


class BioInspired(PursuitLaw):
    """u_A: the bio-inspired law u_P = −u_des (4.8), u_des of (4.24) (or (4.6) unsaturated).

    Saturated (default), (4.24) into (4.8):
        μ_P = x3²/x1 + N'_r sat((x2 − v_cl)/|v_cl|),  σ_P = −x2x3/x1 + N'_θ sat(√κ x3/|v_cl|).
    ``saturated=False``, (4.6) into (4.8):
        μ_P = x3²/x1 + N_r (x2 − v_cl),  σ_P = −(x2/x1 − N_θ) x3,
    with N_r = N'_r/|v_cl|, N_θ = N'_θ √κ/|v_cl| (the definitions under (4.24)) unless given.
    Gain conditions: (4.17) N_r > ū_T/|v_cl|, N_θ > √κ ū_T/|v_cl| (i.e. N'_r, N'_θ > ū_T) without
    measurement error; (4.15)–(4.16) with it (see :func:`robust_gains`). The defaults
    N'_r = N'_θ = 0.5 are the limiting values of (4.17) for ū_T = 0.5 (§4.2.4).
    """

    def __init__(self, *, v_cl: float = V_CL, kappa: float = KAPPA, n_r_prime: float = 0.5,
                 n_theta_prime: float = 0.5, saturated: bool = True, n_r: float | None = None,
                 n_theta: float | None = None, **kwargs):
        super().__init__(**kwargs)
        self.v_cl = require_closing_speed(v_cl)
        self.kappa = require_positive("kappa", kappa)  # √κ: the scale of x3 in (4.5)
        self.saturated = require_bool("saturated", saturated)
        self.n_r_prime = require_nonnegative("n_r_prime", n_r_prime)
        self.n_theta_prime = require_nonnegative("n_theta_prime", n_theta_prime)
        speed, root = abs(self.v_cl), math.sqrt(self.kappa)
        self.n_r = self.n_r_prime / speed if n_r is None else require_nonnegative("n_r", n_r)
        self.n_theta = (self.n_theta_prime * root / speed if n_theta is None
                        else require_nonnegative("n_theta", n_theta))

    def desired_relative_acceleration(self, x: np.ndarray) -> np.ndarray:
        """u_des of (4.24) (saturated) or (4.6) for states x (..., ≥3), x1 floored."""
        x = np.asarray(x, dtype=float)
        x = np.concatenate([np.maximum(x[..., :1], self.range_floor), x[..., 1:3]], axis=-1)
        if self.saturated:
            return saturated_desired_relative_acceleration(x, self.n_r_prime, self.n_theta_prime,
                                                           self.v_cl, self.kappa)
        return desired_relative_acceleration(x, self.n_r, self.n_theta, self.v_cl)

    def _law(self, x1, x2, x3, v_r, v_t):
        # (4.8): the pursuer applies −u_des, treating u_T as the disturbance Δ of (4.9).
        return -self.desired_relative_acceleration(np.stack([x1, x2, x3], axis=-1))


class PartialStability(PursuitLaw):
    """u_B: the partial-stability-based law (4.25) of [82], as printed (pursuer acceleration).

        μ_B = x3²/x1 − ν x2 + η1,  σ_B = (−x2/x1 + N) x3 + η2 sat(x3/ε).
    Conditions (§4.2.4): ν, N, ε > 0, η1 > ū_T, η2 > ū_T; defaults are the limiting η = 0.5 with
    ν = 0.1, N = 2, ε = 0.1. Its radial term G_B = −ν x2 + ū_T (4.29). Remark 4.3: needs x2(0) < 0.
    """

    def __init__(self, *, nu: float = 0.1, n: float = 2.0, eta1: float = 0.5, eta2: float = 0.5,
                 epsilon: float = 0.1, **kwargs):
        super().__init__(**kwargs)
        self.nu, self.n, self.epsilon = (require_positive(name, value) for name, value in
                                         (("nu", nu), ("n", n), ("epsilon", epsilon)))
        self.eta1 = require_nonnegative("eta1", eta1)
        self.eta2 = require_nonnegative("eta2", eta2)

    def _law(self, x1, x2, x3, v_r, v_t):
        mu = x3**2 / x1 - self.nu * x2 + self.eta1
        sigma = (-x2 / x1 + self.n) * x3 + self.eta2 * sat(x3 / self.epsilon)
        return np.stack([mu, sigma], axis=-1)


class SlidingMode(PursuitLaw):
    """u_C: the sliding-mode law (4.26) of [54], as printed (pursuer acceleration).

        μ_C = x3²/x1 + η1 sat((x2 − v_cl)/ε),  σ_C = −(N + 1) x2x3/x1 + η2 sat(x3/ε).
    Conditions (§4.2.4): N, ε > 0, η1 > ū_T, η2 > ū_T; defaults η = 0.5, N = 2, ε = 0.1,
    v_cl = −2. Its radial term G_C of (4.30); with ε = |v_cl| μ_C equals μ_A (Remark 4.4).
    """

    def __init__(self, *, v_cl: float = V_CL, n: float = 2.0, eta1: float = 0.5,
                 eta2: float = 0.5, epsilon: float = 0.1, **kwargs):
        super().__init__(**kwargs)
        self.v_cl = require_closing_speed(v_cl)
        self.n = require_positive("n", n)
        self.epsilon = require_positive("epsilon", epsilon)
        self.eta1 = require_nonnegative("eta1", eta1)
        self.eta2 = require_nonnegative("eta2", eta2)

    def _law(self, x1, x2, x3, v_r, v_t):
        mu = x3**2 / x1 + self.eta1 * sat((x2 - self.v_cl) / self.epsilon)
        sigma = -(self.n + 1) * x2 * x3 / x1 + self.eta2 * sat(x3 / self.epsilon)
        return np.stack([mu, sigma], axis=-1)


class Naive(PursuitLaw):
    """u_D: the naive law of §4.2.4: μ_D = μ* (constant), σ_D = σ_A of u_A ((4.24) into (4.8)).

    μ* = 0.4 is "Naive 1" (the default), μ* = 0.7 "Naive 2". No gain condition is claimed for
    it; its radial term is G_D = μ* − x3²/x1 (4.31). σ_A uses v_cl, κ and N'_θ as in
    :class:`BioInspired`.
    """

    def __init__(self, *, mu_star: float = 0.4, v_cl: float = V_CL, kappa: float = KAPPA,
                 n_theta_prime: float = 0.5, **kwargs):
        super().__init__(**kwargs)
        self.mu_star = require_bounded("mu_star", mu_star)  # m/s², either sign
        self._normal = BioInspired(v_cl=v_cl, kappa=kappa, n_theta_prime=n_theta_prime,
                                   **kwargs)

    @property
    def v_cl(self) -> float:
        """v_cl of σ_A (m/s)."""
        return self._normal.v_cl

    @property
    def kappa(self) -> float:
        """κ of σ_A."""
        return self._normal.kappa

    @property
    def n_theta_prime(self) -> float:
        """N'_θ of σ_A (m/s²)."""
        return self._normal.n_theta_prime

    def _law(self, x1, x2, x3, v_r, v_t):
        sigma = self._normal._law(x1, x2, x3, v_r, v_t)[..., 1]
        return np.stack([np.full_like(sigma, self.mu_star), sigma], axis=-1)


class PurePursuit(PursuitLaw):
    """Classic pure pursuit for an acceleration-controlled point mass (not in the text).

    Steer the pursuer's own velocity onto the LOS at speed v_s: μ_P = k (v_s − vPr),
    σ_P = −k vPt, with gain k (1/s) and desired speed v_s (m/s). Defaults k = 2, v_s = 2 (= |v_cl|)
    capture the Fig. 4.6 target. No target-acceleration bound is guaranteed; it needs v_s above
    the target speed.
    """

    def __init__(self, *, gain: float = 2.0, speed: float = 2.0, **kwargs):
        super().__init__(**kwargs)
        self.gain = require_positive("gain", gain)
        self.speed = require_nonnegative("speed", speed)

    def _law(self, x1, x2, x3, v_r, v_t):
        return np.stack([self.gain * (self.speed - v_r), -self.gain * v_t], axis=-1)


class ProportionalNavigation(PursuitLaw):
    """True proportional navigation (missile guidance; not in the text) with a range-rate hold.

    σ_P = N_pn V_c θ̇ with closing speed V_c = −x2 and LOS rate θ̇ = x3/x1 (x1 floored), so
    ẋ3 = (N_pn − 1) x2x3/x1 decays while closing; N_pn = 3 by default.
    Departure from textbook PN: a pursuer starting at rest must also close range, so the radial
    channel holds the closing speed, μ_P = k_r (x2 − v_cl) (k_r = 1 1/s, v_cl = −2 by default).
    """

    def __init__(self, *, n_pn: float = 3.0, k_r: float = 1.0, v_cl: float = V_CL, **kwargs):
        super().__init__(**kwargs)
        self.n_pn = require_positive("n_pn", n_pn)
        self.k_r = require_positive("k_r", k_r)
        self.v_cl = require_closing_speed(v_cl)

    def _law(self, x1, x2, x3, v_r, v_t):
        sigma = self.n_pn * (-x2) * (x3 / x1)
        return np.stack([self.k_r * (x2 - self.v_cl), sigma], axis=-1)


#: Name → class, for the evaluation scripts; instantiate with keywords (e.g. Naive(mu_star=0.7)).
#: ``Replanner`` (``mozzie_baselines.pursuit_planner``) is the model-based reference, not a law of
#: the text; it plans with its bound configuration (``bind``).
PURSUIT_LAWS: dict[str, type[PursuitLaw] | type[Replanner]] = {
    "BioInspired": BioInspired,
    "PartialStability": PartialStability,
    "SlidingMode": SlidingMode,
    "Naive": Naive,
    "PurePursuit": PurePursuit,
    "ProportionalNavigation": ProportionalNavigation,
    "Replanner": Replanner,
}
