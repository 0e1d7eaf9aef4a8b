"""Scripted guardian strategies for the ``guardians`` environment (Chapter 5).

Every policy maps guardian observations (..., 4 + 7K) -- see :mod:`mozzie_envs.guardians.layout`
-- to normalised actions (..., 2) or, with the config's alert channel on, (..., 3): the
acceleration a / ū_P with ‖a‖ ≤ ū_P (so each component is in [−1, 1] and the environment's
clipping and saturation (5.19) leave it unchanged), then ±1 for the alert bit (§5.3.5).
Any leading shape works (typically (B, N_P)); nothing loops over rows, agents or neighbour slots.

Usage::

    policy = RandomSwarming(k_r=0.3).bind(config)   # environment parameters (ū_P, ρ_s, dt, ...)
    policy.reset(seed=0)                            # memory cleared, RNG re-seeded
    actions = policy(obs)                           # (B, N_P, D) -> (B, N_P, A)

Switching (5.9): a guardian whose observation has an intruder flag set in any slot (the
intruder came within ρ_p (A3) and is still within ρ_s) applies the pursuit law (5.5) with β* of
(A.3) to the nearest flagged slot; otherwise its swarming force. Pursuit gains: ``c`` defaults to
the config's ``certificate_gain`` (ū_P/ρ_s unless ``capture_gain`` is set), so that the capture
certificate of Prop. 5.2 that the environment scores is the Lyapunov function of the law; ``b``
defaults to 4√c, an over-damped spring (§5.2.2) with damping ratio b / (2√c) = 2 (b² = 16c > 4c),
≈ 6.6 s⁻¹ at the nominal c = 2.7 s⁻². Every swarming force is saturated keeping its direction
(5.19). By default a guardian raises its alert bit while it pursues (the "alerted" state of
§5.3.5 is the union of the pursuit and velocity-alignment phases); only
:class:`VelocityAlignment` listens to the bits.

Sign conventions: slot k holds r_j − r_i and v_j − v_i (``rel_pos``, ``rel_vel``), i.e.
r_{j/i}, v_{j/i} of the text, and r_{T/P}, v_{T/P} for the intruder; r_{i/j} = −rel_pos.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.core.validation import require_nonnegative, require_positive
from mozzie_envs.core.vectors import cross, norm, perp, unit
from mozzie_envs.guardians.config import GuardianInit, GuardiansConfig
from mozzie_envs.guardians.layout import GuardianObservation, unpack

#: Damping ratio b / (2√c) of the default pursuit gain b (over-damped, §5.2.2).
PURSUIT_DAMPING_RATIO = 2.0

#: Speed-maximising noise intensity W (rad/√s, continuous time: θ += W √dt N(0, 1)) of the random
#: force (5.17)–(5.18) for each K_r, found as in Fig. 5.7. Placeholder values: 1.3 rad/√s is
#: Table 5.3's W = 0.13 per 0.01 s step (MODEL.md); ``python -m eval.swarm_speed`` produces the
#: real values.
SPEED_MAXIMISING_W: dict[float, float] = {
    0.1: 1.3, 0.2: 1.3, 0.3: 1.3, 0.4: 1.3, 0.5: 1.3, 0.6: 1.3, 0.7: 1.3, 0.8: 1.3, 0.9: 1.3,
}


def speed_maximising_w(k_r: float) -> float:
    """W of :data:`SPEED_MAXIMISING_W` interpolated linearly in K_r (held constant outside)."""
    keys = np.array(sorted(SPEED_MAXIMISING_W))
    values = np.array([SPEED_MAXIMISING_W[k] for k in keys])
    return float(np.interp(k_r, keys, values))


def _require_direction(direction: int) -> int:
    if direction not in (1, -1):
        raise ValueError(f"direction={direction!r} must be +1 (counter-clockwise) or -1")
    return int(direction)


# ------------------------------------------------------------------------------------ base class
class GuardianPolicy:
    """Base class: switching (5.9) between a swarming force and the pursuit law (5.5).

    Subclasses implement :meth:`_swarm` (the swarming force in m/s², before saturation) and may
    keep per-guardian memory in the dict returned by :meth:`_new_memory`, which is built at the
    first call after :meth:`reset` from that call's observations (so it has their leading shape).

    Parameters: ``c`` and ``b`` are the pursuit gains of (5.5); ``c=None`` takes the bound
    config's ``certificate_gain`` (must satisfy (5.3) for Prop. 5.2), ``b=None`` takes
    2·PURSUIT_DAMPING_RATIO·√c.
    """

    def __init__(self, *, c: float | None = None, b: float | None = None):
        self._c = None if c is None else require_positive("c", c)
        self._b = None if b is None else require_positive("b", b)
        self.config: GuardiansConfig | None = None
        self.rng = np.random.default_rng()
        self._memory: dict[str, Any] | None = None
        self._lead: tuple[int, ...] | None = None

    # ---------------------------------------------------------------------------- interface
    def bind(self, config: GuardiansConfig) -> GuardianPolicy:
        """Store the environment parameters the policy needs; clears the memory."""
        self.config = config
        self.accel_limit = float(config.accel_limit)
        self.rho_s = float(config.rho_s)
        self.rho_p = float(config.rho_p)
        self.dt = float(config.dt)
        self.alert = bool(config.alert)
        self.c = float(config.certificate_gain) if self._c is None else self._c
        self.b = 2.0 * PURSUIT_DAMPING_RATIO * math.sqrt(self.c) if self._b is None else self._b
        self._on_bind(config)
        self._memory, self._lead = None, None
        return self

    def reset(self, seed: int | None = None) -> GuardianPolicy:
        """Clear the memory and re-seed the RNG with ``np.random.default_rng(seed)``."""
        self.rng = np.random.default_rng(seed)
        self._memory, self._lead = None, None
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised actions (..., 2) or (..., 3) for observations (..., 4 + 7K)."""
        acc, alerted = self.command(obs)
        return self.to_action(acc, alerted)

    def command(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The commanded acceleration (..., 2) in m/s² (‖a‖ ≤ ū_P) and the alert bits (...)."""
        view = self._view(obs)
        locked, r_rel, v_rel = self.target(view)
        acc = saturate_norm(self._swarm(view, self._memory), self.accel_limit)  # (5.19)
        if locked.any():  # (5.9): λ_P = 1 -> (5.5) with β* of (A.3)
            acc[locked] = analysis.pursuit_force(r_rel[locked], v_rel[locked], self.c, self.b,
                                                 self.accel_limit)
        alerted = self._alerted(view, locked, self._memory)
        return acc, alerted

    def to_action(self, acc: np.ndarray, alerted: np.ndarray) -> np.ndarray:
        """a / ū_P (norm ≤ 1), with the ±1 alert entry appended when the channel is on."""
        self._require_bound()
        action = saturate_norm(np.asarray(acc, dtype=float) / self.accel_limit, 1.0)
        if self.alert:
            bit = np.where(np.asarray(alerted, bool), 1.0, -1.0)
            action = np.concatenate([action, bit[..., None]], axis=-1)
        return action

    @staticmethod
    def target(view: GuardianObservation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(locked (...), r_T/P (..., 2), v_T/P (..., 2)) of the nearest flagged slot (zeros if
        none is flagged)."""
        flagged = (view.intruder > 0.5) & (view.mask > 0.5)
        locked = flagged.any(axis=-1)
        if view.rel_pos.shape[-2] == 0:
            zeros = np.zeros(locked.shape + (2,))
            return locked, zeros, zeros.copy()
        dist = np.where(flagged, norm(view.rel_pos), np.inf)
        idx = np.argmin(dist, axis=-1)[..., None, None]
        r_rel = np.take_along_axis(view.rel_pos, idx, axis=-2)[..., 0, :]
        v_rel = np.take_along_axis(view.rel_vel, idx, axis=-2)[..., 0, :]
        return locked, r_rel, v_rel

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
        view = unpack(obs)
        lead = obs.shape[:-1]
        if self._memory is None:
            self._memory, self._lead = self._new_memory(view), lead
        elif lead != self._lead:
            raise ValueError(f"{type(self).__name__}: observations shaped {obs.shape} after "
                             f"{self._lead + obs.shape[-1:]} without reset(); call reset() first")
        return view

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


# ------------------------------------------------------------------------------------- strategies
class Static(GuardianPolicy):
    """Static guardians (§5.2.1): hold the starting position with a saturated PD law.

    The home position is the own position at the first call after :meth:`reset` (by default the
    environment starts the guardians at rest on a uniform ring of radius ρ_p, the formation of
    Fig. 5.1). Swarming force a = −k_p (r − r_home) − k_d v, saturated (5.19); pursuit (5.5)
    while locked, then back home. Defaults k_p = 4 s⁻², k_d = 4 s⁻¹ (critically damped,
    ω = 2 rad/s). Prop. 5.1: such a guardian never captures when Γ < 1.
    """

    def __init__(self, *, k_p: float = 4.0, k_d: float = 4.0, c: float | None = None,
                 b: float | None = None):
        super().__init__(c=c, b=b)
        self.k_p = require_nonnegative("k_p", k_p)
        self.k_d = require_nonnegative("k_d", k_d)

    def _new_memory(self, view):
        return {"home": np.array(view.own_pos, dtype=float)}

    def _swarm(self, view, memory):
        return -self.k_p * (view.own_pos - memory["home"]) - self.k_d * view.own_vel


class Orbiting(GuardianPolicy):
    """Orbiting guardians (§5.3.1): the saturated central force (5.10) with a large k_c.

    Under a = −ū_P r̂ alone, the energy E = ½v² + U(ρ) (5.11) and the angular momentum
    L = r × v are conserved and the orbit is fixed by its pericentre distance R_min and speed
    v_max there (Fig. 5.4-a), R_min ∈ [0, v_max²/ū_P]. Give either ``r_min`` and ``v_max`` (m,
    m/s) or ``eps_orb`` and ``omega_orb`` of (5.12)–(5.13) (converted with
    :func:`mozzie_envs.analysis.orbit_from_parameters` and the text's U = ū_P ρ); default
    ε_orb = ω_orb = 1, the circle whose energy is the baseline E_0 = E(v_T − v0, ρ_p).

    A policy cannot choose its initial conditions, so it steers into the orbit of energy
    E* = ½v_max² + U(R_min) and angular momentum L* = ±R_min v_max (``direction`` +1:
    counter-clockwise) by tracking that orbit's velocity at the current radius ρ:
    v* = v_r* r̂ + v_t* t̂ with v_t* = L*/ρ (capped at v_max) and
    v_r* = sign(v_r) √max(0, 2(E* − U(ρ)) − v_t*²), so any state with v = v* inside the band
    [R_min, R_max] has exactly (E*, L*) (outside it, the nearest admissible velocity: no radial
    part). The law is a = sat(F_cent + k_v (v* − v)) (5.19): on the orbit v = v* and it is the
    pure central force. Shaping E and L directly (gradient steering) converged much more slowly
    near circular orbits, where the central force alone needs all of ū_P. F_cent is (5.10)
    evaluated at the mid-step position r + v dt/2: with zero-order-hold steps, −ū_P r̂ at the
    step's start makes E and L drift (dE/dt ≈ ½ dt ū_P v_t²/ρ, dL/dt ≈ ½ dt ū_P v_t, with v_t
    the tangential speed), the midpoint direction cancels that to O(dt²) and tends to (5.10)
    as dt → 0.
    U is Remark 5.1's potential for the finite k_c (so E is exactly conserved by (5.10)); outside
    the core ρ < ū_P/k_c it differs from ū_P ρ by a constant, which cancels in E − E*.
    :meth:`guardian_init` gives initial states exactly on the orbit. Defaults: k_c = 100 s⁻²,
    k_v = ``steer_gain`` = 4 s⁻¹ (from the default ring at rest: E, L within 1 % in ≈ 2–3 s).
    """

    def __init__(self, *, r_min: float | None = None, v_max: float | None = None,
                 eps_orb: float | None = None, omega_orb: float | None = None,
                 k_c: float = 100.0, steer_gain: float = 4.0, direction: int = 1,
                 c: float | None = None, b: float | None = None):
        super().__init__(c=c, b=b)
        physical = (r_min is not None, v_max is not None)
        shape = (eps_orb is not None, omega_orb is not None)
        if any(physical) and any(shape):
            raise ValueError("give either (r_min, v_max) or (eps_orb, omega_orb), not both")
        if any(physical) and not all(physical):
            raise ValueError("give both r_min and v_max")
        if any(shape) and not all(shape):
            raise ValueError("give both eps_orb and omega_orb")
        if not any(physical) and not any(shape):
            eps_orb, omega_orb = 1.0, 1.0
        self._r_min = None if r_min is None else require_nonnegative("r_min", r_min)
        self._v_max = None if v_max is None else require_positive("v_max", v_max)
        self.eps_orb = None if eps_orb is None else require_positive("eps_orb", eps_orb)
        self.omega_orb = omega_orb
        if omega_orb is not None and not 0.0 <= float(omega_orb) <= 1.0:
            raise ValueError(f"omega_orb={omega_orb!r} must be in [0, 1]")
        self.k_c = require_positive("k_c", k_c)
        self.steer_gain = require_nonnegative("steer_gain", steer_gain)
        self.direction = _require_direction(direction)

    def _on_bind(self, config):
        u = self.accel_limit
        if self.eps_orb is not None:
            v_max, r_min = analysis.orbit_from_parameters(
                self.eps_orb, float(self.omega_orb), config.gamma, config.alpha, u,
                config.intruder_speed)
            self.v_max, self.r_min = float(v_max), float(r_min)
        else:
            self.v_max, self.r_min = self._v_max, self._r_min
        if self.v_max <= 0:
            raise ValueError(f"the orbit's v_max={self.v_max} must be > 0")
        if self.r_min > self.v_max**2 / u * (1 + 1e-9):
            raise ValueError(f"r_min={self.r_min} exceeds v_max²/ū_P={self.v_max**2 / u}: the "
                             "point would be an apocentre, not a pericentre (Fig. 5.4-a)")
        self.r_min = min(self.r_min, self.v_max**2 / u)
        self.target_energy = float(analysis.orbit_energy(self.v_max, self.r_min, u, self.k_c))
        self.target_momentum = self.direction * self.r_min * self.v_max

    def energy(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """E = ½‖v‖² + U(‖r‖) (5.11) with Remark 5.1's U for this k_c."""
        self._require_bound()
        return np.asarray(analysis.orbit_energy(norm(vel), norm(pos), self.accel_limit,
                                                self.k_c))

    @staticmethod
    def momentum(pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """Angular momentum L = r × v (per unit mass)."""
        return cross(pos, vel)

    def central_force(self, pos: np.ndarray, vel: np.ndarray | None = None) -> np.ndarray:
        """(5.10): −k_c r, saturated to ū_P keeping its direction; with ``vel``, evaluated at the
        mid-step position r + v dt/2 (see the class docstring)."""
        pos = np.asarray(pos, dtype=float)
        if vel is not None:
            pos = pos + 0.5 * self.dt * np.asarray(vel, dtype=float)
        return saturate_norm(-self.k_c * pos, self.accel_limit)

    def desired_velocity(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """v* (..., 2): the target orbit's velocity at the current radius (class docstring)."""
        pos, vel = np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)
        rho = norm(pos)
        r_hat = np.where((rho > 1e-9)[..., None], unit(pos), unit(vel))  # at O: along v
        v_r = np.einsum("...i,...i->...", vel, r_hat)
        v_t = np.sign(self.target_momentum) * np.minimum(
            abs(self.target_momentum) / np.maximum(rho, 1e-12), self.v_max)
        room = 2.0 * (self.target_energy - analysis.potential(rho, self.accel_limit, self.k_c))
        v_r = np.where(v_r >= 0.0, 1.0, -1.0) * np.sqrt(np.maximum(room - v_t**2, 0.0))
        return v_r[..., None] * r_hat + v_t[..., None] * perp(r_hat)

    def _swarm(self, view, memory):
        pos, vel = view.own_pos, view.own_vel
        steer = self.steer_gain * (self.desired_velocity(pos, vel) - vel)
        return self.central_force(pos, vel) + steer

    # ---------------------------------------------------------------------- initial states
    def orbit_states(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities (n, 2) on the orbit, spread in phase.

        Guardian i is the pericentre state [R_min, 0], [0, ±v_max] advanced along the pure
        central-force orbit (5.10) by i/n of its radial period (pericentre to pericentre) and
        rotated about O by 2πi/n; rotation keeps E and L, so every state is on the orbit. A
        circular orbit needs no time shift. The orbit is integrated with velocity Verlet.
        """
        self._require_bound()
        u, v, r0 = self.accel_limit, self.v_max, self.r_min
        circular = r0 >= v**2 / u * (1 - 1e-9)
        states = np.zeros((n, 4))
        if circular or n == 1:
            base = np.tile([r0, 0.0, 0.0, self.direction * v], (n, 1))
        else:
            base = self._states_along_orbit(n)
        angle = 2 * np.pi * np.arange(n) / n
        cos, sin = np.cos(angle)[:, None], np.sin(angle)[:, None]
        for k in (0, 2):
            x, y = base[:, k:k + 1], base[:, k + 1:k + 2]
            states[:, k:k + 1], states[:, k + 1:k + 2] = cos * x - sin * y, sin * x + cos * y
        return states[:, :2], states[:, 2:]

    def _states_along_orbit(self, n: int) -> np.ndarray:
        u, v, r0, kc = self.accel_limit, self.v_max, self.r_min, self.k_c
        period_guess = 4 * v / u + 2 * np.pi * max(r0, 1e-9) / v
        steps = 40000
        h = 2 * period_guess / steps

        def accel(x: float, y: float) -> tuple[float, float]:
            rho = math.hypot(x, y)
            scale = kc if kc * rho <= u else u / rho
            return -scale * x, -scale * y

        x, y, vx, vy = r0, 0.0, 0.0, self.direction * v
        ax, ay = accel(x, y)
        record = [(x, y, vx, vy)]
        radial_prev = 0.0
        inward_seen = False
        for _ in range(steps):
            vx += 0.5 * h * ax
            vy += 0.5 * h * ay
            x += h * vx
            y += h * vy
            ax, ay = accel(x, y)
            vx += 0.5 * h * ax
            vy += 0.5 * h * ay
            record.append((x, y, vx, vy))
            radial = x * vx + y * vy
            if radial < 0:
                inward_seen = True
            elif inward_seen and radial_prev < 0 <= radial:
                break  # back at a pericentre: one radial period
            radial_prev = radial
        path = np.array(record)
        index = np.round(np.arange(n) * (len(path) - 1) / n).astype(int)
        return path[index]

    @classmethod
    def guardian_init(cls, config: GuardiansConfig, **kwargs: Any) -> GuardianInit:
        """A ``guardian_init`` for ``config`` that starts its N_P guardians exactly on the orbit
        of ``Orbiting(**kwargs)``, spread in phase (see :meth:`orbit_states`)."""
        policy = cls(**kwargs).bind(config)
        pos, vel = policy.orbit_states(config.n_guardians)
        return GuardianInit(positions=pos, velocities=vel)


class Circling(GuardianPolicy):
    """Circling guardians (Cor. 5.2, Appendix A.2): uniform circular motion about O.

    Radius R = ``radius`` (default ρ_p, as in A.2) and speed V = ``speed`` (default v_P of (A.7),
    :func:`mozzie_envs.analysis.circling_speed`, capped at √(ū_P R) if a smaller radius is set),
    all in the same ``direction`` (+1: counter-clockwise). Tracking law in polar coordinates
    (ρ, with v_r = v·r̂ and v_t = v·t̂, t̂ = ±ẑ × r̂), feedback-linearised:
    a_r = −v_t²/ρ − k_r (ρ − R) − k_dr v_r (centripetal feed-forward + radial PD),
    a_t = v_r v_t/ρ + k_v (V − v_t) (speed correction), then saturated (5.19); ρ is floored at
    R/10 inside the divisions. (a_r, a_t) are computed in the frame at r but applied in the frame
    at the mid-step position r + v dt/2, which cancels the O(dt) speed and radius offsets that a
    zero-order hold of the centripetal term causes (with it: within ~1e-4 m of R and ~1e-5 m/s of
    V after ≈ 5 s from rest at ρ_p). Defaults k_r = 4 s⁻², k_dr = 4 s⁻¹, k_v = 2 s⁻¹. At the default
    speed V = √(ū_P ρ_p) (nominal parameters) the circle needs all of ū_P: the saturated law still
    has its only circular equilibrium at (R, V). :meth:`guardian_init` puts N_P guardians on it.
    """

    def __init__(self, *, radius: float | None = None, speed: float | None = None,
                 direction: int = 1, k_r: float = 4.0, k_dr: float = 4.0, k_v: float = 2.0,
                 c: float | None = None, b: float | None = None):
        super().__init__(c=c, b=b)
        self._radius = None if radius is None else require_positive("radius", radius)
        self._speed = None if speed is None else require_nonnegative("speed", speed)
        self.direction = _require_direction(direction)
        self.k_r = require_nonnegative("k_r", k_r)
        self.k_dr = require_nonnegative("k_dr", k_dr)
        self.k_v = require_nonnegative("k_v", k_v)

    def _on_bind(self, config):
        self.radius = self.rho_p if self._radius is None else self._radius
        if self._speed is None:
            v_p = float(analysis.circling_speed(config.gamma, config.alpha, config.intruder_speed))
            self.speed = min(v_p, math.sqrt(self.accel_limit * self.radius))
        else:
            self.speed = self._speed

    def _swarm(self, view, memory):
        pos, vel = view.own_pos, view.own_vel
        rho = norm(pos)
        r_hat, t_hat = self._frame(pos)
        v_r = np.einsum("...i,...i->...", vel, r_hat)
        v_t = np.einsum("...i,...i->...", vel, t_hat)
        rho_f = np.maximum(rho, 0.1 * self.radius)
        a_r = -v_t**2 / rho_f - self.k_r * (rho - self.radius) - self.k_dr * v_r
        a_t = v_r * v_t / rho_f + self.k_v * (self.speed - v_t)
        r_mid, t_mid = self._frame(pos + 0.5 * self.dt * vel)  # applied in the mid-step frame
        return a_r[..., None] * r_mid + a_t[..., None] * t_mid

    def _frame(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r̂, t̂) at ``pos``, t̂ = ±ẑ × r̂ in the circling direction (r̂ = x̂ at O)."""
        r_hat = np.where((norm(pos) > 0)[..., None], unit(pos), np.array([1.0, 0.0]))
        return r_hat, self.direction * perp(r_hat)

    @classmethod
    def guardian_init(cls, config: GuardiansConfig, **kwargs: Any) -> GuardianInit:
        """N_P guardians uniformly spaced on the circle, moving tangentially at its speed."""
        policy = cls(**kwargs).bind(config)
        n = config.n_guardians
        angle = 2 * np.pi * np.arange(n) / n
        r_hat = np.stack([np.cos(angle), np.sin(angle)], -1)
        return GuardianInit(positions=policy.radius * r_hat,
                            velocities=policy.direction * policy.speed * perp(r_hat))


class RandomSwarming(GuardianPolicy):
    """Random swarming (§5.3.2): F = F_cent + F_spac + F_rand (5.14), saturated (5.19).

    * (5.15) F_cent = −k_c r − b_c v;
    * (5.16) F_spac = −k_s Σ_{j: ‖r_i/j‖ ≤ ρ_0} (1 − x_0/‖r_i/j‖) r_i/j − b_s Σ_j v_i/j, with the
      b_s term inside the sum (MODEL.md), r_i/j = −``rel_pos``, v_i/j = −``rel_vel``, over the
      perceived slots (an unrecognised intruder looks like a guardian and is included);
    * (5.17) F_rand = K_r ū_P [cos θ_i, sin θ_i], (5.18) θ_i Brownian: θ uniform at the first
      call after reset, then θ += W √dt N(0, 1) each call, W in rad/√s (MODEL.md's
      continuous-time reading of Table 5.3's W = 0.13 per 0.01 s step ≈ 1.3 rad/√s).

    Table 5.3 defaults: k_c = 1, b_c = 0.5, ρ_0 = ρ_s, k_s = 4, x_0 = ρ_s, b_s = 0, K_r = 0.5;
    ``w="speed-maximising"`` interpolates :data:`SPEED_MAXIMISING_W` in K_r, or give a number.
    With x_0 = ρ_0 the spacing term is purely repulsive within ρ_s.
    """

    def __init__(self, *, k_r: float = 0.5, w: float | str = "speed-maximising",
                 k_c: float = 1.0, b_c: float = 0.5, rho_0: float | None = None,
                 k_s: float = 4.0, x_0: float | None = None, b_s: float = 0.0,
                 c: float | None = None, b: float | None = None):
        super().__init__(c=c, b=b)
        self.k_r = require_nonnegative("k_r", k_r)
        if isinstance(w, str):
            if w != "speed-maximising":
                raise ValueError(f"w={w!r} must be a number or 'speed-maximising'")
        else:
            w = require_nonnegative("w", w)
        self._w = w
        self.k_c = require_nonnegative("k_c", k_c)
        self.b_c = require_nonnegative("b_c", b_c)
        self._rho_0 = None if rho_0 is None else require_positive("rho_0", rho_0)
        self.k_s = require_nonnegative("k_s", k_s)
        self._x_0 = None if x_0 is None else require_nonnegative("x_0", x_0)
        self.b_s = require_nonnegative("b_s", b_s)

    @property
    def w(self) -> float:
        """Noise intensity W (rad/√s) of (5.18)."""
        return speed_maximising_w(self.k_r) if isinstance(self._w, str) else self._w

    def _on_bind(self, config):
        self.rho_0 = self.rho_s if self._rho_0 is None else self._rho_0
        self.x_0 = self.rho_s if self._x_0 is None else self._x_0

    def _new_memory(self, view):
        lead = view.own_pos.shape[:-1]
        return {"theta": self.rng.uniform(0.0, 2 * np.pi, size=lead), "fresh": True}

    def _advance_heading(self, memory) -> np.ndarray:
        if memory["fresh"]:
            memory["fresh"] = False
        else:
            step = self.w * math.sqrt(self.dt)
            memory["theta"] = memory["theta"] + step * self.rng.standard_normal(
                memory["theta"].shape)
        return memory["theta"]

    def central(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """(5.15): −k_c r − b_c v."""
        return -self.k_c * pos - self.b_c * vel

    def spacing(self, view: GuardianObservation) -> np.ndarray:
        """(5.16), b_s inside the sum; (1 − x_0/d) r_i/j written as (d − x_0) r̂_i/j."""
        r_ij = -view.rel_pos
        dist = norm(r_ij)
        near = (view.mask > 0.5) & (dist <= self.rho_0)
        weight = np.where(near, dist - self.x_0, 0.0)[..., None]
        spring = -self.k_s * np.sum(weight * unit(r_ij), axis=-2)
        damping = self.b_s * np.sum(np.where(near[..., None], view.rel_vel, 0.0), axis=-2)
        return spring + damping

    def _swarm(self, view, memory):
        theta = self._advance_heading(memory)
        rand = self.k_r * self.accel_limit * np.stack([np.cos(theta), np.sin(theta)], -1)
        return self.central(view.own_pos, view.own_vel) + self.spacing(view) + rand


class Elongated(RandomSwarming):
    """Random swarming elongated toward an expected intrusion direction (§5.3.4).

    The central force (5.15) becomes R(ψ̂)ᵀ Λ(σ) R(ψ̂) (−k_c r − b_c v) (5.22), with R of (5.20)
    and Λ(σ) = diag(1/σ, σ) of (5.21): the spring is softened by σ along ψ̂ and stiffened across,
    so the swarm stretches along ψ̂. ``psi_hat`` (rad) defaults to π/4 and ``sigma`` (> 1) to 2;
    Fig. 5.10 used ψ̂ = π/4 with K_r = 0.3. The other parameters are :class:`RandomSwarming`'s.
    """

    def __init__(self, *, psi_hat: float = math.pi / 4, sigma: float = 2.0, **kwargs: Any):
        super().__init__(**kwargs)
        self.psi_hat = float(psi_hat)
        if not math.isfinite(self.psi_hat):
            raise ValueError(f"psi_hat={psi_hat!r} must be finite")
        self.sigma = float(sigma)
        if not (math.isfinite(self.sigma) and self.sigma > 1.0):
            raise ValueError(f"sigma={sigma!r} must be > 1 (5.21)")
        cos, sin = math.cos(self.psi_hat), math.sin(self.psi_hat)
        rot = np.array([[cos, sin], [-sin, cos]])  # (5.20)
        self.shaping = rot.T @ np.diag([1.0 / self.sigma, self.sigma]) @ rot

    def central(self, pos, vel):
        return super().central(pos, vel) @ self.shaping.T  # (5.22)


class VelocityAlignment(RandomSwarming):
    """Velocity alignment with a one-bit alert (§5.3.5) on top of random swarming.

    A swarming guardian whose slots show an alerted neighbour (5.23) is in the velocity-alignment
    phase and adds F_align = b_a Σ_{alerted j} v_j/i (5.24), v_j/i = ``rel_vel``, before the
    saturation (5.19); it leaves that phase when no alerted neighbour is seen, or pursues when it
    has the intruder locked. Its alert bit is raised while pursuing or aligning (the set
    S^(alert)). Directional filtering (5.29)–(5.30) is done by the environment's channel
    (config ``phi1``/``phi2``, read as cones per MODEL.md), not here; so is the range.
    Defaults: b_a = 5 s⁻¹ (one neighbour 1 m/s off already asks for 5 m/s² > ū_P = 2.7, so it
    dominates (5.24) over the other terms, and b_a·dt·(K−1) < 2 keeps the discrete consensus
    stable at dt = 0.02 s); K_r = 0, the crystallised formation that §5.3.5 finds best.

    As printed, aligning guardians relay the alert to each other, so a connected group stays
    alerted for ever once alerted. ``relay_timeout`` (s, default None: as printed) stops a
    guardian from raising its bit after it has been aligning for that long (it still aligns).
    """

    def __init__(self, *, b_a: float = 5.0, k_r: float = 0.0, relay_timeout: float | None = None,
                 **kwargs: Any):
        super().__init__(k_r=k_r, **kwargs)
        self.b_a = require_nonnegative("b_a", b_a)
        self.relay_timeout = (None if relay_timeout is None
                              else require_nonnegative("relay_timeout", relay_timeout))

    def _new_memory(self, view):
        memory = super()._new_memory(view)
        memory["aligning"] = np.zeros(view.own_pos.shape[:-1], bool)
        memory["align_time"] = np.zeros(view.own_pos.shape[:-1])
        return memory

    def _swarm(self, view, memory):
        alerted = (view.alert > 0.5) & (view.mask > 0.5)
        aligning = alerted.any(axis=-1)  # (5.23); pursuit overrides it in command()
        elapsed = np.where(memory["aligning"], memory["align_time"] + self.dt, 0.0)
        memory["align_time"] = np.where(aligning, elapsed, 0.0)  # time since it began aligning
        memory["aligning"] = aligning
        align = self.b_a * np.sum(np.where(alerted[..., None], view.rel_vel, 0.0), axis=-2)
        return super()._swarm(view, memory) + align  # (5.24)

    def _alerted(self, view, locked, memory):
        relaying = memory["aligning"]
        if self.relay_timeout is not None:
            relaying = relaying & (memory["align_time"] <= self.relay_timeout + 1e-9)
        return locked | relaying


# -------------------------------------------------------------------------------------- wrapper
class DisturbanceObserver(GuardianPolicy):
    """Adaptive disturbance observer (§5.4.2, (5.25)–(5.27)) around any guardian policy.

    With the wrapped command u: u′ = u − d̂ (5.25), d̂ = z + k_O v (5.26), z integrated with dt
    (forward Euler). Reading of (5.27): with a = sat(u′) + d, ż = −k_O(sat(u′) + d̂) gives
    d/dt d̂ = k_O (d − d̂); as printed (u_des in place of the command sent) it would not converge.
    With ``compensate_latency`` (default) the command in (5.27) is the one applied now, i.e. sent
    ``config.delay`` steps ago (zeros before), so the estimate stays exact under latency; in
    discrete time d̂ then converges as (1 − k_O dt)^k. Default k_O = 5 s⁻¹ (time constant 0.2 s,
    k_O dt = 0.1 at dt = 0.02 s). The alert bit passes through; bind/reset are delegated.
    """

    def __init__(self, policy: GuardianPolicy, k_o: float = 5.0, compensate_latency: bool = True):
        super().__init__()
        if not isinstance(policy, GuardianPolicy):
            raise TypeError(f"policy={policy!r} must be a GuardianPolicy")
        self.policy = policy
        self.k_o = require_positive("k_o", k_o)
        self.compensate_latency = bool(compensate_latency)

    def bind(self, config):
        self.policy.bind(config)
        super().bind(config)
        self.delay = config.delay if self.compensate_latency else 0
        return self

    def reset(self, seed=None):
        self.policy.reset(seed)
        super().reset(seed)
        return self

    @property
    def disturbance_estimate(self) -> np.ndarray | None:
        """d̂ of the last call (..., 2), None before the first call after reset."""
        return None if self._memory is None else self._memory["d_hat"]

    def _new_memory(self, view):
        vel = np.array(view.own_vel, dtype=float)
        return {"z": -self.k_o * vel, "fresh": True, "applied": np.zeros_like(vel),
                "d_hat": np.zeros_like(vel),
                "buffer": LatencyBuffer(self.delay, vel.shape)}

    def command(self, obs):
        acc, alerted = self.policy.command(obs)
        view = self._view(obs)
        m = self._memory
        if m["fresh"]:
            m["fresh"] = False
        else:  # (5.27), read with the applied command
            m["z"] = m["z"] - self.dt * self.k_o * (m["applied"] + m["d_hat"])
        d_hat = m["z"] + self.k_o * view.own_vel  # (5.26)
        sent = saturate_norm(acc - d_hat, self.accel_limit)  # (5.25), then (5.19)
        m["applied"] = m["buffer"].push(sent)
        m["d_hat"] = d_hat
        return sent, alerted

    def __repr__(self) -> str:
        return f"DisturbanceObserver({self.policy!r}, k_o={self.k_o})"


#: The scripted strategies by name (each constructible with its defaults).
GUARDIAN_POLICIES: dict[str, type[GuardianPolicy]] = {
    "Static": Static,
    "Orbiting": Orbiting,
    "Circling": Circling,
    "RandomSwarming": RandomSwarming,
    "Elongated": Elongated,
    "VelocityAlignment": VelocityAlignment,
}
