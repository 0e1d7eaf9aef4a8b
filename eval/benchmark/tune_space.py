"""The search space of ``mozzie-tune`` (:mod:`mozzie_eval.benchmark.tune`): the tunable strategies,
their free gains and bounds, the [0, 1]^d box the search runs in, and the spec strings scored."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mozzie_eval.benchmark.policies import make_policy

#: Significant digits of the scored (and written) parameters.
DIGITS = 4
#: Gains of the random-swarming family: K_r, W (rad/√s), k_c, b_c, k_s of (5.14)–(5.18).
_SWARMING = {"k_r": (0.0, 1.0), "w": (0.2, 4.0), "k_c": (0.2, 4.0), "b_c": (0.0, 3.0),
             "k_s": (0.0, 10.0)}
#: Free gains and their bounds per guardian strategy (Table 5.1's ū_P = 2.7 m/s², ρ_s = 1 m).
#: Every guardian strategy also tunes the pursuit gains c ∈ [0.5, ū_P/ρ_s] (the bound (5.3)) and
#: b of (5.5).
_GUARDIAN_SPACES: dict[str, dict[str, tuple[float, float]]] = {
    "Static": {"k_p": (0.0, 10.0), "k_d": (0.0, 10.0)},
    "RandomSwarming": dict(_SWARMING),
    "VelocityAlignment": {**_SWARMING, "b_a": (0.0, 20.0)},
    "Orbiting": {"r_min": (0.0, 1.5), "v_max": (0.3, 3.0)},
    "Circling": {"radius": (0.1, 1.0), "speed": (0.1, 2.5)},
}
#: Desired closing speed v_cl (m/s) of the laws that hold one: v_cl < 0 ((4.3), (4.6)); the
#: §4.2.4 value −2 inside.
_V_CL = (-4.0, -0.2)
#: Pursuit laws (mozzie_baselines.pursuit): their free gains, by name. Structural choices stay
#: fixed: BioInspired's ``saturated`` (u_A is (4.24) into (4.8)) and its n_r/n_theta (derived
#: from the primed gains under (4.24)), Naive's v_cl (σ_A depends on v_cl and κ only through
#: √κ/|v_cl| (4.24), so κ alone tunes it), and every law's ``range_floor`` and ``command_limit``
#: (the environment's).
PURSUIT_LAWS = ("BioInspired", "PartialStability", "SlidingMode", "Naive", "PurePursuit",
                "ProportionalNavigation")
#: Gains searched on a logarithmic scale (their box spans decades): κ from §4.3.1's 10 to beyond
#: §4.2.4's 400, and N'_θ from its limiting value ū_T to past (4.16)'s 12.4–13.7.
LOG_SCALE: dict[str, frozenset[str]] = {"BioInspired": frozenset({"kappa", "n_theta_prime"}),
                                        "Naive": frozenset({"kappa", "n_theta_prime"})}
GUARDIAN_STRATEGIES = tuple(_GUARDIAN_SPACES)
TUNABLE = (*GUARDIAN_STRATEGIES, *PURSUIT_LAWS)


def strategy_team(strategy: str) -> str:
    """The team whose strategy ``strategy`` is ("guardians" or "pursuer")."""
    if strategy in _GUARDIAN_SPACES:
        return "guardians"
    if strategy in PURSUIT_LAWS:
        return "pursuer"
    raise ValueError(f"strategy={strategy!r} must be one of {list(TUNABLE)}")


def _pursuit_space(strategy: str, config: Any) -> dict[str, tuple[float, float]]:
    """The free gains of a pursuit law under ``config`` (Chapter 4's conditions on them).

    ū_T is the task's target bound (A3). Where the text asks η > ū_T or N' > ū_T the box starts
    at the limiting value ū_T itself, as §4.2.4 chooses it ("if N > a is required, we choose
    N = a"). The robust-to-noise gains (4.15)–(4.16) and their assumption (A7) are not imposed,
    on the noisy tasks either: the text's own noisy experiments do without them (§4.3.1: the
    hovercraft captured with the (4.17) gains, the robust ones being conservative; §4.3.2 ran
    the §4.2.4 gains, κ = 400, outside (A7)), and the boxes contain them. Nor is (4.33), which
    is stated for the evasive target (4.32) only.
    """
    u_t = float(config.target_accel_limit)
    eta = (u_t, 5.0)  # η1, η2 > ū_T (under (4.26))
    spaces: dict[str, dict[str, tuple[float, float]]] = {
        # u_A, (4.24) into (4.8): v_cl < 0, κ > 0 (4.5); (4.17) through (4.24): N'_r > ū_T,
        # N'_θ > ū_T; the upper ends hold (4.15)'s N'_r = 1.1–1.5 and (4.16)'s N'_θ = 12.4–13.7.
        "BioInspired": {"v_cl": _V_CL, "kappa": (1.0, 1000.0), "n_r_prime": (u_t, 5.0),
                        "n_theta_prime": (u_t, 15.0)},
        # u_B (4.25): ν, N, ε > 0, η1, η2 > ū_T.
        "PartialStability": {"nu": (0.01, 2.0), "n": (0.1, 10.0), "eta1": eta, "eta2": eta,
                             "epsilon": (0.01, 2.0)},
        # u_C (4.26): N, ε > 0, η1, η2 > ū_T; ε ≤ |v_cl| keeps the robustness (Remark 4.4),
        # enforced by feasible().
        "SlidingMode": {"v_cl": _V_CL, "n": (0.1, 10.0), "eta1": eta, "eta2": eta,
                        "epsilon": (0.01, 4.0)},
        # u_D: μ* constant, no gain condition claimed (Naive 1, 2: μ* = 0.4, 0.7); σ_D = σ_A,
        # so κ > 0 and N'_θ > ū_T (4.17) as for u_A.
        "Naive": {"mu_star": (0.0, 2.0), "kappa": (1.0, 1000.0),
                  "n_theta_prime": (u_t, 15.0)},
        # Not in the text: gain k > 0 and a speed v_s above the target's (its docstring), i.e.
        # at least the task's largest initial target speed.
        "PurePursuit": {"gain": (0.1, 10.0),
                        "speed": (max(0.5, float(config.initial_target_speed)), 5.0)},
        # Not in the text: N_pn > 1 so that ẋ3 = (N_pn − 1) x2x3/x1 decays while closing (its
        # docstring), the radial hold's k_r > 0 and v_cl < 0.
        "ProportionalNavigation": {"n_pn": (1.0, 10.0), "k_r": (0.1, 10.0), "v_cl": _V_CL},
    }
    return dict(spaces[strategy])


def search_space(strategy: str, config: Any) -> dict[str, tuple[float, float]]:
    """The free gains of ``strategy`` and their (low, high) bounds under ``config``."""
    if strategy_team(strategy) == "pursuer":
        return _pursuit_space(strategy, config)
    c_max = float(config.accel_limit) / float(config.rho_s)  # (5.3)
    return {**_GUARDIAN_SPACES[strategy], "c": (min(0.5, c_max), c_max), "b": (1.0, 20.0)}


def feasible(strategy: str, params: dict[str, float], config: Any) -> dict[str, float]:
    """``params`` moved onto the strategy's admissible set: an orbit's pericentre R_min is at
    most v_max²/ū_P (Fig. 5.4-a), a circle's speed at most √(ū_P R) (the central force), the
    sliding-mode ε at most |v_cl| (Remark 4.4)."""
    out = dict(params)
    if strategy == "SlidingMode":  # |v_cl| is a rounded number already
        out["epsilon"] = min(out["epsilon"], abs(out["v_cl"]))
    if strategy_team(strategy) != "guardians":
        return out
    u = float(config.accel_limit)
    if strategy == "Orbiting" and out["r_min"] > out["v_max"] ** 2 / u:
        out["r_min"] = _round_down(out["v_max"] ** 2 / u)
    if strategy == "Circling" and out["speed"] > math.sqrt(u * out["radius"]):
        out["speed"] = _round_down(math.sqrt(u * out["radius"]))
    return out


def defaults(strategy: str, config: Any) -> dict[str, float]:
    """The strategy's current default value of every free gain (read from a bound instance)."""
    policy = make_policy(strategy, strategy_team(strategy), config)
    if callable(getattr(policy, "bind", None)):
        policy = policy.bind(config)
    return {name: float(getattr(policy, name)) for name in search_space(strategy, config)}


def _round(value: float) -> float:
    return float(f"{float(value):.{DIGITS}g}")


def _round_down(value: float) -> float:
    """The largest number of :data:`DIGITS` significant digits not above ``value`` (> 0)."""
    scale = 10.0 ** (DIGITS - 1 - math.floor(math.log10(value)))
    return _round(math.floor(value * scale * (1 - 1e-12)) / scale)


def spec_string(strategy: str, params: dict[str, float]) -> str:
    """``"Name:key=value,..."`` (a :mod:`mozzie_eval.benchmark.policies` spec); no params:
    ``"Name"``."""
    if not params:
        return strategy
    return f"{strategy}:" + ",".join(f"{k}={v!r}" for k, v in params.items())


def _from_unit(x: float, low: float, high: float, log: bool) -> float:
    return low * (high / low) ** x if log else low + x * (high - low)


def _to_unit(value: float, low: float, high: float, log: bool) -> float:
    if log:
        return math.log(value / low) / math.log(high / low) if value > 0 else 0.0
    return (value - low) / (high - low)


def decode(strategy: str, x: Sequence[float], config: Any) -> dict[str, float]:
    """Gains of a point x of the [0, 1]^d box (clipped into it), rounded and made feasible;
    the gains of :data:`LOG_SCALE` are spread geometrically over their bounds."""
    space, log = search_space(strategy, config), LOG_SCALE.get(strategy, frozenset())
    x = np.clip(np.asarray(x, float), 0.0, 1.0)
    params = {name: _round(_from_unit(float(xi), lo, hi, name in log))
              for (name, (lo, hi)), xi in zip(space.items(), x, strict=True)}
    return feasible(strategy, params, config)


def encode(strategy: str, params: dict[str, float], config: Any) -> np.ndarray:
    """The point of the [0, 1]^d box of ``params`` (values outside the bounds clipped)."""
    space, log = search_space(strategy, config), LOG_SCALE.get(strategy, frozenset())
    return np.array([np.clip(_to_unit(params[n], lo, hi, n in log), 0.0, 1.0)
                     for n, (lo, hi) in space.items()])

