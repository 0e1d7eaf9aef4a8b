"""The batched pursuit task: B independent pursuer–target pairs stepped in array operations.

Agent axis: index 0 is the pursuer, index 1 the target. The faces (PettingZoo, Gymnasium) add
names and spaces; this module holds all the physics, sensing and bookkeeping once.

Order of one step k → k+1 (time t = k·dt):
1. the pursuer's action is clipped to [−1, 1]², scaled by ``command_limit`` into an LOS-frame
   command [μ_P, σ_P] (taken in the LOS frame of step k), and turned inertial;
2. the command enters the latency buffer; the one commanded d steps ago is saturated by
   ``accel_limit`` and applied;
3. the target's acceleration comes from its scripted behaviour or its (clipped) action;
4. both particles are integrated exactly over dt (zero-order hold);
5. close encounter r < r0 is checked on the new state, metrics and rewards are booked, and the
   pursuer measures the new LOS state through its noise model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mozzie_envs.core.dynamics import integrate_zoh, saturate, saturate_norm
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.core.los import inertial_to_los, los_state, los_to_inertial
from mozzie_envs.core.streams import DEFAULT_CHUNK, ChunkedStream, env_generators
from mozzie_envs.core.validation import check_memory, require_int
from mozzie_envs.pursuit import targets
from mozzie_envs.pursuit.config import PursuitConfig

PURSUER, TARGET = 0, 1
OBS_DIM = 5
ACT_DIM = 2

#: Per-episode metric names (Table 4.2 and Fig. 4.7), from the commanded acceleration, with the
#: same quantities of the applied (delayed, saturated) acceleration under the ``_applied`` suffix.
COMMAND_METRICS = ("mu_max", "U_max", "E_mu", "E_sigma", "E_tot")
APPLIED_METRICS = tuple(f"{m}_applied" for m in COMMAND_METRICS)
METRICS = ("T_cap", "captured", "J") + COMMAND_METRICS + APPLIED_METRICS


@dataclass
class StepResult:
    """Arrays returned by a batched step or reset (agent axis: [pursuer, target])."""

    obs: np.ndarray  # (B, 2, OBS_DIM)
    reward: np.ndarray  # (B, 2)
    terminated: np.ndarray  # (B,) bool
    truncated: np.ndarray  # (B,) bool


def bytes_per_env(config: PursuitConfig) -> int:
    """A rough count of one environment's array bytes, to refuse what cannot fit: the latency
    buffer (d commands of 2 floats) and the random streams' chunks dominate; a few hundred
    bytes of state besides."""
    return 16 * config.delay + 16 * 3 * DEFAULT_CHUNK + 1024


class PursuitBatch:
    """B pursuit environments in arrays shaped (B, 2, 2): [env, agent, x/y]."""

    def __init__(self, config: PursuitConfig, num_envs: int):
        self.config = config
        self.num_envs = B = require_int("num_envs", num_envs, 1)
        check_memory(B * bytes_per_env(config),
                     f"num_envs={B} with latency={config.latency:g} s ({config.delay} steps)")
        self.pos = np.zeros((B, 2, 2))
        self.vel = np.zeros((B, 2, 2))
        self.steps = np.zeros(B, dtype=np.int64)
        self.state = np.zeros((B, 3))  # true LOS state x = [r, ṙ, rθ̇]
        self.measured = np.zeros((B, 3))  # what the pursuer measures
        self.e_r = np.zeros((B, 2))
        self.command = np.zeros((B, 2))  # last commanded u_P, LOS frame [μ, σ]
        self.applied = np.zeros((B, 2))  # last applied u_P, LOS frame
        self.target_accel = np.zeros((B, 2))  # last applied u_T, inertial
        self.metrics = {name: np.zeros(B) for name in METRICS}
        self._latency = LatencyBuffer(config.delay, (B, 2))
        noise = config.noise_model
        self._noise = None if noise.is_zero else ChunkedStream(B, (3,), "normal")
        self._maneuver_stream = None
        self._maneuver = None
        if config.target == "random":
            self._maneuver_stream = ChunkedStream(B, (3,), "uniform")
            self._maneuver = targets.RandomManeuver(
                B, config.target_accel_limit, config.maneuver_period, config.dt)
        self._init_rng: list[np.random.Generator | None] = [None] * B
        self._was_reset = False

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | Sequence[int | None] | None = None,
              envs: np.ndarray | None = None) -> np.ndarray:
        """Start new episodes in all environments, or in those where the mask ``envs`` is True.

        With an integer ``seed``, environment b is seeded with ``seed + b`` (Gymnasium's vector
        convention), so a batch equals single environments seeded ``seed, seed + 1, …``; a
        sequence gives one seed per environment (None: keep its stream). Without a seed, each
        environment continues its own streams (fresh entropy the first time).
        Returns the observations (B, 2, OBS_DIM).
        """
        mask = np.ones(self.num_envs, bool) if envs is None else np.asarray(envs, bool)
        idx = np.flatnonzero(mask)
        self._seed(seed, idx)
        self._draw_initial_states(idx)
        self.steps[idx] = 0
        for values in self.metrics.values():
            values[idx] = 0.0
        self.metrics["T_cap"][idx] = np.nan
        self.command[idx] = 0.0
        self.applied[idx] = 0.0
        self._latency.reset(mask)
        self._update_los(mask)
        self._was_reset = True
        return self.observations()

    def _seed(self, seed: int | Sequence[int | None] | None, idx: np.ndarray) -> None:
        seeded = [rng is not None for rng in self._init_rng]
        todo, (init, noise, maneuver) = env_generators(seed, idx, self.num_envs, seeded, 3)
        for b, rng in zip(todo, init, strict=True):
            self._init_rng[b] = rng
        if todo.size and self._noise is not None:
            self._noise.seed(noise, todo)
        if todo.size and self._maneuver_stream is not None:
            self._maneuver_stream.seed(maneuver, todo)

    def _draw_initial_states(self, idx: np.ndarray) -> None:
        cfg = self.config
        if cfg.initial_state is not None:
            self.pos[idx] = cfg.initial_state.positions
            self.vel[idx] = cfg.initial_state.velocities
        else:
            # Pursuer at rest at O (as in Fig. 4.6); target at a uniform range and bearing,
            # moving with a uniform heading and a speed uniform in [0, initial_target_speed].
            draws = np.array([self._init_rng[b].random(4) for b in idx]).reshape(-1, 4)
            lo, hi = cfg.initial_range
            rng_, bearing = lo + (hi - lo) * draws[:, 0], 2 * np.pi * draws[:, 1]
            speed, heading = cfg.initial_target_speed * draws[:, 2], 2 * np.pi * draws[:, 3]
            self.pos[idx, PURSUER] = 0.0
            self.vel[idx, PURSUER] = 0.0
            self.pos[idx, TARGET] = rng_[:, None] * _unit(bearing)
            self.vel[idx, TARGET] = speed[:, None] * _unit(heading)
        if self._maneuver is not None:
            uniforms = np.array([self._init_rng[b].random(3) for b in idx]).reshape(-1, 3)
            self._maneuver.reset(idx, uniforms)

    # ------------------------------------------------------------------- step
    def step(self, pursuer_action: np.ndarray, target_action: np.ndarray | None = None,
             active: np.ndarray | None = None) -> StepResult:
        """Advance every environment one step.

        ``pursuer_action`` and ``target_action`` are normalised actions shaped (B, 2), clipped to
        [−1, 1]. ``target_action`` is needed only when the target is an agent. ``active`` (bool,
        (B,)) marks the environments whose random streams advance; the others are about to be
        reset by the caller, so they must not consume draws (this keeps autoreset batches equal
        to single environments).
        """
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        cfg = self.config
        B = self.num_envs
        dt = cfg.dt
        active = np.ones(B, bool) if active is None else np.asarray(active, bool)

        command = np.clip(pursuer_action, -1.0, 1.0) * cfg.command_limit
        command_inertial = los_to_inertial(command, self.e_r)
        applied_inertial = saturate(self._latency.push(command_inertial), cfg.accel_limit,
                                    cfg.saturation)
        target_accel = self._target_acceleration(target_action, active)
        applied = inertial_to_los(applied_inertial, self.e_r)
        range_before = self.state[:, 0].copy()

        accel = np.stack([applied_inertial, target_accel], axis=1)
        integrate_zoh(self.pos, self.vel, accel, dt)
        self.steps += 1
        self.command, self.applied, self.target_accel = command, applied, target_accel
        self._update_los(active)

        newly_captured = self._book_metrics(command, applied, range_before)
        intercept = cfg.mode == "intercept"
        pursuer_reward = (
            -cfg.energy_weight * np.einsum("bi,bi->b", command, command) * dt
            - cfg.range_weight * range_before**2 * dt
            + (cfg.capture_reward * newly_captured if intercept else 0.0)
        )
        terminated = self.metrics["captured"].astype(bool) if intercept else np.zeros(B, bool)
        truncated = (self.steps >= cfg.max_steps) & ~terminated
        reward = np.stack([pursuer_reward, -pursuer_reward], axis=1)
        return StepResult(self.observations(), reward, terminated, truncated)

    def _target_acceleration(self, target_action: np.ndarray | None, active: np.ndarray):
        cfg = self.config
        bound = cfg.target_accel_limit
        if cfg.target == "agent":
            if target_action is None:
                raise ValueError("target='agent' needs a target action every step")
            # The target commands in its own LOS frame (ê'_r = −ê_r); ‖u_T‖ ≤ ū_T (A3).
            los = np.clip(target_action, -1.0, 1.0) * bound
            return saturate_norm(los_to_inertial(los, -self.e_r), bound)
        if cfg.target == "sinusoid":
            return targets.sinusoid(self.steps * cfg.dt, bound)
        if cfg.target == "evasive":
            return targets.evasive(self.state, self.e_r, bound)
        if cfg.target == "random":
            return self._maneuver.step(self._maneuver_stream.draw(active))
        return targets.constant_velocity(self.num_envs)

    def _update_los(self, active: np.ndarray) -> None:
        self.state, self.e_r = los_state(self.pos[:, PURSUER], self.vel[:, PURSUER],
                                         self.pos[:, TARGET], self.vel[:, TARGET])
        if self._noise is None:
            self.measured = self.state
        else:
            noisy = self.config.noise_model.apply(self.state, self._noise.draw(active))
            # Environments that are not active keep their last measurement (see ``step``).
            self.measured = np.where(active[:, None], noisy, self.measured)

    def _book_metrics(self, command: np.ndarray, applied: np.ndarray, range_before: np.ndarray):
        m, dt = self.metrics, self.config.dt
        # Intercept episodes stop booking at the first close encounter (Table 4.2 is "up until
        # the first close encounter"); tracking episodes book the whole horizon (Fig. 4.7).
        live = ~m["captured"].astype(bool) | (self.config.mode == "tracking")
        for suffix, u in (("", command), ("_applied", applied)):
            m["mu_max" + suffix] = np.where(live, np.maximum(m["mu_max" + suffix], np.abs(u[:, 0])),
                                            m["mu_max" + suffix])
            m["U_max" + suffix] = np.where(live, np.maximum(m["U_max" + suffix], np.hypot(*u.T)),
                                           m["U_max" + suffix])
            m["E_mu" + suffix] += live * u[:, 0] ** 2 * dt
            m["E_sigma" + suffix] += live * u[:, 1] ** 2 * dt
            m["E_tot" + suffix] += live * (u[:, 0] ** 2 + u[:, 1] ** 2) * dt
        m["J"] += live * range_before**2 * dt
        newly = (self.state[:, 0] < self.config.capture_radius) & ~m["captured"].astype(bool)
        m["captured"][newly] = 1.0
        m["T_cap"][newly] = self.steps[newly] * dt
        return newly

    # ------------------------------------------------------------ observations
    def observations(self) -> np.ndarray:
        """Observations (B, 2, OBS_DIM).

        Pursuer: [r, ṙ, rθ̇] as measured (with the noise model) and its own velocity in the LOS
        frame [v_P·ê_r, v_P·ê_θ]. Target: the true [r, ṙ, rθ̇] (the same numbers in its own LOS
        frame ê'_r = −ê_r) and its own velocity in that frame.
        """
        obs = np.empty((self.num_envs, 2, OBS_DIM))
        obs[:, PURSUER, :3] = self.measured
        obs[:, PURSUER, 3:] = inertial_to_los(self.vel[:, PURSUER], self.e_r)
        obs[:, TARGET, :3] = self.state
        obs[:, TARGET, 3:] = -inertial_to_los(self.vel[:, TARGET], self.e_r)
        return obs

    @property
    def time(self) -> np.ndarray:
        """Elapsed time of each environment (s)."""
        return self.steps * self.config.dt


def _unit(angle: np.ndarray) -> np.ndarray:
    """Unit vectors (n, 2) at the given angles (rad)."""
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)
