"""Configuration of the pursuit environment (Chapter 4): one frozen, validated dataclass."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mozzie_envs.core.config_base import EnvConfig
from mozzie_envs.core.dynamics import SATURATION_MODES
from mozzie_envs.core.noise import GaussianNoise, resolve_noise
from mozzie_envs.core.validation import (
    MAX_MAGNITUDE,
    bounded,
    check_known_keys,
    real_array,
    require,
    require_bounded,
    require_choice,
    require_nonnegative,
    require_positive,
)

MODES = ("intercept", "tracking")
TARGETS = ("sinusoid", "evasive", "constant_velocity", "random", "agent")


@dataclass(frozen=True)
class InitialState:
    """Explicit initial positions and velocities (m, m/s), rows [pursuer, target]."""

    positions: tuple[tuple[float, float], tuple[float, float]]
    velocities: tuple[tuple[float, float], tuple[float, float]]

    def __post_init__(self) -> None:
        for name in ("positions", "velocities"):
            arr = real_array(getattr(self, name), f"initial_state.{name}")
            require(arr.shape == (2, 2) and bounded(arr), f"initial_state.{name}",
                    getattr(self, name), f"be shaped (2, 2): rows [pursuer, target], columns "
                    f"[x, y], entries in ±{MAX_MAGNITUDE:g}")
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in arr))
        gap = np.subtract(self.positions[1], self.positions[0])
        require(bool(np.hypot(*gap) > 0), "initial_state.positions", self.positions,
                "place the pursuer and the target apart")

    @classmethod
    def coerce(cls, value: Any) -> InitialState | None:
        """Accept None, an InitialState, or a mapping with ``positions`` and ``velocities``."""
        if value is None or isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            keys = ("positions", "velocities")
            check_known_keys(value, keys, "initial_state", required=keys)
            return cls(positions=value["positions"], velocities=value["velocities"])
        raise ValueError(
            f"initial_state={value!r} must be None, an InitialState, or a mapping with "
            "'positions' and 'velocities'"
        )


#: The reference scenario of Fig. 4.6 (§4.2.4): pursuer at rest at O, target at [2, 0] moving
#: with [−0.5, 0.7] m/s.
FIG_4_6_INITIAL_STATE = InitialState(positions=((0.0, 0.0), (2.0, 0.0)),
                                     velocities=((0.0, 0.0), (-0.5, 0.7)))


@dataclass(frozen=True)
class PursuitConfig(EnvConfig):
    """Parameters of the single-pursuer task. Defaults follow §4.2.4 and Table 4.1.

    Every field is also a keyword of ``pursuit_v0.parallel_env(...)`` and ``gymnasium.make(...)``.
    """

    dt: float = 0.01
    """Control step (s). The guardians' reading of Table 5.3 uses 0.01 s too."""
    max_time: float = 10.0
    """Episode horizon (s); the episode is truncated when it is reached."""
    latency: float = 0.0
    """Actuation latency τ (s); a whole number d = τ/dt of steps (§5.4.1)."""
    accel_limit: float | None = None
    """Pursuer motor limit ū_P (m/s²); None = unlimited, as in the theory. The experiments: 1.0."""
    saturation: str = "norm"
    """How ū_P is enforced: "norm" keeps the direction (§4.3.3), "component" clips each axis
    (§4.2.5)."""
    command_limit: float = 10.0
    """Range of the pursuer's command (m/s² per LOS component): action 1.0 means this value;
    at most 10⁶ (``MAX_MAGNITUDE``, as every dimensional parameter), so that the squared
    commands of the reward and the energy metrics stay finite."""
    capture_radius: float = 0.1
    """Collision range r0 (m) of (A4); the first close encounter is r < r0."""
    target_accel_limit: float = 0.5
    """Target bound ū_T (m/s²) of (A3); §4.2.4 uses 0.5."""
    noise: str | GaussianNoise = "none"
    """Measurement error on the pursuer's LOS state: "none", "hovercraft" (Table 4.1) or a model."""
    mode: str = "intercept"
    """"intercept" ends at the first close encounter (A4); "tracking" runs the whole horizon."""
    target: str = "sinusoid"
    """Target behaviour: "sinusoid" (§4.2.4), "evasive" (4.32), "constant_velocity", "random",
    or "agent" (a learning target)."""
    initial_state: InitialState | None = None
    """None draws a random start (below); or explicit positions and velocities."""
    initial_range: tuple[float, float] = (1.0, 3.0)
    """Random start: target range drawn uniformly in this interval (m), bearing uniform."""
    initial_target_speed: float = 1.0
    """Random start: target speed drawn uniformly in [0, this] (m/s), heading uniform."""
    maneuver_period: float = 1.0
    """Random target: mean time (s) between switches of its random acceleration."""
    energy_weight: float = 0.1
    """Reward: the pursuer pays this times ‖u_P‖² dt for its commanded acceleration."""
    range_weight: float = 0.1
    """Reward: the pursuer pays this times r² dt (the cost J of Fig. 4.7)."""
    capture_reward: float = 10.0
    """Reward: the pursuer earns this at the close encounter in "intercept" mode."""
    noise_model: GaussianNoise = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._check_field_types()
        require_positive("dt", self.dt)
        require_positive("max_time", self.max_time)
        require_nonnegative("latency", self.latency)
        self._check_time_scales()
        if self.accel_limit is not None:
            require_positive("accel_limit", self.accel_limit)
        require_choice("saturation", self.saturation, SATURATION_MODES)
        require_positive("command_limit", self.command_limit)
        require_nonnegative("capture_radius", self.capture_radius)
        require_nonnegative("target_accel_limit", self.target_accel_limit)
        object.__setattr__(self, "noise_model", resolve_noise(self.noise))
        require_choice("mode", self.mode, MODES)
        require_choice("target", self.target, TARGETS)
        object.__setattr__(self, "initial_state", InitialState.coerce(self.initial_state))
        lo, hi = _pair("initial_range", self.initial_range)
        require(0 < lo <= hi, "initial_range", self.initial_range, "satisfy 0 < low <= high")
        object.__setattr__(self, "initial_range", (lo, hi))
        require_nonnegative("initial_target_speed", self.initial_target_speed)
        require_positive("maneuver_period", self.maneuver_period)
        for name in ("energy_weight", "range_weight", "capture_reward"):
            require_bounded(name, getattr(self, name))

    @property
    def horizon(self) -> float:
        """The episode horizon in seconds (``max_time``)."""
        return self.max_time

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly description of the configuration, written beside results."""
        out = {name: getattr(self, name) for name in self.field_names()}
        if isinstance(self.noise, GaussianNoise):
            out["noise"] = dataclasses.asdict(self.noise)
        if self.initial_state is not None:
            out["initial_state"] = dataclasses.asdict(self.initial_state)
        return out


def _pair(name: str, value: Any) -> tuple[float, float]:
    arr = real_array(value, name)
    require(arr.shape == (2,) and bounded(arr), name, value,
            f"be a pair of numbers (low, high) in ±{MAX_MAGNITUDE:g}")
    return float(arr[0]), float(arr[1])
