"""The intruders of §5.1.2 and §6.2.3: paths, schedules and scripted flight policies.

Part of the task, so they live with the environment. An intruder appears at
``intruder_distance`` from O on the side ψ it comes from, flying at v_T toward O so that,
flying straight, it passes O's closest point at its arrival time. It is a point mass with
‖a‖ ≤ ū_T and speed ≤ v_T; a scripted strategy is a schedule (when and from where) plus a flight
policy (observation → action, the same interface a learning intruder has).
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.validation import require_nonnegative
from mozzie_envs.core.vectors import norm, perp, unit
from mozzie_envs.guardians.layout import unpack_intruder


def intruder_paths(azimuth: np.ndarray, offset: float, distance: float, speed: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Start points (…, 2) at ``distance`` from O on the side ψ, and velocities (…, 2) toward O.

    The path is shifted sideways by ``offset`` (its distance from O), so it passes O at its
    closest point; the start lies ``distance`` from O along the path.
    """
    heading = np.stack([np.cos(azimuth), np.sin(azimuth)], axis=-1)  # from O toward the start
    side = np.stack([-heading[..., 1], heading[..., 0]], axis=-1)
    along = np.sqrt(max(distance**2 - offset**2, 0.0))
    start = along * heading + offset * side
    return start, -speed * heading


def appear_times(arrival: np.ndarray, offset: float, distance: float, speed: float) -> np.ndarray:
    """When an intruder must appear at its start point to pass O's closest point at ``arrival``."""
    return arrival - np.sqrt(max(distance**2 - offset**2, 0.0)) / speed


