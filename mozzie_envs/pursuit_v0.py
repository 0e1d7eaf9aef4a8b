"""Pursuit, version 0: one pursuer against one target in the plane (Chapter 4).

Description
    Two unit-mass point particles (A1). The pursuer P chases the target T, measuring the
    line-of-sight (LOS) state x = [r, ṙ, rθ̇] (4.1)–(4.2) through a noise model (A2). The target's
    acceleration is unknown to the pursuer and bounded by ū_T (A3). A collision is r < r0 (A4).

Agents
    ``parallel_env()``: ``["pursuer", "target"]`` (default ``target="agent"``); with a scripted
    ``target`` only ``["pursuer"]``. Gymnasium ``mozzie/Pursuit-v0``: the pursuer, against the
    scripted target (default ``"sinusoid"``, the Fig. 4.6 maneuver). Both agents leave
    together when the episode ends. ``step()`` takes one action per agent in ``agents``;
    actions for agents that have left are ignored (PettingZoo's convention) and a name never in
    ``possible_agents`` raises ValueError naming it. The Gymnasium env refuses ``step()`` after
    termination or truncation until ``reset()``.

Observation space — ``Box(-inf, inf, (5,), float32)``
    =====  ============================================  =====
    index  meaning                                       units
    =====  ============================================  =====
    0      x1 = r, range (pursuer: measured)             m
    1      x2 = ṙ, range rate (pursuer: measured)        m/s
    2      x3 = rθ̇, LOS normal rate (pursuer: measured)  m/s
    3      own velocity along ê_r (toward the other)     m/s
    4      own velocity along ê_θ = ẑ × ê_r              m/s
    =====  ============================================  =====

    The pursuer's indices 0–2 carry the noise model (``noise``: Table 4.1 for "hovercraft");
    its own velocity is exact (an IMU). The target observes the same x without noise, in its own
    LOS frame (ê'_r = −ê_r, which leaves x unchanged), and its own velocity in that frame.

Action space — ``Box(-1, 1, (2,), float32)``
    Commanded acceleration [μ, σ] in the agent's LOS frame (radial toward the other agent,
    normal), normalised: values are clipped to [−1, 1] and scaled by ``command_limit`` (pursuer)
    or ``target_accel_limit`` (target, whose norm is then limited to ū_T). The pursuer's command
    is delayed by d = latency/dt steps, a whole number (zero acceleration before the first), and
    saturated by ``accel_limit`` keeping its direction (§4.3.3) or per component (``saturation``).

Rewards (per step, target = −pursuer)
    pursuer: −energy_weight·‖u_P‖²·dt − range_weight·r²·dt (+ capture_reward at the first
    close encounter in "intercept" mode), with u_P the commanded acceleration.

Episode end
    "intercept": terminated at the first close encounter r < r0 (checked after each step).
    "tracking": runs through near misses (Fig. 4.7). Both truncate at ``max_time``, or after
    ``max_cycles`` steps: PettingZoo's horizon keyword, accepted beside the fields below (also
    by ``gymnasium.make``) and meaning ``max_time = max_cycles·dt``; giving both with
    ceil(max_time/dt) ≠ max_cycles raises ValueError naming both.

Infos
    Every info of an agent has the same keys at every step, from ``reset`` on, and holds only
    finite numbers and fixed-shape arrays, so that clients which stack infos into tensors
    (TorchRL, Tianshou, RLlib, BenchMARL) take them as they are: the true LOS ``state`` (and
    the pursuer's ``measured`` one), ``time``, and the episode's metrics so far, whose values
    on the last step are the episode's: ``captured`` (bool), ``T_cap`` (s; −1 until the
    capture), J = ∫r² dt, and μ_max, U_max, E_μ = ∫μ_P² dt, E_σ, E_tot = ∫‖u_P‖² dt of the
    commanded acceleration (as Table 4.2 reports them) and the same with ``_applied`` for the
    delayed, saturated one. ``env.unwrapped.episode_metrics()`` returns the same metrics as
    one dict. The Gymnasium vector env batches these keys with their ``_key`` masks.

Arguments (all fields of :class:`mozzie_envs.pursuit.PursuitConfig`)
    ====================  ===========  =================================================
    name                  default      meaning (source)
    ====================  ===========  =================================================
    dt                    0.01         control step, s
    max_time              10.0         horizon, s
    latency               0.0          actuation latency τ, s (§5.4.1)
    accel_limit           None         motor limit ū_P, m/s² (None: unlimited; §4.3: 1)
    saturation            "norm"       "norm" (§4.3.3) or "component" (§4.2.5)
    command_limit         10.0         command range per LOS component, m/s²
    capture_radius        0.1          r0, m (A4)
    target_accel_limit    0.5          ū_T, m/s² (A3, §4.2.4)
    noise                 "none"       "none", "hovercraft" (Table 4.1) or GaussianNoise
    mode                  "intercept"  "intercept" or "tracking" (Fig. 4.7)
    target                "sinusoid"   "sinusoid" (§4.2.4), "evasive" (4.32),
                                       "constant_velocity", "random", "agent"
    initial_state         None         None (random) or positions/velocities (Fig. 4.6:
                                       FIG_4_6_INITIAL_STATE)
    initial_range         (1.0, 3.0)   random start: target range, m
    initial_target_speed  1.0          random start: maximum target speed, m/s
    maneuver_period       1.0          "random" target: mean switch interval, s
    energy_weight         0.1          reward weight of ‖u_P‖² dt
    range_weight          0.1          reward weight of r² dt
    capture_reward        10.0         reward at capture ("intercept")
    ====================  ===========  =================================================

    Random starts put the pursuer at rest at O and the target at a uniform bearing.

Bad input
    Every parameter is checked when the environment is built, with a ``ValueError`` naming it,
    its value and the rule. Types too: a bool field takes only ``True``/``False`` (numpy bools
    included), a number field refuses a bool or a string. Every number is at most 10⁶ in
    magnitude in its SI unit (far beyond any vehicle; states, rewards and float32
    observations then stay finite, e.g. ``command_limit`` ≤ 10⁶ m/s²); ``dt`` and ``latency``
    must not exceed the horizon; an ``initial_state`` needs both ``positions`` and
    ``velocities``; a batch whose arrays would not fit in this machine's memory is refused,
    naming the sizes that set it. ``reset(seed=...)`` takes None or an integer >= 0 (numpy
    integers included; a vector env also a list of them). A PettingZoo ``step`` takes a dict
    of actions (``TypeError`` otherwise); a non-real (complex, text), NaN/inf or wrongly shaped
    action is a ``ValueError`` naming the agent; values outside [−1, 1] are clipped.

Version History
    v0: initial release.
"""

from __future__ import annotations

from typing import Any

from mozzie_envs.faces import aec_factories
from mozzie_envs.pursuit.parallel import PursuitParallelEnv


def parallel_env(**kwargs: Any) -> PursuitParallelEnv:
    """The native parallel environment; keywords are :class:`PursuitConfig` fields."""
    return PursuitParallelEnv(**kwargs)


raw_env, env = aec_factories(parallel_env)

__all__ = ["env", "parallel_env", "raw_env", "PursuitParallelEnv"]
