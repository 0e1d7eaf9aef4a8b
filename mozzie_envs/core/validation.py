"""Checks shared by every configuration and face: errors name the parameter, value and rule."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np


def require(condition: bool, name: str, value: Any, rule: str) -> None:
    """Raise ``ValueError("name=value must rule")`` unless ``condition`` holds."""
    if not condition:
        raise ValueError(f"{name}={value!r} must {rule}")


def require_finite(name: str, value: Any) -> None:
    """The value must be a finite real number."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    require(ok and math.isfinite(float(value)), name, value, "be a finite number")


def require_positive(name: str, value: Any) -> float:
    """The value must be a finite number > 0; returns it as a float."""
    require_finite(name, value)
    require(value > 0, name, value, "be > 0")
    return float(value)


def require_nonnegative(name: str, value: Any) -> float:
    """The value must be a finite number >= 0; returns it as a float."""
    require_finite(name, value)
    require(value >= 0, name, value, "be >= 0")
    return float(value)


def require_choice(name: str, value: Any, choices: Iterable[str]) -> None:
    """The value must be one of ``choices``."""
    choices = tuple(choices)
    require(value in choices, name, value, f"be one of {choices}")


def check_known_keys(kwargs: Mapping[str, Any], known: Iterable[str], owner: str) -> None:
    """Unknown keyword arguments are an error, not silently ignored."""
    unknown = sorted(set(kwargs) - set(known))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {unknown} for {owner}; valid names are {sorted(known)}"
        )


def check_action(action: Any, shape: tuple[int, ...], agent: str) -> np.ndarray:
    """Return ``action`` as a float array of ``shape``; a wrong shape or NaN/inf raises.

    The error names the agent. Values out of range are *not* rejected here: the caller clips
    them as its documentation says.
    """
    try:
        arr = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"action for agent {agent!r} is not numeric: {action!r}") from err
    if arr.shape != tuple(shape):
        raise ValueError(
            f"action for agent {agent!r} has shape {arr.shape}, "
            f"but should have shape {tuple(shape)}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"action for agent {agent!r} contains NaN or inf: {arr!r}")
    return arr


def stack_actions(actions: Mapping[str, Any], agents: list[str], shape: tuple[int, ...]
                  ) -> np.ndarray:
    """Stack the agents' actions into one float array (n, *shape), validating them all at once.

    The fast path checks the stacked array; only when something is wrong does it look at the
    agents one by one, so the error still names the agent (see :func:`check_action`).
    """
    try:
        stacked = np.array([actions[a] for a in agents], dtype=np.float64)
    except (TypeError, ValueError):
        stacked = None
    if stacked is None or stacked.shape != (len(agents),) + tuple(shape) or not np.isfinite(
            stacked).all():
        for agent in agents:
            check_action(actions[agent], shape, agent)
    return stacked
