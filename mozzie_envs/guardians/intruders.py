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


class GapSeeking(IntruderPolicy):
    """An adaptive intruder that exploits the guardians' short recognition range ρ_p (A3).

    A guardian recognises an intruder only within ρ_p, although the intruder sees the swarm
    from afar (``intruder_sense_range``). So it steers for O but swerves around every perceived
    guardian that lies ahead within ``clearance`` (default 1.5ρ_p) of its line to O — sideways,
    away from the guardian's side of the line, harder the closer the guardian is to the line —
    at v_T with all of ū_T. Within ``commit_range`` of O it holds its line, where a swerve would
    only cost the intrusion. It beats sparse or slow swarms; a dense swarm around O it must
    still cross.
    """

    def __init__(self, clearance: float | None = None, commit_range: float = 0.3,
                 swerve: float = 3.0, gain: float = 4.0):
        self.clearance = clearance
        self.commit_range = commit_range
        self.swerve = swerve
        self.gain = gain

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        view = unpack_intruder(obs)
        clearance = 1.5 * self.rho_p if self.clearance is None else self.clearance
        line = unit(view.to_origin)[..., None, :]  # (..., 1, 2) toward O
        along = np.einsum("...kd,...kd->...k", view.rel_pos, line)
        lateral = view.rel_pos - along[..., None] * line
        gap = norm(lateral)
        side = np.where((gap > 1e-9)[..., None], lateral / np.maximum(gap, 1e-9)[..., None],
                        perp(line))  # a guardian dead ahead: swerve to the left
        near_o = norm(view.to_origin) <= self.commit_range
        threat = ((view.guardian * view.mask > 0) & (along > 0) & (gap < clearance)
                  & (along < norm(view.to_origin)[..., None] + clearance) & ~near_o[..., None])
        weight = np.where(threat, self.swerve * (1.0 - gap / clearance), 0.0)
        direction = unit(line[..., 0, :] - (weight[..., None] * side).sum(axis=-2))
        accel = saturate_norm(self.gain * (self.speed * direction - view.own_vel),
                              self.accel_limit)
        return accel / max(self.accel_limit, 1e-12)


#: Flight policy of each scripted strategy.
FLIGHT_POLICIES = {"random": Straight, "schedule": Straight, "grouped": Straight,
                   "adaptive": GapSeeking}
