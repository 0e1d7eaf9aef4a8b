"""The disturbance observer (5.25)–(5.27) as a wrapper around any guardian policy."""

from __future__ import annotations

import numpy as np

from mozzie_baselines.guardians.base import GuardianPolicy
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.core.validation import require_positive


class DisturbanceObserver(GuardianPolicy):
    """Adaptive disturbance observer (§5.4.2, (5.25)–(5.27)) around any guardian policy.

    With the wrapped command u: u′ = u − d̂ (5.25), d̂ = z + k_O v (5.26), z integrated with dt
    (forward Euler). Reading of (5.27): with a = sat(u′) + d, ż = −k_O(sat(u′) + d̂) gives
    d/dt d̂ = k_O (d − d̂); as printed (u_des in place of the command sent) it would not converge.
    With ``compensate_latency`` (default) the command in (5.27) is the one applied now, i.e. sent
    ``config.delay`` steps ago (zeros before), so the estimate stays exact under latency; in
    discrete time d̂ then converges as (1 − k_O dt)^k. Default k_O = 5 s⁻¹ (time constant 0.2 s,
    k_O dt = 0.1 at dt = 0.02 s). The alert bit passes through; bind/reset are delegated.
    """

    def __init__(self, policy: GuardianPolicy, k_o: float = 5.0, compensate_latency: bool = True):
        super().__init__()
        if not isinstance(policy, GuardianPolicy):
            raise TypeError(f"policy={policy!r} must be a GuardianPolicy")
        self.policy = policy
        self.k_o = require_positive("k_o", k_o)
        self.compensate_latency = bool(compensate_latency)

    def bind(self, config):
        self.policy.bind(config)
        super().bind(config)
        self.delay = config.delay if self.compensate_latency else 0
        return self

    def reset(self, seed=None):
        self.policy.reset(seed)
        super().reset(seed)
        return self

    def reset_rows(self, mask):
        """New episodes for some rows, in the wrapped policy too (see GuardianPolicy)."""
        self.policy.reset_rows(mask)
        return super().reset_rows(mask)

    @property
    def disturbance_estimate(self) -> np.ndarray | None:
        """d̂ of the last call (..., 2), None before the first call after reset."""
        return None if self._memory is None else self._memory["d_hat"]

    def _new_memory(self, view):
        vel = np.array(view.own_vel, dtype=float)
        return {"z": -self.k_o * vel, "fresh": True, "applied": np.zeros_like(vel),
                "d_hat": np.zeros_like(vel),
                "buffer": LatencyBuffer(self.delay, vel.shape)}

    def command(self, obs):
        acc, alerted = self.policy.command(obs)
        view = self._view(obs)
        m = self._memory
        if m["fresh"]:
            m["fresh"] = False
        else:  # (5.27), read with the applied command
            m["z"] = m["z"] - self.dt * self.k_o * (m["applied"] + m["d_hat"])
        d_hat = m["z"] + self.k_o * view.own_vel  # (5.26)
        sent = saturate_norm(acc - d_hat, self.accel_limit)  # (5.25), then (5.19)
        m["applied"] = m["buffer"].push(sent)
        m["d_hat"] = d_hat
        return sent, alerted

    def __repr__(self) -> str:
        return f"DisturbanceObserver({self.policy!r}, k_o={self.k_o})"
