"""Mosquito-inspired strategies: random swarming (5.14)–(5.19), elongation (5.20)–(5.22) and
velocity alignment (5.23)–(5.24)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mozzie_baselines.guardians.base import GuardianPolicy
from mozzie_envs.core import kernels
from mozzie_envs.core.validation import (
    require,
    require_bounded,
    require_nonnegative,
    require_positive,
    require_range,
)
from mozzie_envs.guardians.layout import GuardianObservation

#: Speed-maximising noise intensity W (rad/√s, continuous time: θ += W √dt N(0, 1)) of the random
#: force (5.17)–(5.18) for each K_r, found as Fig. 5.7 does by ``mozzie-swarm-speed``
#: (Table 5.1/5.3 nominal swarm, 32 swarms × 40 s per point, dt = 0.02 s). The maxima sit near
#: √2 rad/√s for every K_r; Table 5.3's W = 0.13 per 0.01 s step is ≈ 1.3 rad/√s (docs/model.md).
#: Rerun with the float32 observations it finds the same within 0.02 rad/√s but at K_r = 0.1
#: (1.58, where the speed curve is flat about its maximum); the table is kept.
SPEED_MAXIMISING_W: dict[float, float] = {
    0.1: 1.45, 0.2: 1.41, 0.3: 1.38, 0.4: 1.38, 0.5: 1.42, 0.6: 1.41, 0.7: 1.40, 0.8: 1.39,
    0.9: 1.39,
}


def speed_maximising_w(k_r: float) -> float:
    """W of :data:`SPEED_MAXIMISING_W` interpolated linearly in K_r (held constant outside)."""
    keys = np.array(sorted(SPEED_MAXIMISING_W))
    values = np.array([SPEED_MAXIMISING_W[k] for k in keys])
    return float(np.interp(k_r, keys, values))



class RandomSwarming(GuardianPolicy):
    """Random swarming (§5.3.2): F = F_cent + F_spac + F_rand (5.14), saturated (5.19).

    * (5.15) F_cent = −k_c r − b_c v;
    * (5.16) F_spac = −k_s Σ_{j: ‖r_i/j‖ ≤ ρ_0} (1 − x_0/‖r_i/j‖) r_i/j − b_s Σ_j v_i/j, with the
      b_s term inside the sum (docs/model.md), r_i/j = −``rel_pos``, v_i/j = −``rel_vel``, over the
      perceived guardians only: a perceived intruder, recognised or not, is not a member of the
      swarm (docs/model.md; otherwise the spacing push moves a static lattice along the intruder's
      path before recognition and K_r = 0 captures below Γ = 1, against Prop. 5.1);
    * (5.17) F_rand = K_r ū_P [cos θ_i, sin θ_i], (5.18) θ_i Brownian: θ uniform at the first
      call after reset, then θ += W √dt N(0, 1) each call, W in rad/√s (docs/model.md's
      continuous-time reading of Table 5.3's W = 0.13 per 0.01 s step ≈ 1.3 rad/√s).

    Table 5.3 defaults: k_c = 1, b_c = 0.5, ρ_0 = ρ_s, k_s = 4, x_0 = ρ_s, b_s = 0, K_r = 0.5;
    ``w="speed-maximising"`` interpolates :data:`SPEED_MAXIMISING_W` in K_r, or give a number.
    K_r is in [0, 1]: the random force K_r ū_P is at most the acceleration bound ū_P (Figs.
    5.9 and 5.11 sweep that range); every gain is checked, naming it (ValueError).
    With x_0 = ρ_0 the spacing term is purely repulsive within ρ_s.
    """

    def __init__(self, *, k_r: float = 0.5, w: float | str = "speed-maximising",
                 k_c: float = 1.0, b_c: float = 0.5, rho_0: float | None = None,
                 k_s: float = 4.0, x_0: float | None = None, b_s: float = 0.0,
                 c: float | None = None, b: float | None = None):
        super().__init__(c=c, b=b)
        self.k_r = require_range("k_r", k_r, 0.0, 1.0)
        if isinstance(w, str):
            if w != "speed-maximising":
                raise ValueError(f"w={w!r} must be a number or 'speed-maximising'")
        else:
            w = require_nonnegative("w", w)
        self._w = w
        self.k_c = require_nonnegative("k_c", k_c)
        self.b_c = require_nonnegative("b_c", b_c)
        self._rho_0 = None if rho_0 is None else require_positive("rho_0", rho_0)
        self.k_s = require_nonnegative("k_s", k_s)
        self._x_0 = None if x_0 is None else require_nonnegative("x_0", x_0)
        self.b_s = require_nonnegative("b_s", b_s)

    @property
    def w(self) -> float:
        """Noise intensity W (rad/√s) of (5.18)."""
        return speed_maximising_w(self.k_r) if isinstance(self._w, str) else self._w

    def _on_bind(self, config):
        self.rho_0 = self.rho_s if self._rho_0 is None else self._rho_0
        self.x_0 = self.rho_s if self._x_0 is None else self._x_0

    def _new_memory(self, view):
        lead = view.own_pos.shape[:-1]
        return {"theta": self.rng.uniform(0.0, 2 * np.pi, size=lead), "fresh": True}

    def _advance_heading(self, memory) -> np.ndarray:
        if memory["fresh"]:
            memory["fresh"] = False
        else:
            step = self.w * math.sqrt(self.dt)
            memory["theta"] = memory["theta"] + step * self.rng.standard_normal(
                memory["theta"].shape)
        return memory["theta"]

    def central(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """(5.15): −k_c r − b_c v."""
        return -self.k_c * pos - self.b_c * vel

    def spacing(self, view: GuardianObservation) -> np.ndarray:
        """(5.16), b_s inside the sum; (1 − x_0/d) r_i/j written as (d − x_0) r̂_i/j
        (compiled: :func:`mozzie_envs.core.kernels.spacing_force`)."""
        return kernels.spacing_force(view.rel_pos, view.rel_vel, view.swarm_mates, self.rho_0,
                                     self.x_0, self.k_s, self.b_s)

    def _swarm(self, view, memory):
        theta = self._advance_heading(memory)
        rand = self.k_r * self.accel_limit * np.stack([np.cos(theta), np.sin(theta)], -1)
        return self.central(view.own_pos, view.own_vel) + self.spacing(view) + rand


class Elongated(RandomSwarming):
    """Random swarming elongated toward an expected intrusion direction (§5.3.4).

    The central force (5.15) becomes R(ψ̂)ᵀ Λ(σ) R(ψ̂) (−k_c r − b_c v) (5.22), with R of (5.20)
    and Λ(σ) = diag(1/σ, σ) of (5.21): the spring is softened by σ along ψ̂ and stiffened across,
    so the swarm stretches along ψ̂. ``psi_hat`` (rad) defaults to π/4 and ``sigma`` (> 1) to 2;
    Fig. 5.10 used ψ̂ = π/4 with K_r = 0.3. The other parameters are :class:`RandomSwarming`'s.
    """

    def __init__(self, *, psi_hat: float = math.pi / 4, sigma: float = 2.0, **kwargs: Any):
        super().__init__(**kwargs)
        self.psi_hat = require_bounded("psi_hat", psi_hat)
        self.sigma = require_bounded("sigma", sigma)
        require(self.sigma > 1.0, "sigma", sigma, "be > 1 (5.21)")
        cos, sin = math.cos(self.psi_hat), math.sin(self.psi_hat)
        rot = np.array([[cos, sin], [-sin, cos]])  # (5.20)
        self.shaping = rot.T @ np.diag([1.0 / self.sigma, self.sigma]) @ rot

    def central(self, pos, vel):
        return super().central(pos, vel) @ self.shaping.T  # (5.22)


class VelocityAlignment(RandomSwarming):
    """Velocity alignment with a one-bit alert (§5.3.5) on top of random swarming.

    A swarming guardian whose slots show an alerted neighbour (5.23) is in the velocity-alignment
    phase and adds F_align = b_a Σ_{alerted j} v_j/i (5.24), v_j/i = ``rel_vel``, before the
    saturation (5.19); it leaves that phase when no alerted neighbour is seen, or pursues when it
    has the intruder locked. Its alert bit is raised while pursuing or aligning (the set
    S^(alert)). Directional filtering (5.29)–(5.30) is done by the environment's channel
    (config ``phi1``/``phi2``, read as cones per docs/model.md), not here; so is the range.
    Defaults: b_a = 10 s⁻¹, which the text leaves open: §5.3.5 asks for a b_a that dominates the
    other terms (one neighbour 0.3 m/s off already asks for ū_P = 2.7 m/s²), b_a·dt·(K−1) < 2
    keeps the discrete consensus stable at dt = 0.02 s, and it gives Fig. 5.11's P_cap = 1 at
    K_r = 0 for Γ ∈ {0.7, 0.9} (b_a = 5: 0.22 at Γ = 0.7, 200 trials); K_r = 0, the crystallised
    formation that §5.3.5 finds best.

    As printed, aligning guardians relay the alert to each other, so a connected group stays
    alerted for ever once alerted. ``relay_timeout`` (s, default None: as printed) stops a
    guardian from raising its bit after it has been aligning for that long (it still aligns).
    """

    def __init__(self, *, b_a: float = 10.0, k_r: float = 0.0, relay_timeout: float | None = None,
                 **kwargs: Any):
        super().__init__(k_r=k_r, **kwargs)
        self.b_a = require_nonnegative("b_a", b_a)
        self.relay_timeout = (None if relay_timeout is None
                              else require_nonnegative("relay_timeout", relay_timeout))

    def _on_bind(self, config):
        if not config.alert:  # without the channel (5.23) never holds: it would be random swarming
            raise ValueError(f"{type(self).__name__} needs config alert=True (got "
                             f"alert={config.alert!r}): velocity alignment (5.23)–(5.24) is "
                             "triggered by the one-bit alert of §5.3.5")
        super()._on_bind(config)

    def _new_memory(self, view):
        memory = super()._new_memory(view)
        memory["aligning"] = np.zeros(view.own_pos.shape[:-1], bool)
        memory["align_time"] = np.zeros(view.own_pos.shape[:-1])
        return memory

    def _swarm(self, view, memory):
        alerted = (view.alert > 0.5) & view.swarm_mates
        aligning = alerted.any(axis=-1)  # (5.23); pursuit overrides it in command()
        elapsed = np.where(memory["aligning"], memory["align_time"] + self.dt, 0.0)
        memory["align_time"] = np.where(aligning, elapsed, 0.0)  # time since it began aligning
        memory["aligning"] = aligning
        align = self.b_a * kernels.masked_sum(view.rel_vel, alerted)
        return super()._swarm(view, memory) + align  # (5.24)

    def _alerted(self, view, locked, memory):
        relaying = memory["aligning"]
        if self.relay_timeout is not None:
            relaying = relaying & (memory["align_time"] <= self.relay_timeout + 1e-9)
        return locked | relaying
