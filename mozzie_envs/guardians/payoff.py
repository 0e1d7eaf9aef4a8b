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


def closest_approach(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of the segments start → end (…, 2) from O, and where along them (0–1) it is."""
    step = end - start
    length2 = np.einsum("...i,...i->...", step, step)
    s = np.clip(-np.einsum("...i,...i->...", start, step) / np.maximum(length2, 1e-300), 0.0, 1.0)
    closest = start + s[..., None] * step
    return np.sqrt(np.einsum("...i,...i->...", closest, closest)), s


def team_rewards(config, new_capture: np.ndarray, new_encounter: np.ndarray,
                 new_intrusion: np.ndarray, value: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-step (guardian, intruder) team rewards (B,), zero-sum.

    ``"payoff"``: the intruders earn V_int(t) at each intrusion and lose η at each capture, as
    they happen, so an episode's intruder return is J_I = Σ J_i (6.1) and the guardians' is
    J_G = −J_I. ``"capture"``: the guardians earn ``capture_reward`` per capture and
    ``encounter_reward`` per first close encounter (the intruders the negative).
    """
    if config.reward == "payoff":
        intruder = (np.where(new_intrusion, value, 0.0).sum(axis=1)
                    - config.eta * new_capture.sum(axis=1))
        return -intruder, intruder
    guardian = (config.capture_reward * new_capture.sum(axis=1)
                + config.encounter_reward * new_encounter.sum(axis=1))
    return guardian, -guardian
