"""A model-based reference pursuer: receding-horizon optimal control of the task's own return.

Not bio-inspired, and not in the text: it is the yardstick the laws of Chapter 4 are measured
against. Every step the :class:`Replanner` solves, from the observation alone, the finite-horizon
problem of the environment's reward (``mozzie_envs.pursuit.batch``) under the assumption that the
target keeps its current velocity, and applies the first command (receding horizon).

The plan's model is the environment's exactly: planar unit-mass particles integrated under a
zero-order hold over dt (A1), the pursuer's command u_j constant over step j. Per axis of the
current LOS frame (fixed for the plan) the relative state z = (d, v) (target minus pursuer) obeys

    d_{j+1} = d_j + v_j dt − ½ u_j dt²,   v_{j+1} = v_j − u_j dt,

and a plan that meets the target at step K (‖d_K‖ ≤ ρ, the close encounter r < r0 of (A4)) costs

    C_K = Σ_{j<K} (w_r r_j² + w_E ‖u_j‖²) dt

(the range cost J of Fig. 4.7 and the energy E of §4.2.4, weighted as in the reward); the plan
of a task with a capture bonus maximises bonus − C_K over K. For a fixed K this is a convex
quadratic programme with one ball constraint. Its solution is closed-form (see
:func:`intercept_tables`): with J0_K(z) = zᵀP_K z the optimum without the terminal constraint,
e_K = m_K·z its terminal miss and s_K its reach (the miss a unit of extra cost buys),

    C_K = J0_K + (‖e_K‖ − ρ)₊² / s_K,   u_0 = L_K z + h_K (1 − ρ/‖e_K‖)₊ e_K / s_K,

so the whole scan over capture steps is a few array operations per environment.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.validation import (
    require,
    require_bool,
    require_nonnegative,
    require_positive,
)
from mozzie_envs.pursuit import OBS_DIM
from mozzie_envs.pursuit.config import PursuitConfig


@dataclass(frozen=True)
class InterceptTables:
    """The closed-form solution of the constant-velocity plan for every horizon K = 0 … H.

    Row K holds: ``value`` P_K (2, 2), ``gain`` L_K (2,), ``miss`` m_K (2,), ``reach`` s_K and
    ``correction`` h_K (see the module docstring); row 0 is unused (a plan has K ≥ 1).
    """

    value: np.ndarray
    gain: np.ndarray
    miss: np.ndarray
    reach: np.ndarray
    correction: np.ndarray


def double_integrator(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold transition F and input column Γ of one axis of (A1) over dt."""
    return np.array([[1.0, dt], [0.0, 1.0]]), np.array([0.5 * dt * dt, dt])


@functools.lru_cache(maxsize=16)
def intercept_tables(dt: float, energy_weight: float, range_weight: float,
                     steps: int) -> InterceptTables:
    """Riccati recursion, in steps to go n = 1 … ``steps``, of the free-terminal plan.

    Stage cost q d² + r u² with q = w_r dt, r = w_E dt; the relative input is −u. With P_0 = 0:
    σ_n = r + ΓᵀP_{n−1}Γ, L_n = ΓᵀP_{n−1}F/σ_n, P_n = E + FᵀP_{n−1}F − σ_n L_nᵀL_n, E = diag(q, 0).
    The free plan's terminal state is M_K z with M_K = C_1 ⋯ C_K, C_n = F − ΓL_n, so m_K is the
    first row of M_K. The reach s_K = gᵀA⁻¹g (A the plan's Hessian, g the terminal row) and
    h_K = (A⁻¹g)_0 come from the same recursion with the linear terminal cost 2 d_K:
    p_n = Fᵀ(p_{n−1} − P_{n−1}Γ Γᵀp_{n−1}/σ_n), s_n = s_{n−1} + (Γᵀp_{n−1})²/σ_n and
    h_n = Γᵀp_{n−1}/σ_n.
    """
    q, r = range_weight * dt, energy_weight * dt
    F, G = double_integrator(dt)
    value = np.zeros((steps + 1, 2, 2))
    gain = np.zeros((steps + 1, 2))
    miss = np.zeros((steps + 1, 2))
    reach = np.zeros(steps + 1)
    correction = np.zeros(steps + 1)
    E = np.diag([q, 0.0])
    value[0] = 0.0
    M = np.eye(2)
    p = np.array([1.0, 0.0])
    s = 0.0
    for n in range(1, steps + 1):
        P = value[n - 1]
        PG = P @ G
        sigma = r + G @ PG
        L = (PG @ F) / sigma
        value[n] = E + F.T @ P @ F - sigma * np.outer(L, L)
        gain[n] = L
        M = M @ (F - np.outer(G, L))
        miss[n] = M[0]
        Gp = G @ p
        correction[n] = Gp / sigma
        s += Gp * Gp / sigma
        reach[n] = s
        p = F.T @ (p - PG * (Gp / sigma))
    return InterceptTables(value, gain, miss, reach, correction)


