"""Scripted guardian strategies for the ``guardians`` environment (Chapter 5).

Every policy maps guardian observations (..., 4 + 7K) -- see :mod:`mozzie_envs.guardians.layout`
-- to normalised actions (..., 2) or, with the config's alert channel on, (..., 3): the
acceleration a / ū_P with ‖a‖ ≤ ū_P (so each component is in [−1, 1] and the environment's
clipping and saturation (5.19) leave it unchanged), then ±1 for the alert bit (§5.3.5).
Any leading shape works (typically (B, N_P)); nothing loops over rows, agents or neighbour slots.

Usage::

    policy = RandomSwarming(k_r=0.3).bind(config)   # environment parameters (ū_P, ρ_s, dt, ...)
    policy.reset(seed=0)                            # memory cleared, RNG re-seeded
    actions = policy(obs)                           # (B, N_P, D) -> (B, N_P, A)

Switching (5.9): a guardian whose observation has an intruder flag set in any slot (the
intruder came within ρ_p (A3) and is still within ρ_s) applies the pursuit law (5.5) with β* of
(A.3) to the nearest flagged slot; otherwise its swarming force. Pursuit gains: ``c`` defaults to
the config's ``certificate_gain`` (ū_P/ρ_s unless ``capture_gain`` is set), so that the capture
certificate of Prop. 5.2 that the environment scores is the Lyapunov function of the law; ``b``
defaults to 4√c, an over-damped spring (§5.2.2) with damping ratio b / (2√c) = 2 (b² = 16c > 4c),
≈ 6.6 s⁻¹ at the nominal c = 2.7 s⁻². Every swarming force is saturated keeping its direction
(5.19). By default a guardian raises its alert bit while it pursues (the "alerted" state of
§5.3.5 is the union of the pursuit and velocity-alignment phases); only
:class:`VelocityAlignment` listens to the bits.

Sign conventions: slot k holds r_j − r_i and v_j − v_i (``rel_pos``, ``rel_vel``), i.e.
r_{j/i}, v_{j/i} of the text, and r_{T/P}, v_{T/P} for the intruder; r_{i/j} = −rel_pos.
"""

from mozzie_baselines.guardians.base import PURSUIT_DAMPING_RATIO, GuardianPolicy
from mozzie_baselines.guardians.observer import DisturbanceObserver
from mozzie_baselines.guardians.orbits import Circling, Orbiting, Static
from mozzie_baselines.guardians.planner import Planner
from mozzie_baselines.guardians.swarming import (
    SPEED_MAXIMISING_W,
    Elongated,
    RandomSwarming,
    VelocityAlignment,
    speed_maximising_w,
)

#: The scripted strategies by name (each constructible with its defaults).
GUARDIAN_POLICIES: dict[str, type[GuardianPolicy]] = {
    "Static": Static,
    "Orbiting": Orbiting,
    "Circling": Circling,
    "RandomSwarming": RandomSwarming,
    "Elongated": Elongated,
    "VelocityAlignment": VelocityAlignment,
    # Not bio-inspired: the model-based reference (formation + planned intercept).
    "Planner": Planner,
}

__all__ = [
    "PURSUIT_DAMPING_RATIO", "GuardianPolicy", "DisturbanceObserver", "Circling", "Orbiting",
    "Static", "SPEED_MAXIMISING_W", "Elongated", "RandomSwarming", "VelocityAlignment",
    "speed_maximising_w", "GUARDIAN_POLICIES", "Planner",
]
