"""The intruder payoff game of §6.2.3: intrusion values, closest approach, team rewards."""

from __future__ import annotations

import math

import numpy as np


def intrusion_value(t: np.ndarray, t0: float, tau: float) -> np.ndarray:
    """V_int(t) = exp(−(t − t0)/τ) (6.2), with τ = ∞ giving 1. t0 is the start of the game.

    The guardians' warm-up is not part of the game: t0 is the earliest scheduled arrival
    (``warmup``), and an intrusion before it scores 1.
    """
    if math.isinf(tau):
        return np.ones_like(np.asarray(t, dtype=float))
    return np.exp(-np.maximum(np.asarray(t, dtype=float) - t0, 0.0) / tau)


def disc_entry(start: np.ndarray, end: np.ndarray, radius: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Whether the segments start → end (…, 2) enter the disc of ``radius`` around O, and the
    fraction (0–1) of the segment at which they first do (0 if they start inside)."""
    sx, sy = start[..., 0], start[..., 1]
    dx, dy = end[..., 0] - sx, end[..., 1] - sy
    a = dx * dx + dy * dy
    b = 2 * (sx * dx + sy * dy)
    c = sx * sx + sy * sy - radius**2
    disc = b * b - 4 * a * c
    root = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2 * np.maximum(a, 1e-300))
    inside = c <= 0
    hits = inside | ((disc >= 0) & (root >= 0) & (root <= 1) & (a > 0))
    return hits, np.where(inside, 0.0, np.clip(root, 0.0, 1.0))


def intruder_rewards(config, new_capture: np.ndarray, new_encounter: np.ndarray,
                     new_intrusion: np.ndarray, value: np.ndarray, voided: np.ndarray
                     ) -> np.ndarray:
    """Each intruder's own part (B, N_T) of this step's intruder team reward.

    ``"payoff"``: an intruder earns V_int(t) at its intrusion and loses η at its capture, as they
    happen, so its return is its J_i (6.1). ``voided`` (B, N_T) is the V_int of an intrusion
    taken back at this step: a "hold" capture confirmed now but dated before it (Fig. 6.1: a
    capture before intrusion). ``"capture"``: an intruder loses ``capture_reward`` at its
    capture and ``encounter_reward`` at its first close encounter (what the guardians earn).
    """
    if config.reward == "payoff":
        return np.where(new_intrusion, value, 0.0) - voided - config.eta * new_capture
    return -(config.capture_reward * new_capture + config.encounter_reward * new_encounter)


def team_rewards(own: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-step (guardian, intruder) team rewards (B,), zero-sum, from the intruders' own parts
    ``own`` (B, N_T) of :func:`intruder_rewards`: the intruders' is their sum, so that an
    episode's intruder return under ``"payoff"`` is J_I = Σ J_i (6.1) and the guardians' is
    J_G = −J_I."""
    intruder = own.sum(axis=1)
    return -intruder, intruder
