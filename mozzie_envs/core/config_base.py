"""What every environment configuration shares: keywords, the step delay, the horizon."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from mozzie_envs.core.latency import delay_steps
from mozzie_envs.core.validation import check_known_keys


class EnvConfig:
    """Mixin for the frozen configuration dataclasses (fields ``dt`` and ``latency``, and a
    ``horizon`` in seconds)."""

    @classmethod
    def from_kwargs(cls, config: Any = None, **kwargs: Any):
        """Build a config from keywords (over ``config`` if given); unknown keys raise."""
        check_known_keys(kwargs, cls.field_names(), cls.__name__)
        base = config if config is not None else cls()
        return dataclasses.replace(base, **kwargs) if kwargs else base

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names accepted as keywords."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.init)

    @property
    def delay(self) -> int:
        """Actuation delay d = round(τ/dt) in steps (§5.4.1)."""
        return delay_steps(self.latency, self.dt)

    @property
    def effective_latency(self) -> float:
        """The delay actually applied, d·dt (s)."""
        return self.delay * self.dt

    @property
    def max_steps(self) -> int:
        """Steps per episode before truncation."""
        return int(math.ceil(self.horizon / self.dt - 1e-9))
