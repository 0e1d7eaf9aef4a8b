"""The guardian policy interface and the shared pursuit switch (5.5), (5.9)."""

from __future__ import annotations

from typing import Any

import numpy as np

from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.validation import require_positive
from mozzie_envs.guardians import pursuit
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.guardians.layout import GuardianObservation, unpack
from mozzie_envs.guardians.pursuit import PURSUIT_DAMPING_RATIO  # noqa: F401 (re-exported)


def require_direction(direction: int) -> int:
    """An orbit's direction: +1 or -1 (not True, which equals 1)."""
    if isinstance(direction, (bool, np.bool_)) or direction not in (1, -1):
        raise ValueError(f"direction={direction!r} must be +1 (counter-clockwise) or -1")
    return int(direction)


# ------------------------------------------------------------------------------------ base class
class GuardianPolicy:
    """Base class: switching (5.9) between a swarming force and the pursuit law (5.5).

    Subclasses implement :meth:`_swarm` (the swarming force in m/s², before saturation) and may
    keep per-guardian memory in the dict returned by :meth:`_new_memory`, which is built at the
    first call after :meth:`reset` from that call's observations (so it has their leading shape).
    :meth:`reset_rows` starts new episodes for some rows only (a vectorised environment resets
    the environments that ended while the others go on).

    Parameters: ``c`` and ``b`` are the pursuit gains of (5.5); ``c=None`` takes the bound
    config's ``certificate_gain`` (must satisfy (5.3) for Prop. 5.2), ``b=None`` takes
    2·PURSUIT_DAMPING_RATIO·√c. The text leaves both open; with Table 5.1 the defaults are
    c = ū_P/ρ_s = 2.7 s⁻², the bound of (5.3) (the stiffest spring Prop. 5.2 allows, and the c of
    the capture certificate), and b = 4√c ≈ 6.6 s⁻¹, damping ratio 2 (over-damped, §5.2.2);
    with them random swarming and velocity alignment reproduce Figs. 5.9 and 5.11 (docs/results.md).
    """

    def __init__(self, *, c: float | None = None, b: float | None = None):
        self._c = None if c is None else require_positive("c", c)
        self._b = None if b is None else require_positive("b", b)
        self.config: GuardiansConfig | None = None
        self.rng = np.random.default_rng()
        self._memory: dict[str, Any] | None = None
        self._lead: tuple[int, ...] | None = None
        self._restart: np.ndarray | None = None  # rows whose memory the next call rebuilds

    # ---------------------------------------------------------------------------- interface
    def bind(self, config: GuardiansConfig) -> GuardianPolicy:
        """Store the environment parameters the policy needs; clears the memory."""
        self.config = config
        self.accel_limit = float(config.accel_limit)
        self.rho_s = float(config.rho_s)
        self.rho_p = float(config.rho_p)
        self.dt = float(config.dt)
        self.alert = bool(config.alert)
        # The commands in flight the observations end with (none without observe_in_flight):
        # the laws read the entries before them, the same on either layout.
        self.in_flight = int(config.in_flight_steps)
        self.c, self.b = pursuit.pursuit_gains(config.certificate_gain, self._c, self._b)
        self._on_bind(config)
        self._memory, self._lead, self._restart = None, None, None
        return self

    def reset(self, seed: int | None = None) -> GuardianPolicy:
        """Clear the memory and re-seed the RNG with ``np.random.default_rng(seed)``."""
        self.rng = np.random.default_rng(seed)
        self._memory, self._lead, self._restart = None, None, None
        return self

    def reset_rows(self, mask: np.ndarray) -> GuardianPolicy:
        """Start new episodes for the rows where ``mask`` (the observations' leading shape) is
        True: the next call rebuilds their memory from its observations, as after
        :meth:`reset`, and the other rows keep theirs; the RNG runs on (not re-seeded).

        Per-row arrays of the memory are rebuilt row by row; an entry with a ``reset(mask)``
        method (a latency buffer) clears those rows; other entries (a scalar "first call" flag)
        are shared by all rows and kept. So a restarted row of :class:`RandomSwarming` gets a
        uniform heading that this call's increment then moves, which is uniform all the same.
        """
        if self._memory is None:  # nothing remembered yet: the next call starts every row
            return self
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != self._lead:
            raise ValueError(f"{type(self).__name__}: mask shaped {mask.shape} must have the "
                             f"observations' leading shape {self._lead}")
        if mask.all():
            self._memory, self._lead, self._restart = None, None, None
        elif mask.any():
            self._restart = mask if self._restart is None else self._restart | mask
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised actions (..., 2) or (..., 3) for observations (..., 4 + 7K + 2D)."""
        acc, alerted = self.command(obs)
        return self.to_action(acc, alerted)

    def command(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The commanded acceleration (..., 2) in m/s² (‖a‖ ≤ ū_P) and the alert bits (...)."""
        view = self._view(obs)
        acc = saturate_norm(self._swarm(view, self._memory), self.accel_limit)  # (5.19)
        locked = pursuit.pursue_locked(acc, view, self.c, self.b, self.accel_limit)  # (5.9)
        alerted = self._alerted(view, locked, self._memory)
        return acc, alerted

    def to_action(self, acc: np.ndarray, alerted: np.ndarray) -> np.ndarray:
        """a / ū_P (norm ≤ 1), with the ±1 alert entry appended when the channel is on."""
        self._require_bound()
        action = pursuit.normalised(acc, self.accel_limit)
        if self.alert:
            bit = np.where(np.asarray(alerted, bool), 1.0, -1.0)
            action = np.concatenate([action, bit[..., None]], axis=-1)
        return action

    @staticmethod
    def target(view: GuardianObservation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(locked (...), r_T/P (..., 2), v_T/P (..., 2)) of the nearest recognised intruder
        (A3; zeros if none is recognised), as the environment's "strategy" control reads it
        (:func:`mozzie_envs.guardians.pursuit.nearest_recognised`)."""
        return pursuit.nearest_recognised(view)

    # ------------------------------------------------------------------------------- hooks
    def _on_bind(self, config: GuardiansConfig) -> None:
        """Derive strategy parameters from the config (called by :meth:`bind`)."""

    def _new_memory(self, view: GuardianObservation) -> dict[str, Any]:
        return {}

    def _swarm(self, view: GuardianObservation, memory: dict[str, Any]) -> np.ndarray:
        raise NotImplementedError

    def _alerted(self, view: GuardianObservation, locked: np.ndarray,
                 memory: dict[str, Any]) -> np.ndarray:
        return locked

    # ------------------------------------------------------------------------------ helpers
    def _require_bound(self) -> None:
        if self.config is None:
            raise RuntimeError(f"{type(self).__name__}: call bind(config) before using it")

    def _view(self, obs: np.ndarray) -> GuardianObservation:
        self._require_bound()
        obs = np.asarray(obs, dtype=float)
        view = unpack(obs, self.in_flight)
        lead = obs.shape[:-1]
        if self._memory is None:
            self._memory, self._lead = self._new_memory(view), lead
        elif lead != self._lead:
            raise ValueError(f"{type(self).__name__}: observations shaped {obs.shape} after "
                             f"{self._lead + obs.shape[-1:]} without reset(); call reset() first")
        elif self._restart is not None:
            self._restart_rows(view, self._restart)
            self._restart = None
        return view

    def _restart_rows(self, view: GuardianObservation, mask: np.ndarray) -> None:
        """Rebuild the memory of the rows in ``mask`` from ``view`` (see :meth:`reset_rows`)."""
        fresh = self._new_memory(view)
        for key, old in self._memory.items():
            if isinstance(old, np.ndarray) and old.shape[:mask.ndim] == mask.shape:
                rows = mask.reshape(mask.shape + (1,) * (old.ndim - mask.ndim))
                self._memory[key] = np.where(rows, fresh[key], old)
            elif callable(getattr(old, "reset", None)):
                old.reset(mask)

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
