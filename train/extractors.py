"""Feature extractors for Stable-Baselines3 policies on the guardian observations.

A guardian's observation (:mod:`mozzie_envs.guardians.layout`) is its own position and velocity
and K neighbour slots ordered nearest first. A flat MLP gives every slot position its own
weights, so it must learn the same response K times. :class:`SlotSetExtractor` is a
permutation-invariant encoder (deep sets): one small network reads every slot, the filled
slots' codes are averaged, and the result is joined with the own entries. Select it with
``--set policy_kwargs.features_extractor_class=SlotSet`` (``FEATURE_EXTRACTORS`` names them).

Averaging dilutes the one slot that decides a capture: the intruder's, whose relative state an
intercept must follow to a few centimetres. :class:`IntruderSlotExtractor` (``IntruderSlot``)
hands it to the policy exactly: the nearest slot flagged as an intruder (perceived or
recognised; zeros when none), picked by its flag as the planner picks it, passes through
unchanged beside the own entries, the commands in flight (``in_flight``: the task's
``in_flight_steps``) and the deep-sets code of all slots.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from mozzie_envs.guardians.layout import IN_FLIGHT_SIZE, OWN_SIZE, PERCEIVED_INTRUDER, SLOT_SIZE

#: The slot field that is 1 where a perceived agent fills the slot.
MASK_FIELD = SLOT_SIZE - 1
#: The slot field that flags an intruder (½ perceived, 1 recognised; 0 a guardian).
INTRUDER_FIELD = SLOT_SIZE - 2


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


class IntruderSlotExtractor(BaseFeaturesExtractor):
    """A guardian observation (4 + 7K + 2D,) as the own entries, the D commands in flight and
    the nearest intruder's slot, all unchanged, beside a deep-sets code (``slot_dim``) of the
    filled slots and their filled fraction (module docstring). ``in_flight`` = D."""

    def __init__(self, observation_space: gym.spaces.Box, slot_dim: int = 64,
                 in_flight: int = 0):
        shape = getattr(observation_space, "shape", None)
        for name, value, low in (("slot_dim", slot_dim, 1), ("in_flight", in_flight, 0)):
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ValueError(f"{name}={value!r} must be an integer >= {low}")
        flight = IN_FLIGHT_SIZE * in_flight
        k, rest = divmod((shape or (0,))[-1] - OWN_SIZE - flight, SLOT_SIZE)
        if shape is None or len(shape) != 1 or rest or k < 0:
            raise ValueError(f"IntruderSlotExtractor reads guardian observations (4 + 7K + 2D,) "
                             f"with D = in_flight = {in_flight}, not {shape}")
        super().__init__(observation_space, OWN_SIZE + flight + SLOT_SIZE + slot_dim + 1)
        self.k, self.flight = k, flight
        self.slot = nn.Sequential(nn.Linear(SLOT_SIZE, slot_dim), nn.Tanh(),
                                  nn.Linear(slot_dim, slot_dim), nn.Tanh())
        # Nearest first: an earlier slot outranks a later one among the flagged.
        self.register_buffer("rank", torch.arange(k, 0, -1, dtype=torch.float32))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Features (batch, features_dim) of observations (batch, 4 + 7K + 2D)."""
        own = observations[:, :OWN_SIZE]
        end = OWN_SIZE + self.k * SLOT_SIZE
        slots = observations[:, OWN_SIZE:end].reshape(-1, self.k, SLOT_SIZE)
        flight = observations[:, end:]
        mask = slots[..., MASK_FIELD:MASK_FIELD + 1]
        filled = mask.sum(dim=1)
        pooled = (self.slot(slots) * mask).sum(dim=1) / filled.clamp(min=1.0)
        flagged = (slots[..., INTRUDER_FIELD] > 0.5 * PERCEIVED_INTRUDER) & (mask[..., 0] > 0.5)
        score = flagged * self.rank
        pick = score.argmax(dim=1)
        intruder = slots[torch.arange(len(slots)), pick] * flagged.any(dim=1, keepdim=True)
        return torch.cat([own, flight, intruder, pooled, filled / max(self.k, 1)], dim=-1)


#: Names accepted by ``policy_kwargs.features_extractor_class`` in hyperparameters.
FEATURE_EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {
    "SlotSet": SlotSetExtractor, "IntruderSlot": IntruderSlotExtractor}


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
