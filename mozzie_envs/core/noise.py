"""Measurement-noise models for the LOS state x = [r, ṙ, rθ̇] (assumption A2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GaussianNoise:
    """Independent Gaussian error e_i ~ N(mean_i, std_i²) on each state, redrawn every step.

    ``mean`` and ``std`` are in the units of [r, ṙ, rθ̇]: (m, m/s, m/s).
    """

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    std: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("mean", "std"):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 3 or not all(np.isfinite(value)):
                raise ValueError(f"noise {name}={getattr(self, name)!r} must be 3 finite numbers")
            object.__setattr__(self, name, value)
        if min(self.std) < 0:
            raise ValueError(f"noise std={self.std!r} must be >= 0")

    @property
    def is_zero(self) -> bool:
        """True when the model adds nothing (no draws are needed)."""
        return not any(self.mean) and not any(self.std)

    def apply(self, x: np.ndarray, standard_normal: np.ndarray) -> np.ndarray:
        """Return x + e, given standard-normal draws shaped like ``x``."""
        return x + np.asarray(self.mean) + np.asarray(self.std) * standard_normal


#: Table 4.1, the hovercraft's measured errors (mean, S.D.) of e1 (m), e2 (m/s), e3 (m/s).
HOVERCRAFT = GaussianNoise(mean=(0.023, 0.112, -0.002), std=(0.031, 0.289, 0.151))
NO_NOISE = GaussianNoise()

NOISE_PRESETS: dict[str, GaussianNoise] = {"none": NO_NOISE, "hovercraft": HOVERCRAFT}


def resolve_noise(noise: str | GaussianNoise) -> GaussianNoise:
    """Turn a preset name or a model into a model; unknown names raise ``ValueError``."""
    if isinstance(noise, GaussianNoise):
        return noise
    if isinstance(noise, str) and noise in NOISE_PRESETS:
        return NOISE_PRESETS[noise]
    raise ValueError(
        f"noise={noise!r} must be one of {sorted(NOISE_PRESETS)} or a GaussianNoise instance"
    )
