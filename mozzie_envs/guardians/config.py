"""Configuration of the guardians environment (Chapter 5): one frozen, validated dataclass."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.core.config_base import EnvConfig
from mozzie_envs.core.validation import (
    MAX_MAGNITUDE,
    bounded,
    check_known_keys,
    real_array,
    require,
    require_bounded,
    require_choice,
    require_finite,
    require_int,
    require_nonnegative,
    require_positive,
)

CAPTURE_CRITERIA = ("energy", "robust", "hold")
#: Initial layouts of the guardians when no ``guardian_init`` is given.
INITIAL_LAYOUTS = ("disc", "ring")
#: Default radius of the "disc" layout per ρ_s√N_P: √2 × the RMS radius (0.29–0.32 ρ_s√N_P for
#: N_P = 6–14) of the lattice that random swarming's K_r = 0 forms after 60 s, so that the
#: uniform disc has the steady-state swarm's size.
DISC_RADIUS_PER_SQRT_N = 0.42
#: Intruder strategies whose intruders can accelerate (the others fly straight, §5.1.2).
ACCELERATING_INTRUDERS = ("adaptive", "agents")
#: Intruder strategies (§5.1.2, §6.2.3): scripted ones, or "agents" (learning intruders).
INTRUDER_STRATEGIES = ("random", "schedule", "grouped", "adaptive", "agents")
REWARDS = ("capture", "payoff")
#: How the intruders' reward is split among them (``intruder_credit``).
INTRUDER_CREDITS = ("team", "own")
#: Levels of the shaping potentials (``shaping_potential``): version 1's, or zero at the end.
SHAPING_POTENTIALS = ("escape", "absorbing")
#: Who steers a guardian: "full", its action at all times; "strategy", the switching (5.9).
CONTROLS = ("full", "strategy")
#: The three payoff regimes of §6.2.3 (keywords to pass with a config).
PAYOFF_PRESETS: dict[str, dict[str, float]] = {
    "pure_guarding": {"eta": 0.0},  # η = 0: guardians lose unless they stop every intruder
    "intermediate": {"eta": 0.5},  # 0 < η < 1: capture after intrusion turns J_i negative in time
    "costly_capture": {"eta": 2.0},  # η > 1: approaching pays only if escape is likely
}


@dataclass(frozen=True)
class IntruderSchedule:
    """An explicit intrusion schedule: arrival time at O (s) and azimuth ψ (rad) per intruder."""

    arrival_times: tuple[float, ...]
    azimuths: tuple[float, ...]

    def __post_init__(self) -> None:
        for name in ("arrival_times", "azimuths"):
            arr = real_array(getattr(self, name), f"intruder_schedule.{name}").ravel()
            require(arr.size > 0 and bounded(arr), f"intruder_schedule.{name}",
                    getattr(self, name),
                    f"be a non-empty sequence of numbers in ±{MAX_MAGNITUDE:g}")
            object.__setattr__(self, name, tuple(float(v) for v in arr))
        require(len(self.arrival_times) == len(self.azimuths), "intruder_schedule",
                self, "give as many azimuths as arrival times")

    @classmethod
    def from_intervals(cls, first: float, intervals: Any, azimuths: Any) -> IntruderSchedule:
        """Arrival times t_1 = first, t_{j+1} = t_j + T_j from the intervals T_j (§5.1.2)."""
        times = float(first) + np.concatenate([[0.0], np.cumsum(np.asarray(intervals, float))])
        return cls(arrival_times=tuple(times), azimuths=tuple(azimuths))

    @classmethod
    def coerce(cls, value: Any) -> IntruderSchedule | None:
        """Accept None, an IntruderSchedule, or a mapping with the two sequences."""
        if value is None or isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            keys = ("arrival_times", "azimuths")
            check_known_keys(value, keys, "intruder_schedule", required=keys)
            return cls(arrival_times=value["arrival_times"], azimuths=value["azimuths"])
        raise ValueError(f"intruder_schedule={value!r} must be None, an IntruderSchedule, or a "
                         "mapping with 'arrival_times' and 'azimuths'")


@dataclass(frozen=True)
class GuardianInit:
    """Explicit initial positions and velocities of the N_P guardians, each shaped (N_P, 2)."""

    positions: tuple[tuple[float, float], ...]
    velocities: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        shapes = []
        for name in ("positions", "velocities"):
            arr = real_array(getattr(self, name), f"guardian_init.{name}")
            require(arr.ndim == 2 and arr.shape[1] == 2 and bounded(arr), f"guardian_init.{name}",
                    getattr(self, name), f"be shaped (N_P, 2), entries in ±{MAX_MAGNITUDE:g}")
            shapes.append(arr.shape)
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in arr))
        require(shapes[0] == shapes[1], "guardian_init", shapes,
                "have positions and velocities of the same shape")

    @classmethod
    def coerce(cls, value: Any) -> GuardianInit | None:
        """Accept None, a GuardianInit, or a mapping with ``positions`` and ``velocities``."""
        if value is None or isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            check_known_keys(value, ("positions", "velocities"), "guardian_init",
                             required=("positions",))
            velocities = value.get("velocities", np.zeros_like(np.asarray(value["positions"])))
            return cls(positions=value["positions"], velocities=velocities)
        raise ValueError(f"guardian_init={value!r} must be None, a GuardianInit, or a mapping "
                         "with 'positions' and 'velocities'")


@dataclass(frozen=True)
class GuardiansConfig(EnvConfig):
    """Parameters of the guardian-swarm task. Defaults are the nominal values of Table 5.1.

    Every field is also a keyword of ``guardians_v1.parallel_env(...)``.
    """

    n_guardians: int = 10
    """N_P, number of guardians (Table 5.1)."""
    accel_limit: float = 2.7
    """ū_P, guardian acceleration bound (A1), m/s²."""
    rho_s: float = 1.0
    """ρ_s, perceptual range (A2), m."""
    rho_p: float = 0.5
    """ρ_p, close-encounter range that triggers pursuit (A3), m."""
    intruder_speed: float = 3.0
    """v_T, intruder speed, m/s."""
    n_intruders: int = 1
    """N_T, number of intruders (each an independent straight pass through O)."""
    dt: float = 0.02
    """Control step, s."""
    latency: float = 0.0
    """Actuation latency τ (s), a whole number τ/dt of steps (§5.4.1: 0.17 s, at dt = 0.01)."""
    observe_in_flight: bool = False
    """With latency, append to each guardian's observation the d = τ/dt commands it has sent
    that are not yet applied (normalised by ū_P, oldest first, 2d entries after the neighbour
    slots, :mod:`mozzie_envs.guardians.layout`): with them the observation is the state of the
    delayed system (its next d accelerations are already decided), without them it is not."""
    max_time: float | None = None
    """Horizon (s); None: warmup + arrival_spread + 2·intruder_distance/v_T + hold_time + 5."""
    warmup: float = 10.0
    """Earliest arrival of an intruder at O (s): the swarm's motion settles before it."""
    arrival_spread: float = 5.0
    """Arrival at O is uniform in [warmup, warmup + arrival_spread] (s), unknown to guardians."""
    intruder_distance: float = 8.0
    """Distance from O at which an intruder appears, and beyond which it has left the area (m)."""
    intruder_azimuth: float | None = None
    """ψ, direction (rad) the intruder comes from; None: uniform on [0, 2π) (§5.1.2)."""
    intruder_offset: float = 0.0
    """Distance of the intruder's path from O (m); 0 passes through O."""
    capture: str | None = None
    """"energy": V_i < ½ρ_s² for a guardian with the intruder locked (§5.3.3, exact for an
    intruder that does not accelerate); "robust": V_i < ½(ρ_s − ū_T/c)², its form for intruders
    with ‖a_T‖ ≤ ū_T (:func:`mozzie_envs.analysis.certificate_captures`); "hold": a locked
    guardian keeps it within ρ_s for ``hold_time``, dated at the start of the hold (Definition
    5.1). None: "energy" for straight-flying intruders, "hold" for intruders that can accelerate
    (``ACCELERATING_INTRUDERS`` with ū_T > 0), see ``capture_rule``."""
    capture_gain: float | None = None
    """c of the capture certificate V = ½‖r‖² + ‖v‖²/(2c); None: the bound ū_P/ρ_s of (5.3)."""
    hold_time: float = 3.0
    """"hold" capture: how long the intruder must stay within ρ_s of its pursuer (s)."""
    k_neighbors: int = 10
    """K, neighbour slots in the observation."""
    full_observation: bool = False
    """Ablation: every agent is perceived at any range and the intruder is always recognised."""
    alert: bool = False
    """One-bit alert channel (§5.3.5): the action gains an alert entry."""
    phi1: float | None = None
    """Sender cone half-angle φ1 (degrees) of (5.29), read as v̂_i·r̂_j/i > cos φ1; None: off."""
    phi2: float | None = None
    """Receiver cone φ2 (degrees) of (5.30), read as v̂_i·v̂_j > cos φ2; None: off."""
    alert_range: float | None = None
    """Range of the alert channel (m); None: ρ_s (§5.3.5)."""
    alert_delay: int = 0
    """Steps between sending an alert bit and its arrival."""
    alert_drop: float = 0.0
    """Probability that an alert bit is lost on a sender→receiver link each step."""
    control: str = "full"
    """"full": a guardian's action commands its acceleration at all times; "strategy": the
    dissertation's switching (5.9), in which the action is the swarming force (and the alert bit)
    and a guardian whose observation shows a recognised intruder (flag 1) runs the pursuit law
    (5.5) on the nearest one instead, at every step, exactly as the scripted strategies do
    (:mod:`mozzie_envs.guardians.pursuit`; its alert bit stays the action's)."""
    pursuit_c: float | None = None
    """c of the "strategy" control's pursuit law (5.5); None: the capture certificate's c."""
    pursuit_b: float | None = None
    """b of the "strategy" control's pursuit law (5.5); None: 2·2·√c (damping ratio 2)."""
    guardian_init: GuardianInit | None = None
    """Explicit initial positions/velocities (the same every episode); None: ``initial_layout``."""
    initial_layout: str = "disc"
    """Without ``guardian_init``, the guardians start at rest: "disc", uniform in a disc of radius
    ``initial_radius`` drawn each episode, the size of the formed swarm, which then reaches its
    steady state within the warm-up (Figs. 5.9 and 5.11 are steady-state results, docs/model.md);
    "ring", on a uniform ring of radius ``initial_radius``, a start still forming at the
    intruder's arrival (the text gives no initial state)."""
    initial_radius: float | None = None
    """Radius of the initial layout (m); None: ``DISC_RADIUS_PER_SQRT_N``·ρ_s·√N_P for the disc,
    ρ_p for the ring (so every path through O meets it)."""
    accel_bias: Any = None
    """Constant acceleration disturbance per guardian (§5.4.2): None, a magnitude (m/s², random
    direction per guardian and episode) or an (N_P, 2) array."""
    intruders: str = "random"
    """Intruder strategy: "random" (independent arrivals), "schedule" (``intruder_schedule``),
    "grouped" (all reach O together, §6.2.3), "adaptive" (gap seeking, see ``intruders.py``), or
    "agents" (learning intruders ``intruder_0 …``)."""
    intruder_schedule: IntruderSchedule | None = None
    """Explicit arrival times (s) and azimuths (rad), one per intruder; followed exactly."""
    intruder_accel_limit: float = 2.7
    """ū_T, the intruders' acceleration bound (m/s²; default ū_P: the same class of vehicle);
    their speed is bounded by v_T."""
    intruder_sense_range: float | None = None
    """An intruder perceives guardians and teammates within this range (m); None: 3ρ_s (it must
    see a swarm early enough to react at v_T)."""
    intruder_k_neighbors: int = 10
    """Neighbour slots in an intruder's observation; 0: it sees no one (an "adaptive" intruder
    then flies straight)."""
    intrusion_radius: float = 0.1
    """An intruder intrudes when its path comes this close to O (m)."""
    reward: str = "capture"
    """"capture": the guardians share ``capture_reward``/``encounter_reward``; "payoff": the
    zero-sum payoff of §6.2.3, paid as events happen (intruders +, guardians −)."""
    intruder_credit: str = "team"
    """Who among the intruders is paid for an event: "team", every intruder in the game the
    team's reward (the sum J_I = Σ J_i); "own", each intruder only its own events (its J_i of
    (6.1): its intrusion's V_int, its capture's −η), the credit of a learner whose rows end at
    their own resolution (a shared reward pays an intruder that lingers for its teammates'
    intrusions). The guardians' reward and every metric are the same under both."""
    eta: float = 0.5
    """η, what a capture costs the intruders (Fig. 6.1); see ``PAYOFF_PRESETS``."""
    payoff_tau: float = math.inf
    """τ of V_int(t) = exp(−(t − t0)/τ) (6.2), s; ``math.inf`` gives V_int ≡ 1."""
    capture_reward: float = 1.0
    """"capture" reward: shared by the guardians for each capture."""
    encounter_reward: float = 0.0
    """"capture" reward: shared by the guardians for each first close encounter (< ρ_p)."""
    station_cost: float = 0.0
    """"capture" reward shaping (not in the text, 0 = off): the guardians pay this, per second,
    times the mean over the swarm of (‖r_i‖/ρ_s)², their distance from the protected point O,
    so that a learner keeps the swarm on station before any capture has been seen."""
    certificate_shaping: float = 0.0
    """"capture" reward shaping (not in the text, 0 = off), potential-based: the guardians earn
    this times the change of Φ = Σ_j φ_j each step, φ_j = −min(V_j/(½ρ_s²), 10) where V_j is
    the smallest capture certificate ½‖r‖² + ‖v‖²/(2c) (Prop. 5.2) of intruder j among the
    guardians perceiving it (φ_j = −10 when none does, 0 once it is captured), so that a
    learner is paid for closing in on the capture condition V < ½ρ_s² before it has captured.
    Paid as ``shaping_gamma``·Φ(s′) − Φ(s); ``shaping_potential`` sets the level of Φ."""
    formation_shaping: float = 0.0
    """"capture" reward shaping (not in the text, 0 = off), potential-based: the guardians earn
    this times ``shaping_gamma``·Φ_f(s′) − Φ_f(s), Φ_f = −mean_i (‖r_i‖/ρ_s)² over the guardians
    still in the swarm: a formation term that, unlike ``station_cost``, leaves the optimal
    policy unchanged (Ng et al. 1999), so it cannot pay for staying near O instead of
    intercepting."""
    shaping_gamma: float = 1.0
    """γ of the shaping terms, γΦ(s′) − Φ(s) each step: the learner's discount per environment
    step, in (0, 1]. With the learner's γ and ``shaping_potential="absorbing"`` the shaping
    leaves the learner's optimal policy unchanged (Ng et al. 1999)."""
    shaping_potential: str = "escape"
    """Level of the shaping potentials. "escape" (version 1): φ_j = −10 for an intruder no
    guardian perceives, also once it has gone, and 0 once captured, so that with γ = 1 the
    certificate term sums to 10 per capture over an episode (a capture bonus); Φ_f as defined.
    "absorbing": φ_j = 10 − min(V_j/(½ρ_s²), 10) for an intruder in the game and 0 for one
    out of it (not yet arrived, captured or gone), and Φ_f = 0 once the episode has ended
    (every intruder captured or gone; a truncation keeps its state's Φ_f): both potentials
    vanish at the absorbing states, as Ng et al.'s policy invariance needs, so that the
    discounted shaping of an episode sums to −Φ(s_0) whatever the policy (0 for the
    certificate term: no intruder is in the game at the start)."""

    def __post_init__(self) -> None:
        self._check_field_types()
        require_int("n_guardians", self.n_guardians, 1)
        require_int("n_intruders", self.n_intruders, 1)
        require_int("k_neighbors", self.k_neighbors, 0)
        require_int("alert_delay", self.alert_delay, 0)
        for name in ("accel_limit", "rho_s", "rho_p", "intruder_speed", "dt", "intruder_distance",
                     "hold_time"):
            require_positive(name, getattr(self, name))
        require(self.rho_p <= self.rho_s, "rho_p", self.rho_p,
                f"not exceed rho_s={self.rho_s}")
        for name in ("latency", "warmup", "arrival_spread", "intruder_offset"):
            require_nonnegative(name, getattr(self, name))
        require(self.intruder_offset < self.intruder_distance, "intruder_offset",
                self.intruder_offset, f"be < intruder_distance={self.intruder_distance}")
        travel = self.intruder_distance / self.intruder_speed
        require(self.warmup >= travel, "warmup", self.warmup,
                f"be >= intruder_distance/intruder_speed = {travel:.3g} s "
                "(the intruder appears at t >= 0)")
        if self.max_time is not None:
            require_positive("max_time", self.max_time)
        if self.intruder_azimuth is not None:
            require_bounded("intruder_azimuth", self.intruder_azimuth)
        if self.capture is not None:
            require_choice("capture", self.capture, CAPTURE_CRITERIA)
        if self.capture_gain is not None:
            require_positive("capture_gain", self.capture_gain)
        for name in ("phi1", "phi2"):
            value = getattr(self, name)
            if value is not None:
                require_finite(name, value)
                require(0 < value <= 180, name, value, "be in (0, 180] degrees")
        if self.alert_range is not None:
            require_positive("alert_range", self.alert_range)
        require_finite("alert_drop", self.alert_drop)
        require(0 <= self.alert_drop <= 1, "alert_drop", self.alert_drop, "be in [0, 1]")
        object.__setattr__(self, "guardian_init", GuardianInit.coerce(self.guardian_init))
        if self.guardian_init is not None:
            require(len(self.guardian_init.positions) == self.n_guardians, "guardian_init",
                    f"{len(self.guardian_init.positions)} guardians",
                    f"give n_guardians={self.n_guardians} rows")
        require_choice("initial_layout", self.initial_layout, INITIAL_LAYOUTS)
        if self.initial_radius is not None:
            require_nonnegative("initial_radius", self.initial_radius)
        self._check_bias()
        for name in ("capture_reward", "encounter_reward"):
            require_bounded(name, getattr(self, name))
        require_nonnegative("station_cost", self.station_cost)
        require_nonnegative("certificate_shaping", self.certificate_shaping)
        require_nonnegative("formation_shaping", self.formation_shaping)
        require_finite("shaping_gamma", self.shaping_gamma)
        require(0 < self.shaping_gamma <= 1, "shaping_gamma", self.shaping_gamma,
                "be in (0, 1]")
        require_choice("shaping_potential", self.shaping_potential, SHAPING_POTENTIALS)
        require_choice("intruders", self.intruders, INTRUDER_STRATEGIES)
        require_choice("reward", self.reward, REWARDS)
        require_choice("intruder_credit", self.intruder_credit, INTRUDER_CREDITS)
        require_choice("control", self.control, CONTROLS)
        for name in ("pursuit_c", "pursuit_b"):
            if getattr(self, name) is not None:
                require_positive(name, getattr(self, name))
        schedule = IntruderSchedule.coerce(self.intruder_schedule)
        object.__setattr__(self, "intruder_schedule", schedule)
        if schedule is not None:
            require(len(schedule.arrival_times) == self.n_intruders, "intruder_schedule",
                    f"{len(schedule.arrival_times)} intruders",
                    f"list one arrival and azimuth per intruder (n_intruders={self.n_intruders})")
            travel = math.sqrt(max(self.intruder_distance**2 - self.intruder_offset**2, 0.0))
            require(min(schedule.arrival_times) >= travel / self.intruder_speed,
                    "intruder_schedule.arrival_times", schedule.arrival_times,
                    f"be >= {travel / self.intruder_speed:.3g} s (intruders appear at t >= 0)")
        require(self.intruders != "schedule" or schedule is not None, "intruders",
                self.intruders, "come with an intruder_schedule")
        require_nonnegative("intruder_accel_limit", self.intruder_accel_limit)
        if self.capture_rule == "robust":
            self._check_robust()
        if self.intruder_sense_range is not None:
            require_positive("intruder_sense_range", self.intruder_sense_range)
        require_int("intruder_k_neighbors", self.intruder_k_neighbors, 0)
        require_positive("intrusion_radius", self.intrusion_radius)
        require_nonnegative("eta", self.eta)
        require(self.payoff_tau > 0, "payoff_tau", self.payoff_tau, "be > 0 (math.inf allowed)")
        self._check_time_scales()

    def _check_robust(self) -> None:
        """The "robust" certificate needs (5.3) and a spring that outpulls ū_T within ρ_s."""
        bound = self.accel_limit / self.rho_s
        require(self.certificate_gain <= bound, "capture_gain", self.certificate_gain,
                f"be <= accel_limit/rho_s = {bound:.4g} ((5.3)) for capture='robust'")
        most = self.certificate_gain * self.rho_s
        require(self.intruder_accel_limit < most, "intruder_accel_limit",
                self.intruder_accel_limit,
                f"be < capture_gain·rho_s = {most:.4g} for capture='robust' (the certificate "
                "½(ρ_s − ū_T/c)² accepts no state otherwise; use capture='hold')")

    def _check_bias(self) -> None:
        bias = self.accel_bias
        if bias is None:
            return
        if np.ndim(bias) == 0:
            require_nonnegative("accel_bias", bias)
            return
        arr = real_array(bias, "accel_bias")
        require(arr.shape == (self.n_guardians, 2) and bounded(arr), "accel_bias", bias,
                f"be None, a magnitude, or shaped ({self.n_guardians}, 2) with entries in "
                f"±{MAX_MAGNITUDE:g}")
        object.__setattr__(self, "accel_bias", tuple(tuple(float(v) for v in r) for r in arr))

    # ---------------------------------------------------------------- constructors
    @classmethod
    def from_nondimensional(cls, gamma: float, alpha: float, n_guardians: int = 10,
                            accel_limit: float = 2.7, rho_s: float = 1.0,
                            **kwargs: Any) -> GuardiansConfig:
        """A config with Γ and α of (5.2): the guardians' ū_P and ρ_s are kept (Table 5.1's by
        default) and Γ is set through the intruder speed v_T, with ρ_p = αρ_s (§5.3.3; see
        :func:`analysis.speed_from_nondimensional`)."""
        require_positive("gamma", gamma)
        require_finite("alpha", alpha)
        require(0 < alpha <= 1, "alpha", alpha, "be in (0, 1]")
        require_positive("accel_limit", accel_limit)
        require_positive("rho_s", rho_s)
        for name in ("intruder_speed", "rho_p"):
            require(name not in kwargs, name, kwargs.get(name),
                    "not be given: Γ and α of (5.2) set it")
        speed, rho_p = analysis.speed_from_nondimensional(gamma, alpha, accel_limit, rho_s)
        return cls.from_kwargs(n_guardians=n_guardians, rho_s=rho_s, rho_p=float(rho_p),
                               intruder_speed=float(speed), accel_limit=accel_limit, **kwargs)

    # ------------------------------------------------------------------ derived
    @property
    def gamma(self) -> float:
        """Γ = 2ū_P(ρ_s + ρ_p)/v_T² (5.2)."""
        return float(analysis.gamma(self.accel_limit, self.rho_s, self.rho_p, self.intruder_speed))

    @property
    def alpha(self) -> float:
        """α = ρ_p/ρ_s (5.2)."""
        return float(analysis.alpha(self.rho_s, self.rho_p))

    @property
    def gamma_prime(self) -> float:
        """Latency-augmented Γ′ = Γ − 2ū_Pτ/v_T (5.28), with the effective delay d·dt."""
        return float(analysis.gamma_prime(self.gamma, self.accel_limit, self.effective_latency,
                                          self.intruder_speed))

    @property
    def v0(self) -> float:
        """Relative speed at close encounter that guarantees capture, v0 of (5.6)."""
        return float(analysis.v0(self.gamma, self.alpha, self.intruder_speed))

    @property
    def capture_rule(self) -> str:
        """The capture criterion in force: ``capture``, or by default "hold" where the intruders
        can accelerate (the certificate of (5.6) assumes they do not) and "energy" otherwise."""
        if self.capture is not None:
            return self.capture
        return "hold" if self.intruders_accelerate else "energy"

    @property
    def intruders_accelerate(self) -> bool:
        """Whether the intruders can accelerate: adaptive or learning ones with ū_T > 0."""
        return self.intruders in ACCELERATING_INTRUDERS and self.intruder_accel_limit > 0

    @property
    def certificate_level(self) -> float:
        """The capture threshold on V: ½ρ_s² ("energy"), ½(ρ_s − ū_T/c)² ("robust")."""
        margin = self.intruder_accel_limit if self.capture_rule == "robust" else 0.0
        return float(analysis.certificate_level(self.rho_s, self.certificate_gain, margin))

    @property
    def certificate_gain(self) -> float:
        """c of the capture certificate (default ū_P/ρ_s, the bound of (5.3))."""
        return self.accel_limit / self.rho_s if self.capture_gain is None else self.capture_gain

    @property
    def horizon(self) -> float:
        """The episode horizon in seconds (``max_time`` or its default)."""
        if self.max_time is not None:
            return self.max_time
        hold = self.hold_time if self.capture_rule == "hold" else 0.0
        last = (max(self.intruder_schedule.arrival_times) if self.intruder_schedule is not None
                else self.warmup + self.arrival_spread)
        return last + 2 * self.intruder_distance / self.intruder_speed + hold + 5.0

    @property
    def start_radius(self) -> float:
        """Radius of the initial layout (m): ``initial_radius`` or its default."""
        if self.initial_radius is not None:
            return self.initial_radius
        if self.initial_layout == "ring":
            return self.rho_p
        return DISC_RADIUS_PER_SQRT_N * self.rho_s * math.sqrt(self.n_guardians)

    @property
    def sense_range(self) -> float:
        """An intruder's perceptual range (m)."""
        return 3 * self.rho_s if self.intruder_sense_range is None else self.intruder_sense_range

    @property
    def in_flight_steps(self) -> int:
        """The commands in flight that a guardian observes: d = τ/dt with ``observe_in_flight``,
        else 0."""
        return self.delay if self.observe_in_flight else 0

    @property
    def n_agents(self) -> int:
        """N_P + N_T particles in the core."""
        return self.n_guardians + self.n_intruders

    @property
    def channel_range(self) -> float:
        """Range of the alert channel (m)."""
        return self.rho_s if self.alert_range is None else self.alert_range

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly description, with the derived Γ, α, Γ′ and v0."""
        out = {name: getattr(self, name) for name in self.field_names()}
        for name in ("guardian_init", "intruder_schedule"):
            if getattr(self, name) is not None:
                out[name] = dataclasses.asdict(getattr(self, name))
        out.update(gamma=self.gamma, alpha=self.alpha, gamma_prime=self.gamma_prime, v0=self.v0,
                   capture_rule=self.capture_rule)
        return out
