"""Guardians, version 1: a swarm of guardians defends a point O against a fast intruder (Ch. 5).

Description
    N_P unit-mass guardians with bounded acceleration ‖a‖ ≤ ū_P (A1) wait around the protected
    point O. An intruder flies at constant speed v_T > guardian reach on a straight line through O,
    from an unknown azimuth ψ at an unknown time (§5.1.2), and keeps going until it leaves the
    area (``intruder_distance`` from O) or is captured. A guardian perceives every agent within
    ρ_s (A2) but recognises the intruder only within ρ_p, keeping the lock while it stays within
    ρ_s (A3). Arrival at O is uniform in [warmup, warmup + arrival_spread] (default 10–15 s):
    random swarming settles within a few seconds of its 1/b_c time scale, so the swarm is in its
    steady motion when the intruder comes.

Agents
    ``guardian_0 … guardian_{N_P−1}``, acting simultaneously; the intruders follow a scripted
    strategy (``intruders``). With ``intruders="agents"`` the intruders ``intruder_0 …`` are
    agents too (see :mod:`mozzie_envs.guardians_vs_intruders_v1`). Agents that leave the game
    — a guardian that captures (it leaves the swarm with its intruder, §5.3.4), an intruder
    captured or gone — are removed from ``agents`` on the step they leave, with
    ``terminated=True``; the episode ends when every intruder is out of the game. From that
    step on they are not perceived: in the observations of the step of a capture, neither the
    capturer nor its intruder fills a slot of the other guardians (and the capturer's own last
    observation has no slot filled). ``step()`` takes one action per agent in ``agents``;
    actions given for agents that have already left are ignored, as in PettingZoo's reference
    environments, while a name never in ``possible_agents`` raises ValueError naming it.

Observation space — ``Box(-inf, inf, (4 + 7K + 2D,), float32)``
    =============  ==========================================================  ======
    index          meaning                                                     units
    =============  ==========================================================  ======
    0              own x relative to O                                         m
    1              own y relative to O                                         m
    2              own v_x                                                     m/s
    3              own v_y                                                     m/s
    4 + 7k + 0     slot k (k-th nearest perceived agent): relative x           m
    4 + 7k + 1     slot k: relative y                                          m
    4 + 7k + 2     slot k: relative v_x                                        m/s
    4 + 7k + 3     slot k: relative v_y                                        m/s
    4 + 7k + 4     slot k: alert bit received from it                          0/1
    4 + 7k + 5     slot k: 0 guardian, ½ intruder perceived, 1 recognised      0/½/1
    4 + 7k + 6     slot k: mask (1 = slot filled)                              0/1
    4 + 7K + 2m    ``observe_in_flight``: command m + 1 steps from being       ū_P
    + 0–1          applied, a/ū_P (D = latency/dt of them, oldest first;
                   D = 0 otherwise): the state of the delayed actuation
    =============  ==========================================================  ======

    ``full_observation=True`` (an ablation) perceives every agent at any range and always
    recognises the intruder. :mod:`mozzie_envs.guardians.layout` unpacks these arrays.

Action space — ``Box(-1, 1, (2,), float32)``, or ``(3,)`` with ``alert=True``
    [a_x, a_y] clipped to [−1, 1], times ū_P, saturated to ‖a‖ ≤ ū_P keeping direction (5.19),
    delayed by latency/dt steps, a whole number (zero before the first command), plus
    ``accel_bias``.
    The third entry's sign is the alert bit (> 0: alerted). A bit reaches the guardians within
    ``alert_range`` (default ρ_s), through the cones (5.29)–(5.30) when φ1, φ2 are set, after
    ``alert_delay`` steps, each link dropped with probability ``alert_drop``.
    With ``control="strategy"`` the action is the swarming force of the switching (5.9): a
    guardian whose observation shows a recognised intruder (flag 1) runs the pursuit law (5.5)
    on the nearest one at every step instead, as the scripted strategies do (gains
    ``pursuit_c``, ``pursuit_b``); its alert bit stays the action's.

Rewards (per team, zero-sum)
    ``reward="capture"`` (default here): the guardians share ``capture_reward`` per capture and
    ``encounter_reward`` per intruder's first close encounter (< ρ_p), less the optional
    shaping ``station_cost`` · mean_i (‖r_i‖/ρ_s)² per second, plus ``certificate_shaping`` ·
    ΔΦ with Φ = Σ_j −min(V_j/(½ρ_s²), 10) over the intruders' smallest capture certificates
    (0 once captured; both not in the text and 0 by default: learning aids that keep a swarm
    near O and pay for closing in on a capture before it has seen one), plus
    ``formation_shaping`` · ΔΦ_f, Φ_f = −mean_i (‖r_i‖/ρ_s)². The shaping terms are paid as
    γΦ(s′) − Φ(s), γ = ``shaping_gamma`` (1 by default); ``shaping_potential="absorbing"``
    makes both potentials vanish at the end of an episode (Ng et al.'s potential-based shaping,
    which leaves a learner with discount γ the same optimal policy). ``reward="payoff"``: the
    game of §6.2.3 — an intruder reaching O (its path within ``intrusion_radius``) earns its
    team V_int(t) = exp(−(t − t0)/τ) (6.2), t0 = ``warmup``, τ = ``payoff_tau``; each capture
    costs the intruders η (Fig. 6.1); paid as the events happen, so an episode's intruder
    return is J_I = Σ J_i (6.1) and the guardians' J_G = −J_I. Intruded intruders fly on and
    may still be captured (capture after intrusion, V_int − η).

Episode end
    Terminated when every intruder is captured or has left; truncated at ``max_time``, or
    after ``max_cycles`` steps: PettingZoo's horizon keyword, accepted beside the fields below
    and meaning ``max_time = max_cycles·dt``; giving both with ceil(max_time/dt) ≠ max_cycles
    raises ValueError naming both.
    Capture ``"energy"``: V_i = ½‖r_T/i‖² + ‖v_T/i‖²/(2c) < ½ρ_s² for a guardian with the
    intruder locked (the certificate of Prop. 5.2, §5.3.3; c = ``capture_gain``, default ū_P/ρ_s),
    exact only for an intruder that does not accelerate; ``"robust"``: V_i < ½(ρ_s − ū_T/c)²,
    its form for intruders with ‖a_T‖ ≤ ū_T < cρ_s (derivation in
    ``analysis.certificate_captures``); ``"hold"``: a locked guardian keeps it within ρ_s for
    ``hold_time`` (Definition 5.1), booked when confirmed and dated at the start of the hold
    (before or after the intrusion by that date). Default (``capture=None``): "energy" for the
    straight intruders of Chapter 5, "hold" for intruders that can accelerate ("adaptive",
    "agents" with ū_T > 0; the default ū_T = ū_P = cρ_s leaves "robust" nothing to certify).

Infos
    Every info of an agent has the same keys at every step, from ``reset`` on, and holds only
    finite numbers and fixed-shape arrays, so that clients which stack infos into tensors
    (TorchRL, Tianshou, RLlib, BenchMARL) take them as they are. Each has ``time``; a
    guardian's also ``locked``, ``alert`` and ``retired``, an intruder's ``active``; and every
    agent's the episode's records so far, whose values on the last step are the episode's:
    per intruder, as arrays of length N_T (intruder j at index j), captured, capture_time,
    capturer (guardian index, −1: none), gone, encounter, encounter_time, encounter_speed
    (‖v_T/i‖ at the first close encounter), encounters (guardians that met it within ρ_p),
    aligned (some guardian met it with ‖v_T/i‖ ≤ v0 of (5.6)), intruded, intrusion_time,
    captured_before, captured_after and the payoff decomposition payoff_intrusion +
    payoff_capture = payoff (J_i); and v0, J_I and J_G = −J_I (6.1). Times and speeds of what
    has not happened are −1. ``env.unwrapped.episode_metrics()`` returns the same records as
    one dict.

Arguments (all fields of :class:`mozzie_envs.guardians.GuardiansConfig`)
    ====================  ===========  ==========================================================
    name                  default      meaning (source)
    ====================  ===========  ==========================================================
    n_guardians           10           N_P (Table 5.1)
    accel_limit           2.7          ū_P, m/s² (Table 5.1)
    rho_s                 1.0          perceptual range ρ_s, m (Table 5.1)
    rho_p                 0.5          close-encounter range ρ_p, m (Table 5.1)
    intruder_speed        3.0          v_T, m/s (Table 5.1)
    n_intruders           1            N_T (Table 5.1)
    dt                    0.02         control step, s
    latency               0.0          actuation latency τ, s, whole steps (§5.4.1: 0.17)
    observe_in_flight     False        observations end with the commands in flight
    max_time              None         horizon, s (None: long enough for every pass)
    warmup                10.0         earliest arrival at O, s
    arrival_spread        5.0          spread of the arrival time, s
    intruder_distance     8.0          appearance distance and area radius, m
    intruder_azimuth      None         ψ, rad (None: uniform)
    intruder_offset       0.0          distance of the path from O, m
    capture               None         "energy" (§5.3.3), "robust" or "hold" (Definition 5.1);
                                       None: by the intruders (see Episode end)
    capture_gain          None         c of the certificate (None: ū_P/ρ_s, (5.3))
    hold_time             3.0          "hold": time to stay within ρ_s, s
    k_neighbors           10           K neighbour slots
    full_observation      False        ablation: perceive all, always recognise
    alert                 False        one-bit alert channel (§5.3.5)
    phi1                  None         sender cone φ1, degrees (5.29)
    phi2                  None         receiver cone φ2, degrees (5.30)
    alert_range           None         channel range, m (None: ρ_s)
    alert_delay           0            channel delay, steps
    alert_drop            0.0          probability a link drops a bit
    control               "full"       "full": the action steers always; "strategy": (5.9),
                                       pursuit (5.5) once an intruder is recognised
    pursuit_c             None         c of that pursuit (None: the certificate's c, ū_P/ρ_s)
    pursuit_b             None         b of that pursuit (None: 4√c, damping ratio 2)
    guardian_init         None         explicit positions/velocities (None: initial_layout)
    initial_layout        "disc"       at rest, uniform in a disc drawn per episode (the formed
                                       swarm's size: steady state at arrival), or "ring"
    initial_radius        None         layout radius, m (None: 0.42ρ_s√N_P disc, ρ_p ring)
    accel_bias            None         acceleration disturbance (§5.4.2)
    intruders             "random"     "random", "schedule", "grouped", "adaptive", "agents"
    intruder_schedule     None         explicit arrival times (s) and azimuths (rad)
    intruder_accel_limit  1.0          ū_T, intruder acceleration bound, m/s²
    intruder_sense_range  None         intruder perceptual range, m (None: ρ_s)
    intruder_k_neighbors  10           neighbour slots of an intruder
    intrusion_radius      0.1          reaching O means passing this close, m
    reward                "capture"    "capture" or "payoff" (§6.2.3)
    intruder_credit       "team"       "team": each intruder paid the team's reward; "own": its
                                       own events only (its J_i, (6.1))
    eta                   0.5          η, capture cost to the intruders (Fig. 6.1)
    payoff_tau            inf          τ of V_int (6.2), s
    capture_reward        1.0          reward per capture
    encounter_reward      0.0          reward per first close encounter
    station_cost          0.0          shaping: cost/s of mean (‖r_i‖/ρ_s)² ("capture" reward)
    certificate_shaping   0.0          shaping: potential-based, Φ from Prop. 5.2's V ("capture")
    formation_shaping     0.0          shaping: potential-based, Φ_f = −mean (‖r_i‖/ρ_s)²
    shaping_gamma         1.0          γ of the shaping terms γΦ(s′) − Φ(s)
    shaping_potential     "escape"     "escape" (version 1's potentials) or "absorbing" (0 at
                                       the end of an episode)
    ====================  ===========  ==========================================================

    ``GuardiansConfig.from_nondimensional(gamma, alpha, n_guardians)`` builds a config from Γ and α
    of (5.2), Γ set through the intruder speed v_T with the guardians of Table 5.1 kept (§5.3.3);
    the config reports ``gamma``, ``alpha``, ``gamma_prime`` (5.28) and ``v0`` (5.6).

Bad input
    Every parameter is checked when the environment is built, with a ``ValueError`` naming it,
    its value and the rule. Types too: a bool field takes only ``True``/``False`` (numpy bools
    included), a number field refuses a bool or a string. Every number is at most 10⁶ in
    magnitude in its SI unit (far beyond any vehicle; states, rewards and float32
    observations then stay finite); ``dt`` and ``latency`` must not exceed the horizon, and
    ``latency`` must be a whole number of steps (0.17 s needs dt = 0.01, not 0.02); a batch
    whose arrays would not fit in this machine's memory is refused, naming the sizes
    that set it. ``reset(seed=...)`` takes None or an integer >= 0 (numpy
    integers included; a vector env also a list of them). A PettingZoo ``step`` takes a dict
    of actions (``TypeError`` otherwise); a non-real (complex, text), NaN/inf or wrongly shaped
    action is a ``ValueError`` naming the agent; values outside [−1, 1] are clipped.

Version History
    v0: initial release.
    v1: a perceived but unrecognised intruder is no swarm mate (its flag is ½ in the
    observation); Γ of ``from_nondimensional`` is set through v_T with Table 5.1's guardians
    fixed; guardians start at rest uniform in a disc (``initial_layout="disc"``), the
    steady-state swarm; b_a = 10 s⁻¹, c = ū_P/ρ_s, b = 4√c; latency in whole steps;
    accelerating intruders are captured by "hold". ``guardians_v0`` now raises DeprecatedEnv.
"""

from __future__ import annotations

from typing import Any

from mozzie_envs.faces import aec_factories
from mozzie_envs.guardians.parallel import GuardiansParallelEnv


def parallel_env(**kwargs: Any) -> GuardiansParallelEnv:
    """The native parallel environment; keywords are :class:`GuardiansConfig` fields."""
    return GuardiansParallelEnv(**kwargs)


raw_env, env = aec_factories(parallel_env)

__all__ = ["env", "parallel_env", "raw_env", "GuardiansParallelEnv"]
