"""Scripted target behaviours of Chapter 4, batched: each returns inertial accelerations (B, 2).

They are part of the task (the disturbance u_T of (4.9)), so they live with the environment.
Each sees the true state; the pursuer never sees what the target does.
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.los import los_to_inertial


def sinusoid(t: np.ndarray, amplitude: float) -> np.ndarray:
    """Open-loop maneuver of Fig. 4.6: u_T(t) = A [sin(0.4πt + 0.3π), sin(πt + 0.4π)].

    Read as inertial x, y components (docs/model.md); A = ū_T gives the printed 0.5 m/s².
    """
    return amplitude * np.stack(
        [np.sin(0.4 * np.pi * t + 0.3 * np.pi), np.sin(np.pi * t + 0.4 * np.pi)], axis=-1
    )


def evasive(x: np.ndarray, e_r: np.ndarray, bound: float) -> np.ndarray:
    """Naive evasion (4.32): u_T = [ū_T, ū_T sign(x3)] in the pursuer's LOS frame.

    As printed, each LOS component is bounded by ū_T (the per-direction bound of §4.2.5), so the
    norm reaches √2·ū_T.
    """
    los = np.stack([np.full_like(x[..., 2], bound), bound * np.sign(x[..., 2])], axis=-1)
    return los_to_inertial(los, e_r)


def constant_velocity(num_envs: int) -> np.ndarray:
    """No acceleration: the target keeps its initial velocity."""
    return np.zeros((num_envs, 2))


class RandomManeuver:
    """A bounded random maneuver: piecewise-constant acceleration of norm ≤ ū_T.

    Each step, with probability dt/period, the target draws a new acceleration with a uniform
    heading and a magnitude uniform in [0, ū_T]; the switch times are thus memoryless with mean
    ``period``. Draws come from three uniforms per step of the target's own stream.
    """

    def __init__(self, num_envs: int, bound: float, period: float, dt: float):
        self.bound = bound
        self.switch_probability = min(1.0, dt / period)
        self.current = np.zeros((num_envs, 2))

    def reset(self, envs: np.ndarray, uniforms: np.ndarray) -> None:
        """Draw the first acceleration of environments ``envs`` from uniforms shaped (n, 3)."""
        self.current[envs] = self._draw(uniforms)

    def step(self, uniforms: np.ndarray) -> np.ndarray:
        """Advance one step given uniforms shaped (B, 3); returns accelerations (B, 2)."""
        switch = uniforms[:, 0] < self.switch_probability
        self.current = np.where(switch[:, None], self._draw(uniforms), self.current)
        return self.current

    def _draw(self, uniforms: np.ndarray) -> np.ndarray:
        heading = 2.0 * np.pi * uniforms[:, 1]
        magnitude = self.bound * uniforms[:, 2]
        return magnitude[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