def draw_schedule(config, uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arrival times and azimuths (n, N_T) from uniforms (n, 2·N_T) for each strategy.

    "random", "adaptive", "agents": independent arrivals uniform in [warmup, warmup + spread];
    "grouped": one common arrival time, so every intruder reaches O together (§6.2.3);
    an explicit ``intruder_schedule`` (strategy "schedule", or any other) is followed exactly.
    Azimuths are uniform on [0, 2π) unless ``intruder_azimuth`` fixes them.
    """
    NT = config.n_intruders
    n = uniforms.shape[0]
    if config.intruder_schedule is not None:
        times = np.broadcast_to(np.asarray(config.intruder_schedule.arrival_times), (n, NT))
        psi = np.broadcast_to(np.asarray(config.intruder_schedule.azimuths), (n, NT))
        return times.copy(), psi.copy()
    spread = uniforms[:, NT:2 * NT]
    if config.intruders == "grouped":
        spread = np.repeat(spread[:, :1], NT, axis=1)
    times = config.warmup + config.arrival_spread * spread
    psi = (2 * np.pi * uniforms[:, :NT] if config.intruder_azimuth is None
           else np.full((n, NT), float(config.intruder_azimuth)))
    return times, psi


class IntruderPolicy:
    """Interface of intruder flight policies: ``bind(config)``, ``reset(seed)``, ``obs → action``.

    Observations are (..., 6 + 7K_T) (see :mod:`layout`); actions (..., 2) in [−1, 1]².
    """

    def bind(self, config) -> IntruderPolicy:
        """Take the parameters the policy needs (v_T, ū_T, ranges)."""
        self.speed = config.intruder_speed
        self.accel_limit = config.intruder_accel_limit
        self.dt = config.dt
        self.rho_p = config.rho_p
        return self

    def reset(self, seed: int | None = None) -> IntruderPolicy:
        """Forget any memory (these policies have none)."""
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class Straight(IntruderPolicy):
    """The intruder of §5.1.2: no acceleration, a straight line through O at v_T."""

    #: It ignores what it sees, so the environment need not build its observations.
    blind = True

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(obs)[:-1] + (2,))


class BreakAway(IntruderPolicy):
    """An adaptive intruder that exploits how velocity-matching swarms capture (§5.2.2, §6.2.3).

    Speed is what protects an intruder: a guardian captures once ‖v_T/i‖ is small (the
    certificate of Prop. 5.2, (5.6)), so the intruder never slows or swerves on its way in — it
    flies straight at v_T. Circling and velocity-aligning swarms make most of their captures
    *after* the intrusion (Fig. 6.1's V_int − η), when a guardian moving with the intruder has
    matched its velocity. So once it has intruded, it turns away from the nearest guardian it
    sees at full ū_T, keeping its speed (a constant-speed turn), which undoes the match. Against
    VelocityAlignment (Γ = 0.9, N_T = 3, capture "hold") this cuts captures after intrusion from
    0.18 to 0.10 per intruder (``tests/test_payoff_game.py``; ``mozzie-payoff-matrix``). With no
    neighbour slots (``intruder_k_neighbors=0``) it sees no guardian, so it flies straight.

    ``cruise``: whenever it is not breaking away it holds its course on O: it turns its velocity
    back onto the line to O (:meth:`_turn` with gain :data:`HOMING_GAIN`) and, below v_T,
    pushes forward by up to ū_T to be back at v_T after one step. Flying straight at O at v_T
    this is nothing (the same flight as without, to the float32 rounding of what it observes),
    but a correction added to its commands (a learner's, :mod:`mozzie_train.residual`) then
    neither brakes it for good (it has no other way back to speed) nor makes it miss the
    intrusion disc: from 8 m a steady sideways push of 1.5 % of ū_T already carries a
    straight-flying intruder 0.15 m off O, past the 0.1 m disc.
    """

    #: How hard a cruising intruder turns back onto O: ū_T at a heading error of 1/20 rad.
    HOMING_GAIN = 20.0

    def __init__(self, gain: float = 4.0, cruise: bool = False):
        self.gain = require_nonnegative("gain", gain)
        self.cruise = bool(cruise)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        view = unpack_intruder(np.asarray(obs, dtype=float))  # float32 observations, float64 maths
        if view.mask.shape[-1] == 0:  # K_T = 0: nothing seen, nothing to break away from
            return np.zeros(view.own_vel.shape)
        guardians = view.guardian * view.mask > 0
        distance = np.where(guardians, norm(view.rel_pos), np.inf)
        nearest = np.argmin(distance, axis=-1)[..., None, None]
        chaser = np.take_along_axis(view.rel_pos, nearest, axis=-2)[..., 0, :]
        escape = self._turn(view.own_vel, unit(-chaser))
        breaking = (view.intruded > 0) & guardians.any(axis=-1)
        course = self._cruise(view) if self.cruise else 0.0
        accel = np.where(breaking[..., None], escape, course)
        return accel / max(self.accel_limit, 1e-12)

    def _cruise(self, view) -> np.ndarray:
        """The course-holding command: the turn onto O, then what brings the speed back to v_T
        in one step, within ‖a‖ ≤ ū_T."""
        turn = self._turn(view.own_vel, unit(view.to_origin), self.HOMING_GAIN)
        deficit = np.maximum(self.speed - norm(view.own_vel), 0.0)
        push = np.minimum(deficit / (self.accel_limit * self.dt), 1.0)
        return saturate_norm(turn + self.accel_limit * unit(view.own_vel) * push[..., None],
                             self.accel_limit)

    def _turn(self, vel: np.ndarray, direction: np.ndarray, gain: float | None = None
              ) -> np.ndarray:
        """Rotate the velocity toward ``direction`` without braking: the normal part of the
        acceleration turns it (the speed limit then holds it at v_T); past 90° it turns hard."""
        heading = np.where((norm(vel) > 1e-9)[..., None], unit(vel), direction)
        cos = np.einsum("...d,...d->...", heading, direction)
        normal = direction - cos[..., None] * heading
        normal = np.where((cos < 0)[..., None] & (norm(normal) < 1e-9)[..., None],
                          perp(heading), normal)
        gain = self.gain if gain is None else gain
        strength = np.where(cos < 0, 1.0, np.minimum(1.0, gain * norm(normal)))
        return self.accel_limit * unit(normal) * strength[..., None]


#: Flight policy of each scripted strategy.
FLIGHT_POLICIES = {"random": Straight, "schedule": Straight, "grouped": Straight,
                   "adaptive": BreakAway}
