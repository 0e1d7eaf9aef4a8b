"""What every environment configuration shares: keywords, the step delay, the horizon.

The horizon is a time, ``max_time`` (s). PettingZoo's convention is a number of steps,
``max_cycles``: every ``from_kwargs`` accepts it too and turns it into ``max_time = max_cycles·dt``
(so ``max_steps == max_cycles``); given both, they must agree.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from mozzie_envs.core.latency import delay_steps
from mozzie_envs.core.validation import (
    check_known_keys,
    is_integer,
    is_real,
    require,
    require_int,
)

#: The annotations whose values are type-checked for every field, with how a valid value is
#: recognised, its canonical Python form, and the rule an error states.
_FIELD_TYPES: dict[str, tuple[Any, Any, str]] = {
    "bool": (lambda v: isinstance(v, (bool, np.bool_)), bool, "a bool (True or False)"),
    "int": (is_integer, int, "an integer"),
    "float": (is_real, float, "a real number"),
    "str": (lambda v: isinstance(v, str), str, "a string"),
    "None": (lambda v: v is None, lambda v: v, "None"),
}

#: Tolerance of the step count of a horizon: max_time/dt within this of an integer is that integer.
_STEP_TOLERANCE = 1e-9


def steps_in(horizon: float, dt: float) -> int:
    """Steps of ``dt`` needed to reach ``horizon``: ceil(horizon/dt), forgiving rounding error."""
    return int(math.ceil(horizon / dt - _STEP_TOLERANCE))


def require_step_fits(dt: float, horizon: float) -> None:
    """One control step ``dt`` must fit in the episode horizon ``max_time`` (s): every family's
    rule, so that an episode has at least one whole step."""
    require(horizon >= dt, "dt", dt, f"be <= the episode horizon max_time={horizon:g} s")


class EnvConfig:
    """Mixin for the frozen configuration dataclasses (fields ``dt`` and ``latency``, and a
    ``horizon`` in seconds)."""

    @classmethod
    def from_kwargs(cls, config: Any = None, **kwargs: Any):
        """Build a config from keywords (over ``config`` if given); unknown keys raise.

        ``max_cycles`` (steps, PettingZoo's horizon) is accepted beside the fields and sets
        ``max_time = max_cycles·dt``; with ``max_time`` as well, both must give the same steps.
        """
        if "max_cycles" in kwargs:
            kwargs = _resolve_max_cycles(config if config is not None else cls(), kwargs)
        check_known_keys(kwargs, cls.field_names(), cls.__name__)
        base = config if config is not None else cls()
        return dataclasses.replace(base, **kwargs) if kwargs else base

    def _check_field_types(self) -> None:
        """Type-check every field annotated with bool, int, float, str (or a union of them with
        None) and store it in its canonical Python type: a bool is not a number here, nor a
        string a bool. Fields of other types are checked by their own validation."""
        for name, options in _typed_fields(type(self)):
            value = getattr(self, name)
            match = next((_FIELD_TYPES[o] for o in options if _FIELD_TYPES[o][0](value)), None)
            require(match is not None, name, value,
                    "be " + " or ".join(_FIELD_TYPES[o][2] for o in options))
            object.__setattr__(self, name, match[1](value))

    def _check_time_scales(self) -> None:
        """One step fits in the horizon, and the actuation delay does too, in whole steps."""
        require_step_fits(self.dt, self.horizon)
        require(self.latency <= self.horizon, "latency", self.latency,
                f"be <= the episode horizon max_time={self.horizon:g} s")
        delay_steps(self.latency, self.dt)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names accepted as keywords."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.init)

    @property
    def delay(self) -> int:
        """Actuation delay d = τ/dt in whole steps (§5.4.1; see :func:`delay_steps`)."""
        return delay_steps(self.latency, self.dt)

    @property
    def effective_latency(self) -> float:
        """The delay actually applied, d·dt (s)."""
        return self.delay * self.dt

    @property
    def max_steps(self) -> int:
        """Steps per episode before truncation."""
        return steps_in(self.horizon, self.dt)


def _resolve_max_cycles(base: Any, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Replace ``max_cycles`` in ``kwargs`` by the ``max_time`` it means (checked if both)."""
    kwargs = dict(kwargs)
    cycles = kwargs.pop("max_cycles")
    if cycles is None:
        return kwargs
    cycles = require_int("max_cycles", cycles, 1)
    dt = kwargs.get("dt", base.dt)
    if kwargs.get("max_time") is not None:
        max_time = kwargs["max_time"]
        try:
            agree = steps_in(float(max_time), float(dt)) == cycles
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            agree = True  # a bad max_time or dt: the config's own check names it
        require(agree, "max_cycles", cycles,
                f"agree with max_time={max_time!r} (ceil(max_time/dt) steps of dt={dt!r}); "
                "give one of max_cycles and max_time")
        return kwargs
    try:
        kwargs["max_time"] = int(cycles) * float(dt)
    except (TypeError, ValueError):
        kwargs["max_time"] = None  # a bad dt: the config's own check names it
    return kwargs


@functools.cache
def _typed_fields(cls: type) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """(name, allowed annotations) of the fields whose annotation is a union of _FIELD_TYPES."""
    out = []
    for f in dataclasses.fields(cls):
        options = tuple(part.strip() for part in str(f.type).split("|"))
        if f.init and all(o in _FIELD_TYPES for o in options):
            out.append((f.name, options))
    return tuple(out)