#: Defaults chosen per task, on its validation episodes (seeds task.seed + VALIDATION_OFFSET + t),
#: by the kind of task: (horizon H in s, aim ρ in m, plan energy weight; None = the reward's).
#: Ideal sensing aims a little inside r0: aiming at r0 itself, the target's unmodelled
#: acceleration turns some last-moment encounters into near misses and long chases. Under
#: measurement error the filtered range is still uncertain by centimetres: aim deeper. Tracking
#: (no bonus, J = ∫r²dt the metric) plans the range cost with a light energy weight.
TASK_DEFAULTS = {
    "ideal": (5.0, 0.095, None),
    "noisy": (5.0, 0.085, None),
    "tracking": (4.0, None, 0.02),
}

#: The filter's white-noise intensity q_c (m²/s³) for the target's acceleration: a bounded
#: manoeuvre of amplitude A per axis correlated over τ has q_c ≈ 2A²τ; chosen on validation.
TARGET_NOISE = 0.1


class Replanner:
    """Receding-horizon optimal pursuit of the task's return, from the observation alone.

    Each step: estimate the relative state in the current LOS frame (d = (r, 0), v = (ṙ, rθ̇)
    from the measurement; under measurement error, from :class:`LosFilter`), assume the target
    keeps its velocity, solve the plan of the module docstring for every capture step
    K = 1 … H (the closed form), keep the best and apply its first command. Capture steps past
    the episode's end earn no bonus and are not candidates (the policy counts its steps since
    :meth:`reset`). In "tracking" episodes (no bonus) the plan is the free-terminal one of
    horizon H.

    Keywords (None: the per-task default of :data:`TASK_DEFAULTS`, else the bound
    configuration's value): ``horizon`` H (s), at most the episode's; ``aim`` ρ (m), the radius
    the plan aims within (≤ r0); ``energy_weight``, ``range_weight``, ``capture_reward``: the
    plan's objective (default the reward's); ``filter``: estimate the state with
    :class:`LosFilter` (default: when the sensor has error); ``target_noise``: the filter's
    intensity q_c of the target's (unknown) acceleration, as white noise (m²/s³, default
    :data:`TARGET_NOISE`). ``command_limit`` is the
    environment's (the action's scale), as for the other laws.

    The actuation limit ū_P (``accel_limit``) is never exceeded: commands are scaled down to it
    keeping their direction (the motor's own rule, §4.3.3), since the reward charges the
    commanded, not the applied, acceleration.

    Bound to a :class:`PursuitConfig` by :meth:`bind`
    (``mozzie_eval.benchmark.policies.make_policy`` does
    so); unbound, it plans for ``PursuitConfig()`` (pursuit-intercept's conditions).
    """

    def __init__(self, *, horizon: float | None = None, aim: float | None = None,
                 energy_weight: float | None = None, range_weight: float | None = None,
                 capture_reward: float | None = None, filter: bool | None = None,
                 target_noise: float | None = None, command_limit: float = 10.0):
        self.command_limit = require_positive("command_limit", command_limit)
        self._horizon = None if horizon is None else require_positive("horizon", horizon)
        self._aim = None if aim is None else require_positive("aim", aim)
        self._energy_weight = (None if energy_weight is None
                               else require_positive("energy_weight", energy_weight))
        self._range_weight = (None if range_weight is None
                              else require_nonnegative("range_weight", range_weight))
        self._capture_reward = (None if capture_reward is None
                                else require_nonnegative("capture_reward", capture_reward))
        self._filter = None if filter is None else require_bool("filter", filter)
        self._target_noise = (None if target_noise is None
                              else require_positive("target_noise", target_noise))
        self.steps_taken: np.ndarray | None = None
        self.estimator: LosFilter | None = None
        self.bind(PursuitConfig(command_limit=self.command_limit))

    # ---------------------------------------------------------------------------- interface
    def bind(self, config: PursuitConfig) -> Replanner:
        """Take the environment's parameters (dt, horizon, r0, ū_P, reward weights, sensor)
        and the per-task defaults; clears the memory."""
        require(config.delay == 0, "latency", config.latency,
                "be 0 for the Replanner (its plan has no actuation delay)")
        require(config.accel_limit is None or config.saturation == "norm", "saturation",
                config.saturation, "be 'norm' for the Replanner (its plan bounds ‖u‖)")
        noisy = not config.noise_model.is_zero
        kind = "tracking" if config.mode == "tracking" else ("noisy" if noisy else "ideal")
        horizon, aim, energy_weight = TASK_DEFAULTS[kind]
        self.config = config
        self.dt = float(config.dt)
        self.max_steps = int(config.max_steps)
        self.accel_limit = config.accel_limit
        self.capture = config.mode == "intercept"
        horizon = min(horizon if self._horizon is None else self._horizon, config.max_time)
        self.horizon_steps = max(1, int(round(horizon / self.dt)))
        r0 = config.capture_radius
        if self._aim is not None:
            require(self._aim <= r0, "aim", self._aim, f"be <= the capture radius r0 = {r0:g} m "
                    "(a plan aiming outside it never meets the target)")
        self.aim = self._aim if self._aim is not None else min(aim or r0, r0)
        require(self.aim > 0, "capture_radius", r0, "be > 0 for the Replanner (it aims within)")
        self.energy_weight = (self._energy_weight if self._energy_weight is not None
                              else energy_weight if energy_weight is not None
                              else config.energy_weight)
        require_positive("energy_weight", self.energy_weight)
        self.range_weight = (config.range_weight if self._range_weight is None
                             else self._range_weight)
        self.capture_reward = (config.capture_reward if self._capture_reward is None
                               else self._capture_reward)
        self.filtering = noisy if self._filter is None else self._filter
        self.target_noise = (TARGET_NOISE if self._target_noise is None
                             else self._target_noise)
        self.tables = intercept_tables(self.dt, float(self.energy_weight),
                                       float(self.range_weight), self.horizon_steps)
        self.reset()
        return self

    def reset(self, seed: int | None = None) -> Replanner:
        """Start new episodes: forget the step count and the filter (the plan itself is
        deterministic, so ``seed`` changes nothing)."""
        self.steps_taken = None
        self.estimator = None
        return self

    def reset_rows(self, mask: np.ndarray) -> Replanner:
        """Start new episodes for the rows where ``mask`` (the observations' leading shape) is
        True: their step count restarts and their filter starts afresh at the next call; the
        other rows keep theirs (a teacher stepped through autoresets, as DAgger's)."""
        mask = np.asarray(mask, dtype=bool).reshape(-1)
        if self.steps_taken is None:
            return self
        if mask.shape != self.steps_taken.shape:
            raise ValueError(f"Replanner: mask of {mask.size} rows must match the "
                             f"{self.steps_taken.size} rows it is stepping")
        self.steps_taken[mask] = 0
        if self.estimator is not None:
            self.estimator.restart(mask)
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised action u_P / command_limit (the environment clips and rescales)."""
        return self.acceleration(obs) / self.command_limit

    def acceleration(self, obs: np.ndarray) -> np.ndarray:
        """Pursuer acceleration u_P (m/s², LOS [μ_P, σ_P]) for observations (..., 5)."""
        obs = np.asarray(obs, dtype=float)
        if obs.shape[-1:] != (OBS_DIM,):
            raise ValueError(f"observations must end in {OBS_DIM} numbers "
                             f"[x1, x2, x3, vPr, vPt]; got shape {obs.shape}")
        lead = obs.shape[:-1]
        flat = obs.reshape(-1, OBS_DIM)
        n = flat.shape[0]
        if self.steps_taken is None or self.steps_taken.shape != (n,):
            self.steps_taken = np.zeros(n, dtype=np.int64)
            self.estimator = None
        if self.filtering:
            if self.estimator is None:
                self.estimator = LosFilter(self.config, n, self.target_noise)
            z = self.estimator.update(flat)
        else:
            z = np.zeros((n, 2, 2))
            z[:, 0, 0] = np.maximum(flat[:, 0], 0.0)
            z[:, 0, 1] = flat[:, 1]
            z[:, 1, 1] = flat[:, 2]
        u = saturate_norm(self._plan(z), self.accel_limit)
        if self.estimator is not None:
            self.estimator.commanded(np.clip(u, -self.command_limit, self.command_limit))
        self.steps_taken += 1
        return u.reshape(*lead, 2)

    # ---------------------------------------------------------------------------- the plan
    def _plan(self, z: np.ndarray) -> np.ndarray:
        """First command of the best plan for relative states z (n, axis [radial, normal],
        [position, velocity]) in the current LOS frame."""
        t = self.tables
        n = z.shape[0]
        if not self.capture:
            return np.einsum("i,bai->ba", t.gain[self.horizon_steps], z)
        K = np.arange(1, self.horizon_steps + 1)
        d, v = z[:, :, 0], z[:, :, 1]
        P, m = t.value[K], t.miss[K]
        dd = np.einsum("ba,ba->b", d, d)[:, None]
        dv = np.einsum("ba,ba->b", d, v)[:, None]
        vv = np.einsum("ba,ba->b", v, v)[:, None]
        free = P[:, 0, 0] * dd + 2.0 * P[:, 0, 1] * dv + P[:, 1, 1] * vv
        miss_r = m[:, 0] * d[:, :1] + m[:, 1] * v[:, :1]
        miss_t = m[:, 0] * d[:, 1:] + m[:, 1] * v[:, 1:]
        miss_norm = np.hypot(miss_r, miss_t)
        excess = np.maximum(miss_norm - self.aim, 0.0)
        cost = free + excess**2 / t.reach[K]
        # Capture after the episode's last step earns nothing: those plans are not candidates
        # (with none left, the plan of the remaining steps without the bonus).
        left = self.max_steps - self.steps_taken
        cost = np.where(K[None, :] > left[:, None], np.inf, cost)
        best = np.argmin(cost, axis=1)
        k = K[best]
        rows = np.arange(n)
        shrink = excess[rows, best] / np.maximum(miss_norm[rows, best], 1e-300) / t.reach[k]
        alpha = shrink[:, None] * np.stack([miss_r[rows, best], miss_t[rows, best]], axis=-1)
        u = np.einsum("bi,bai->ba", t.gain[k], z) + t.correction[k][:, None] * alpha
        over = left < 1
        if over.any():
            u[over] = 0.0
        return u


class LosFilter:
    """A Kalman filter of the relative state from the pursuer's observations (memory).

    The pursuer's own velocity is observed without error in the LOS frame, and it knows its own
    applied acceleration (its command, saturated by the motor's rule). Between two steps
    v_P,k+1 = v_P,k + u_k dt (A1), so comparing the velocity it predicts in the old frame with
    the one it observes in the new gives the frame's rotation Δθ exactly (when it moves): the LOS
    angle θ is known, relative to the first frame, without error. In that fixed frame the
    relative state X = (d, v) (target minus pursuer) follows the zero-order hold with the known
    input −u and a white target acceleration of intensity ``target_noise`` q_c (m²/s³) per
    axis, and the
    measurements are linear given θ: ê_r·d = r̃ − m1, ê_θ·d = 0 (exactly), ê_r·v = ṙ̃ − m2,
    ê_θ·v = (rθ̇)̃ − m3, with the sensor's means m and variances of Table 4.1 (its
    calibration, part of the configuration). Returns the estimate in the current LOS frame.
    """

    #: Variance given to the exact measurement ê_θ·d = 0 (m²), to keep S well conditioned.
    EXACT = 1e-10

    def __init__(self, config: PursuitConfig, num: int, target_noise: float):
        self.dt = float(config.dt)
        noise = config.noise_model
        self.mean = np.asarray(noise.mean, float)
        std = np.asarray(noise.std, float)
        self.R = np.diag([max(std[0] ** 2, self.EXACT), self.EXACT, max(std[1] ** 2, self.EXACT),
                          max(std[2] ** 2, self.EXACT)])
        dt = self.dt
        F1, G1 = double_integrator(dt)
        self.F = np.kron(F1, np.eye(2))  # X = (d_x, d_y, v_x, v_y)
        self.G = np.kron(G1[:, None], np.eye(2))  # (4, 2)
        # Continuous white acceleration of intensity q_c per axis over one step.
        block = np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
        self.Q = target_noise * np.kron(block, np.eye(2))
        self.num = num
        self.X: np.ndarray | None = None
        self.P: np.ndarray | None = None
        self.theta = np.zeros(num)
        self.own = np.zeros((num, 2))
        self.applied = np.zeros((num, 2))
        self.accel_limit = config.accel_limit
        self._restart: np.ndarray | None = None

    def restart(self, mask: np.ndarray) -> None:
        """Start the rows in ``mask`` afresh at the next :meth:`update` (a new episode)."""
        self._restart = mask.copy() if self._restart is None else self._restart | mask

    def commanded(self, u_los: np.ndarray) -> None:
        """Book the command just sent (LOS of this step), as the motor will apply it."""
        self.applied = saturate_norm(u_los, self.accel_limit)

    def update(self, obs: np.ndarray) -> np.ndarray:
        """Fold in observations (n, 5); the estimate z (n, 2, 2) in the current LOS frame."""
        y = obs[:, :3] - self.mean
        own = obs[:, 3:5]
        if self.X is None:
            self.X, self.P = self._initial(y)
        else:
            self._rotate(own, y)
            self._predict()
            self._correct(y)
            if self._restart is not None:  # new episodes: those rows start as at the first call
                rows, self._restart = self._restart, None
                X, P = self._initial(y)
                self.X[rows], self.P[rows], self.theta[rows] = X[rows], P[rows], 0.0
        self.own = own
        c, s = np.cos(self.theta), np.sin(self.theta)
        e_r, e_t = np.stack([c, s], -1), np.stack([-s, c], -1)
        d, v = self.X[:, :2], self.X[:, 2:]
        z = np.empty((self.num, 2, 2))
        z[:, 0, 0] = np.einsum("bi,bi->b", e_r, d)
        z[:, 1, 0] = np.einsum("bi,bi->b", e_t, d)
        z[:, 0, 1] = np.einsum("bi,bi->b", e_r, v)
        z[:, 1, 1] = np.einsum("bi,bi->b", e_t, v)
        return z

    def _initial(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state estimate and covariance of a first measurement y (n, 3)."""
        X = np.zeros((self.num, 4))
        X[:, 0] = y[:, 0]
        X[:, 2:] = y[:, 1:3]
        P = np.broadcast_to(self.R[[0, 1, 2, 3], [0, 1, 2, 3]] * np.eye(4),
                            (self.num, 4, 4)).copy()
        return X, P

    def _rotate(self, own: np.ndarray, y: np.ndarray) -> None:
        """Advance θ by the rotation that maps the predicted own velocity onto the observed."""
        predicted = self.own + self.applied * self.dt  # old LOS frame
        cross = predicted[:, 0] * own[:, 1] - predicted[:, 1] * own[:, 0]
        dot = np.einsum("bi,bi->b", predicted, own)
        # Components in the new frame are those of the old rotated by −Δθ.
        delta = -np.arctan2(cross, dot)
        moving = np.hypot(*predicted.T) > 1e-9
        rate = y[:, 2] / np.maximum(y[:, 0], 1e-3)  # θ̇ from the measurement, at rest
        self._applied_theta = self.theta.copy()
        self.theta = self.theta + np.where(moving, delta, rate * self.dt)

    def _predict(self) -> None:
        c, s = np.cos(self._applied_theta), np.sin(self._applied_theta)
        u = np.stack([c * self.applied[:, 0] - s * self.applied[:, 1],
                      s * self.applied[:, 0] + c * self.applied[:, 1]], -1)
        self.X = self.X @ self.F.T - u @ self.G.T
        self.P = self.F @ self.P @ self.F.T + self.Q

    def _correct(self, y: np.ndarray) -> None:
        c, s = np.cos(self.theta), np.sin(self.theta)
        H = np.zeros((self.num, 4, 4))
        H[:, 0, 0], H[:, 0, 1] = c, s
        H[:, 1, 0], H[:, 1, 1] = -s, c
        H[:, 2, 2], H[:, 2, 3] = c, s
        H[:, 3, 2], H[:, 3, 3] = -s, c
        meas = np.stack([y[:, 0], np.zeros(self.num), y[:, 1], y[:, 2]], -1)
        PHt = self.P @ H.transpose(0, 2, 1)
        S = H @ PHt + self.R
        gain = np.linalg.solve(S, PHt.transpose(0, 2, 1)).transpose(0, 2, 1)
        innovation = meas - np.einsum("bij,bj->bi", H, self.X)
        self.X = self.X + np.einsum("bij,bj->bi", gain, innovation)
        self.P = self.P - gain @ H @ self.P
        self.P = 0.5 * (self.P + self.P.transpose(0, 2, 1))
