"""Scripted males for the mating swarm (``mozzie/mating_swarm-v0``, Chapter 3).

:class:`Chapter3Male` flies a learner's body by the §3.4 model from its observation: the
swarming and alignment forces (3.6)–(3.7) over the perceived slots and the marker at O, or the
pursuit force on the female while the observation's pursuing flag is set, through the same
functions as the model (:func:`~mozzie_envs.mosquito.mating.swarming_force`,
:func:`~mozzie_envs.mosquito.mating.pursuit_force`). The action is that force over
``accel_limit`` (the environment clips it to [−1, 1] per component and adds drag and noise).

Where it differs from a scripted male of the model (the observation's limits): it perceives only
the K nearest males and the nearest female, and its command saturates at ``accel_limit`` per
component. ``alignment=False`` is the same male with ν_a = 0 (Fig. 3.13-a).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mozzie_envs.core.validation import require_bool
from mozzie_envs.mosquito.mating import MatingModelConfig, pursuit_force, swarming_force

__all__ = ["Chapter3Male", "MALE_POLICIES"]


class Chapter3Male:
    """The §3.4 male as a policy: observations (B, obs_size) → actions (B, D) in [−1, 1]."""

    def __init__(self, config: MatingModelConfig | None = None, alignment: bool = True):
        config = config if config is not None else MatingModelConfig(n_learners=1)
        alignment = require_bool("alignment", alignment)
        self.config = config if alignment else dataclasses.replace(config, nu_a=0.0)
        self.alignment = alignment

    def bind(self, config: MatingModelConfig) -> Chapter3Male:
        """The same male for the environment's configuration (its gains, ranges, slots)."""
        return Chapter3Male(config, self.alignment)

    def reset(self, seed: int | None = None) -> Chapter3Male:
        """New episodes: nothing to forget (the male keeps no state between steps)."""
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (..., D) for observations (..., obs_size) (any leading axes)."""
        cfg = self.config
        obs = np.asarray(obs, float)
        lead = obs.shape[:-1]
        obs = obs.reshape(-1, obs.shape[-1])
        if obs.shape[-1] != cfg.obs_size:
            raise ValueError(f"Chapter3Male: observations of size {obs.shape[-1]}, expected "
                             f"{cfg.obs_size} (dims={cfg.dims}, k_neighbors={cfg.k_neighbors})")
        d, slot = cfg.dims, 2 * cfg.dims + 1
        own_pos = obs[:, :d]
        slots = obs[:, 2 * d:2 * d + slot * (cfg.k_neighbors + 1)].reshape(
            len(obs), cfg.k_neighbors + 1, slot)  # the K males, then the female
        rel, rel_v, mask = slots[..., :d], slots[..., d:2 * d], slots[..., 2 * d] > 0.5
        force, _ = swarming_force(own_pos, rel, rel_v, mask, cfg)
        chase = pursuit_force(rel[:, -1], rel_v[:, -1], cfg)
        pursuing = (obs[:, -2] > 0.5) & mask[:, -1]
        action = np.where(pursuing[:, None], chase, force) / cfg.accel_limit
        return np.clip(action, -1.0, 1.0).reshape(*lead, cfg.dims)

    def __repr__(self) -> str:
        return f"Chapter3Male(alignment={self.alignment})"


#: The scripted males by name (specs such as ``"Chapter3Male:alignment=False"``).
MALE_POLICIES = {"Chapter3Male": Chapter3Male}
