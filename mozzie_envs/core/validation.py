"""Checks shared by every configuration and face: errors name the parameter, value and rule."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

#: Bound of every dimensional parameter, in its SI unit (m, s, m/s, m/s², …): far beyond any
#: vehicle, and small enough that positions, squared ranges and rewards stay finite (and
#: float32 observations representable) over any episode.
MAX_MAGNITUDE = 1e6


def require(condition: bool, name: str, value: Any, rule: str) -> None:
    """Raise ``ValueError("name=value must rule")`` unless ``condition`` holds."""
    if not condition:
        raise ValueError(f"{name}={value!r} must {rule}")


def is_integer(value: Any) -> bool:
    """A Python or numpy integer, not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def is_real(value: Any) -> bool:
    """A Python or numpy real number (integer or float), not a bool."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def require_finite(name: str, value: Any) -> None:
    """The value must be a finite real number."""
    require(is_real(value) and math.isfinite(float(value)), name, value, "be a finite number")


def require_bounded(name: str, value: Any) -> float:
    """The value must be a number in [−MAX_MAGNITUDE, MAX_MAGNITUDE]; returns it as a float."""
    require_finite(name, value)
    require(abs(value) <= MAX_MAGNITUDE, name, value, f"be in ±{MAX_MAGNITUDE:g}")
    return float(value)


def require_int(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """The value must be an integer (not a bool) >= ``minimum`` (and <= ``maximum``)."""
    rule = (f"be an integer >= {minimum}" if maximum is None
            else f"be an integer in [{minimum}, {maximum}]")
    ok = is_integer(value) and value >= minimum and (maximum is None or value <= maximum)
    require(ok, name, value, rule)
    return int(value)


def require_positive(name: str, value: Any) -> float:
    """The value must be a number in (0, MAX_MAGNITUDE]; returns it as a float."""
    require_finite(name, value)
    require(0 < value <= MAX_MAGNITUDE, name, value, f"be > 0 and <= {MAX_MAGNITUDE:g}")
    return float(value)


def require_nonnegative(name: str, value: Any) -> float:
    """The value must be a number in [0, MAX_MAGNITUDE]; returns it as a float."""
    require_finite(name, value)
    require(0 <= value <= MAX_MAGNITUDE, name, value, f"be >= 0 and <= {MAX_MAGNITUDE:g}")
    return float(value)


def require_range(name: str, value: Any, low: float, high: float) -> float:
    """The value must be a number in [low, high]; returns it as a float."""
    require_finite(name, value)
    require(low <= value <= high, name, value, f"be in [{low:g}, {high:g}]")
    return float(value)


def require_bool(name: str, value: Any) -> bool:
    """The value must be a bool (numpy bools included; not 0/1 or a string); returns it."""
    require(isinstance(value, (bool, np.bool_)), name, value, "be a bool (True or False)")
    return bool(value)


def bounded(arr: np.ndarray) -> bool:
    """Every entry is finite with magnitude <= MAX_MAGNITUDE."""
    return bool(np.all(np.abs(arr) <= MAX_MAGNITUDE))  # False for NaN too


def require_choice(name: str, value: Any, choices: Iterable[str]) -> None:
    """The value must be one of ``choices``."""
    choices = tuple(choices)
    require(value in choices, name, value, f"be one of {choices}")


def check_known_keys(kwargs: Mapping[str, Any], known: Iterable[str], owner: str,
                     required: Iterable[str] = ()) -> None:
    """Unknown keyword arguments are an error, not silently ignored; so are missing required
    ones."""
    known = tuple(known)
    unknown = sorted(set(kwargs) - set(known))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {unknown} for {owner}; valid names are {sorted(known)}"
        )
    missing = [key for key in required if key not in kwargs]
    if missing:
        raise ValueError(f"{owner}={dict(kwargs)!r} is missing the key(s) {missing}; "
                         f"it needs {list(required)}")


def check_seed(seed: Any, num_envs: int | None = None) -> int | list[int | None] | None:
    """A reset seed: None or a non-negative integer (numpy integers too), returned as ``int``.

    With ``num_envs`` (a batch) a sequence of ``num_envs`` such seeds, each possibly None, is
    accepted too and returned as a list. Anything else (a negative number, a float, a string, a
    bool) raises ``ValueError`` naming ``seed`` and the rule.
    """
    if seed is None:
        return None
    rule = "be None or a non-negative integer"
    if num_envs is not None and isinstance(seed, (Sequence, np.ndarray)) and not isinstance(
            seed, (str, bytes)):
        require(len(seed) == num_envs, "seed", seed,
                f"give one entry per environment ({num_envs}), each None or an integer >= 0")
        return [None if s is None else _seed_value(f"seed[{b}]", s, rule)
                for b, s in enumerate(seed)]
    if num_envs is not None:
        rule += f", or a sequence of {num_envs} such seeds"
    return _seed_value("seed", seed, rule)


def _seed_value(name: str, seed: Any, rule: str) -> int:
    require(is_integer(seed) and seed >= 0, name, seed, rule)
    return int(seed)


def physical_memory() -> int | None:
    """This machine's physical memory in bytes, or None where the OS does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):  # pragma: no cover - non-POSIX
        return None


def check_memory(nbytes: float, cause: str) -> None:
    """Refuse, with a clear error, a batch whose arrays would not fit in physical memory.

    ``cause`` names the parameters that set the size (e.g. ``"n_guardians=10**6, num_envs=1"``).
    """
    available = physical_memory()
    if available is not None and nbytes > available:
        raise ValueError(f"{cause} needs about {nbytes / 2**30:,.1f} GiB of arrays, more than "
                         f"this machine's {available / 2**30:,.1f} GiB of memory; make them "
                         "smaller")


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float64 array; complex, text or other non-real values raise ValueError.

    (``np.asarray(..., dtype=float)`` would silently drop an imaginary part, and parse strings.)
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as err:  # e.g. a ragged nesting of sequences
        raise ValueError(f"{what} must be real numbers, got {value!r}") from err
    if arr.dtype.kind == "O":  # e.g. a list mixing Python numbers and numpy scalars
        items = arr.ravel().tolist()
        if all(is_real(v) or isinstance(v, bool) for v in items):
            return np.asarray(items, dtype=np.float64).reshape(arr.shape)
    elif arr.dtype.kind in "biuf":
        return arr.astype(np.float64, copy=False)
    raise ValueError(f"{what} must be real numbers, got {value!r} (dtype {arr.dtype})")


def require_action_dict(actions: Any) -> None:
    """A PettingZoo ``step`` takes a mapping from agent name to action."""
    if not isinstance(actions, Mapping):
        raise TypeError(f"actions must be a dict mapping each live agent's name to its action, "
                        f"got a {type(actions).__name__}: {actions!r}")


def check_action(action: Any, shape: tuple[int, ...], agent: str) -> np.ndarray:
    """Return ``action`` as a float array of ``shape``; a wrong shape or NaN/inf raises.

    The error names the agent. Values out of range are *not* rejected here: the caller clips
    them as its documentation says.
    """
    arr = real_array(action, f"action for agent {agent!r}")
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
        stacked = np.array([actions[a] for a in agents])
    except (TypeError, ValueError):
        stacked = None
    good = (stacked is not None and stacked.dtype.kind in "biuf"
            and stacked.shape == (len(agents),) + tuple(shape) and np.isfinite(stacked).all())
    if not good:  # the slow path: find the agent at fault (or stack what each agent gave)
        stacked = np.array([check_action(actions[a], shape, a) for a in agents])
    return stacked.astype(np.float64, copy=False)
