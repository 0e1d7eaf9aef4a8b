"""Residual policies: a scripted base policy plus a learned correction.

A residual policy acts with ``clip(base(obs) + scale · residual(obs), -1, 1)`` (:func:`compose`):
the base (a scripted batch policy such as the guardians' Planner or the pursuer's Replanner)
acts at every environment step from its own memory, and the learned part (an SB3 model, whose
actions lie in [-1, 1]) adds a bounded correction, held for ``action_repeat`` steps as a
:class:`~mozzie_envs.sb3.FrozenPolicy` holds a model's. With the residual at 0 it is exactly its
base, so training starts from the base's score (Johannink et al. 2019; Silver et al. 2018).

A model trained on a residual (``mozzie-train``'s ``residual`` hyperparameter) carries its base
and scale in its ``.zip`` as the attribute :data:`RESIDUAL_ATTRIBUTE`, so that
``mozzie-evaluate --policy run/best_model.zip`` plays the composed policy, not the correction
alone.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from mozzie_envs.sb3 import FrozenPolicy

#: The model attribute (saved in its ``.zip``) that holds ``{"base": spec, "scale": float}``.
RESIDUAL_ATTRIBUTE = "mozzie_residual"


def compose(base_actions: np.ndarray, residual: np.ndarray, scale: float) -> np.ndarray:
    """``clip(base + scale · residual, -1, 1)``: the actions of a residual policy (float64, so
    that a zero residual is its base to the bit)."""
    total = np.asarray(base_actions, np.float64) + float(scale) * np.asarray(residual, np.float64)
    return np.clip(total, -1.0, 1.0)


def residual_settings(model: Any) -> dict[str, Any] | None:
    """A model's residual settings (``{"base", "scale"}``), or None for a plain model."""
    settings = getattr(model, RESIDUAL_ATTRIBUTE, None)
    return dict(settings) if settings else None


class ResidualPolicy:
    """``base`` (a bound or bindable scripted batch policy) plus ``scale`` times the
    deterministic actions of ``model`` (anything with ``predict``), as :func:`compose` adds them.

    ``bind(config)`` and ``reset(seed)`` reach the base (and restart the model's hold); copies
    share the read-only model and copy the base, whose memory is per episode batch.
    """

    def __init__(self, base: Any, model: Any, scale: float, action_repeat: int = 1):
        if not callable(base):
            raise ValueError(f"base={base!r} must be a batch policy (obs -> actions)")
        scale = float(scale)
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale={scale!r} must be a finite number > 0")
        self.base, self.scale = base, scale
        self.residual = FrozenPolicy(model, deterministic=True, action_repeat=action_repeat)

    def bind(self, config: Any) -> ResidualPolicy:
        """Bind the base to the environment's configuration (where it binds)."""
        if callable(getattr(self.base, "bind", None)):
            self.base = self.base.bind(config) or self.base
        return self

    def reset(self, seed: int | None = None) -> ResidualPolicy:
        """New episodes: the base's memory and the model's hold start afresh."""
        if callable(getattr(self.base, "reset", None)):
            self.base.reset(seed=seed)
        self.residual.reset(seed)
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return compose(self.base(obs), self.residual(obs), self.scale)

    def __deepcopy__(self, memo: dict) -> ResidualPolicy:
        return ResidualPolicy(copy.deepcopy(self.base, memo), self.residual.model, self.scale,
                              self.residual.action_repeat)

    def __repr__(self) -> str:
        return f"ResidualPolicy({self.base!r} + {self.scale:g}·{self.residual!r})"
