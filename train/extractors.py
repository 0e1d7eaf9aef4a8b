"""Feature extractors for Stable-Baselines3 policies on the guardian observations.

A guardian's observation (:mod:`mozzie_envs.guardians.layout`) is its own position and velocity
and K neighbour slots ordered nearest first. A flat MLP gives every slot position its own
weights, so it must learn the same response K times. :class:`SlotSetExtractor` is a
permutation-invariant encoder (deep sets): one small network reads every slot, the filled
slots' codes are averaged, and the result is joined with the own entries. Select it with
``--set policy_kwargs.features_extractor_class=SlotSet`` (``FEATURE_EXTRACTORS`` names them).
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from mozzie_envs.guardians.layout import OWN_SIZE, SLOT_SIZE

#: The slot field that is 1 where a perceived agent fills the slot.
MASK_FIELD = SLOT_SIZE - 1


class SlotSetExtractor(BaseFeaturesExtractor):
    """Deep-sets encoder of a guardian observation (4 + 7K,): the mean of a shared slot network
    φ over the filled slots, the filled fraction, and a code of the own entries, mixed by one
    layer into ``features_dim`` features. Unchanged by any reordering of the slots, and empty
    slots (mask 0) do not count."""

    def __init__(self, observation_space: gym.spaces.Box, slot_dim: int = 64,
                 features_dim: int = 128):
        shape = getattr(observation_space, "shape", None)
        k, rest = divmod((shape or (0,))[-1] - OWN_SIZE, SLOT_SIZE)
        if shape is None or len(shape) != 1 or rest or k < 0:
            raise ValueError(f"SlotSetExtractor reads guardian observations (4 + 7K,), not "
                             f"{shape}")
        for name, value in (("slot_dim", slot_dim), ("features_dim", features_dim)):
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name}={value!r} must be an integer >= 1")
        super().__init__(observation_space, features_dim)
        self.k = k
        self.slot = nn.Sequential(nn.Linear(SLOT_SIZE, slot_dim), nn.Tanh(),
                                  nn.Linear(slot_dim, slot_dim), nn.Tanh())
        self.own = nn.Sequential(nn.Linear(OWN_SIZE, slot_dim), nn.Tanh())
        self.mix = nn.Sequential(nn.Linear(2 * slot_dim + 1, features_dim), nn.Tanh())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Features (batch, features_dim) of observations (batch, 4 + 7K)."""
        own = observations[:, :OWN_SIZE]
        slots = observations[:, OWN_SIZE:].reshape(-1, self.k, SLOT_SIZE)
        mask = slots[..., MASK_FIELD:MASK_FIELD + 1]
        filled = mask.sum(dim=1)
        pooled = (self.slot(slots) * mask).sum(dim=1) / filled.clamp(min=1.0)
        fraction = filled / max(self.k, 1)
        return self.mix(torch.cat([self.own(own), pooled, fraction], dim=-1))


#: Names accepted by ``policy_kwargs.features_extractor_class`` in hyperparameters.
FEATURE_EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {"SlotSet": SlotSetExtractor}


def features_extractor(value: object) -> type[BaseFeaturesExtractor]:
    """The extractor class a hyperparameter names (or the class itself); ValueError otherwise."""
    if isinstance(value, type) and issubclass(value, BaseFeaturesExtractor):
        return value
    if isinstance(value, str) and value in FEATURE_EXTRACTORS:
        return FEATURE_EXTRACTORS[value]
    raise ValueError(f"policy_kwargs.features_extractor_class={value!r} must be one of "
                     f"{sorted(FEATURE_EXTRACTORS)}")


def features_extractor_name(cls: type[BaseFeaturesExtractor]) -> str:
    """The name under which ``cls`` is recorded (its FEATURE_EXTRACTORS key, else its name)."""
    return next((name for name, c in FEATURE_EXTRACTORS.items() if c is cls), cls.__name__)
