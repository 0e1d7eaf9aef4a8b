"""Deterministic guardian strategies: static ring (§5.2.1), orbiting (5.10)–(5.13) and
circling (Cor. 5.2, App. A.2)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mozzie_baselines.guardians.base import GuardianPolicy, require_direction
from mozzie_envs import analysis
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.validation import require_nonnegative, require_positive, require_range
from mozzie_envs.core.vectors import cross, norm, perp, unit
from mozzie_envs.guardians.config import GuardianInit, GuardiansConfig


class Static(GuardianPolicy):
    """Static guardians (§5.2.1): hold the starting position with a saturated PD law.

    The home position is the own position at the first call after :meth:`reset` (with
    ``initial_layout="ring"`` the environment starts the guardians at rest on a uniform ring of
    radius ρ_p, the formation of Fig. 5.1). Swarming force a = −k_p (r − r_home) − k_d v,
    saturated (5.19); pursuit (5.5) while locked, then back home. Defaults k_p = 4 s⁻²,
    k_d = 4 s⁻¹ (critically damped, ω = 2 rad/s). Prop. 5.1: such a guardian never captures
    when Γ < 1.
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
        self.omega_orb = None if omega_orb is None else require_range("omega_orb", omega_orb,
                                                                      0.0, 1.0)
        self.k_c = require_positive("k_c", k_c)
        self.steer_gain = require_nonnegative("steer_gain", steer_gain)
        self.direction = require_direction(direction)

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
        self.direction = require_direction(direction)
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
