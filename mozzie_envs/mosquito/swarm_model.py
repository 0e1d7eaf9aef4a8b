"""The male mosquito swarm models of §2.3, in 3-D, batched over B swarms.

Each male i is a unit mass tied to the swarm centroid O by a damped spring (2.5)–(2.6):

    a_i = −diag{k} r_i − diag{b} (v_i · r̂_i) r̂_i + F_i^(int),

* without interaction (§2.3.1): F^(int) = W, a white random force;
* with interaction (2.7): F_i^(int) = λ Σ_{j∈S_i} b^int (v_j/i · r̂_j/i) r̂_j/i + (1 − λ) W while i
  follows some j (S_i non-empty), W otherwise.

Table 2.2's means are the defaults (k = [35, 27, 10], b = [5.4, 4.5, 5.4], diag{√A} = [9.0,
11.0, 5.5], b^int = 116, λ = 0.73, r* = 0.75, Δt = 0.04 s; the three axes down-wind, cross-wind
and vertical). Readings where §2.3 leaves the model open (each repeated at the field):

* ``noise``: W is drawn once per Δt step, Normal with standard deviation diag{√A} on each axis
  (Table 2.2 gives √A in newtons, a force, not a spectral density).
* The interaction topology (§2.3.2, "males interact if the disagreement in the direction of
  their motion is less than the threshold 0.75; one is picked randomly to be the follower for
  the duration of interaction"): a pair starts interacting when its unit-velocity correlation at
  lag 0 over the last T_w + 1 frames (the causal form of (2.2); the text's window is centred,
  which a simulation cannot see) exceeds r*, the follower is drawn with probability ½, and the
  pair stays so until the correlation falls to r* or below. A male may follow several others.
* The damper is integrated implicitly (backward Euler in the follower's velocity): λ b^int Δt ≈
  3.4 makes the explicit step unstable (it would flip the relative velocity every frame).
* The rest is semi-implicit Euler (velocity first), so the undamped spring keeps its energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mozzie_envs.core.validation import require, require_int, require_nonnegative, require_positive
from mozzie_envs.swarm_analysis.trajectories import Trajectories, unit_vectors

__all__ = ["SwarmModelConfig", "MosquitoSwarm", "simulate_swarm", "random_walk"]


@dataclass(frozen=True)
class SwarmModelConfig:
    """Parameters of the §2.3 models (Table 2.2's means by default); ValueError names a bad one."""

    n_males: int = 10
    """Males per swarm (the tracked swarms of Chapter 2 hold about 5–25)."""
    interaction: bool = True
    """(2.7) on; False is the model without interaction (2.5)–(2.6) with F^(int) = W."""
    spring: tuple[float, float, float] = (35.0, 27.0, 10.0)
    """k (N/m), Table 2.2."""
    damping: tuple[float, float, float] = (5.4, 4.5, 5.4)
    """b (N·s/m), Table 2.2; acts on the radial velocity (2.6)."""
    noise: tuple[float, float, float] = (9.0, 11.0, 5.5)
    """diag{√A} (N): per-step standard deviation of W on each axis (our reading)."""
    interaction_damping: float = 116.0
    """b^int (N·s/m), Table 2.2."""
    interaction_gain: float = 0.73
    """λ ∈ (0, 1], Table 2.2."""
    threshold: float = 0.75
    """r*, Table 2.2 / §2.2.1."""
    window: int = 10
    """T_w (frames) of the causal correlation that starts and ends an interaction."""
    dt: float = 0.04
    """Δt (s), the video frame interval (§2.3.1)."""
    initial_radius: float = 0.3
    """Males start uniformly in a ball of this radius about O, at rest (not in the text)."""

    def __post_init__(self) -> None:
        require_int("n_males", self.n_males, 2)
        require(isinstance(self.interaction, bool), "interaction", self.interaction,
                "be True or False")
        for name in ("spring", "damping", "noise"):
            value = getattr(self, name)
            require(len(value) == 3, name, value, "have 3 components (x, y, z)")
            for component in value:
                require_nonnegative(f"{name} component", component)
        require_nonnegative("interaction_damping", self.interaction_damping)
        require_positive("interaction_gain", self.interaction_gain)
        require(self.interaction_gain <= 1, "interaction_gain", self.interaction_gain,
                "be in (0, 1] (2.7)")
        require(-1 < self.threshold < 1, "threshold", self.threshold, "be in (-1, 1)")
        require_int("window", self.window, 0)
        require(self.window % 2 == 0, "window", self.window, "be even (2.2)")
        require_positive("dt", self.dt)
        require_positive("initial_radius", self.initial_radius)


class MosquitoSwarm:
    """B independent swarms of the §2.3 model; :meth:`step` advances all by Δt.

    State: ``pos``, ``vel`` (B, N, 3); ``follows`` (B, N, N) bool, [b, i, j]: i follows j."""

    def __init__(self, config: SwarmModelConfig = SwarmModelConfig(), num_swarms: int = 1,
                 seed: int | None = None):
        require_int("num_swarms", num_swarms, 1)
        self.config, self.num_swarms = config, num_swarms
        self.rng = np.random.default_rng(seed)
        self._k = np.asarray(config.spring, float)
        self._b = np.asarray(config.damping, float)
        self._noise = np.asarray(config.noise, float)
        self.reset()

    def reset(self) -> None:
        """Males uniformly in the initial ball, at rest, interacting with nobody."""
        n, b = self.config.n_males, self.num_swarms
        direction = unit_vectors(self.rng.normal(size=(b, n, 3)))
        radius = self.config.initial_radius * self.rng.random((b, n, 1)) ** (1 / 3)
        self.pos = direction * radius
        self.vel = np.zeros((b, n, 3))
        self.follows = np.zeros((b, n, n), bool)
        self._history = np.full((self.config.window + 1, b, n, 3), np.nan)  # unit velocities
        self._frame = 0

    def _correlation(self) -> np.ndarray:
        """(B, N, N): the mean of v̂_i · v̂_j over the last T_w + 1 frames (causal (2.2), m = 0),
        NaN until that many frames exist."""
        return np.einsum("wbid,wbjd->bij", self._history, self._history) / len(self._history)

    def _update_topology(self) -> None:
        correlation = np.nan_to_num(self._correlation(), nan=-np.inf)
        above = correlation > self.config.threshold
        np.einsum("bii->bi", above)[:] = False
        paired = self.follows | np.swapaxes(self.follows, 1, 2)
        new = above & ~paired
        new = np.triu(new)  # decide each new pair once, i < j
        i_follows = self.rng.random(new.shape) < 0.5
        self.follows = (self.follows & above) | (new & i_follows) | np.swapaxes(
            new & ~i_follows, 1, 2)

    def step(self) -> None:
        """Advance every swarm by Δt: (2.5)–(2.6), and (2.7) when interaction is on."""
        cfg, dt = self.config, self.config.dt
        r_hat = unit_vectors(self.pos)
        r_hat = np.nan_to_num(r_hat)  # a male exactly at O feels no radial damping
        radial = np.sum(self.vel * r_hat, axis=-1, keepdims=True)
        cohesion = -self._k * self.pos - self._b * radial * r_hat  # (2.6)
        noise = self.rng.normal(size=self.pos.shape) * self._noise  # W, per-step (our reading)
        if not cfg.interaction:
            self.vel = self.vel + dt * (cohesion + noise)
        else:
            self.vel = self._interacting_velocity(cohesion, noise)
        self.pos = self.pos + dt * self.vel
        self._history = np.roll(self._history, -1, axis=0)
        self._history[-1] = np.nan_to_num(unit_vectors(self.vel))
        self._frame += 1
        if cfg.interaction:
            self._update_topology()

    def _interacting_velocity(self, cohesion: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The follower's new velocity under (2.7), its damper backward-Euler: solve
        (I + c Σ_j P_ij) v_i' = v_i + Δt(cohesion + w_i W) + c Σ_j P_ij v_j, c = λ b^int Δt,
        P_ij = r̂_j/i r̂_j/iᵀ, w_i = 1 − λ if i follows anybody else 1."""
        cfg, dt = self.config, self.config.dt
        leading = self.follows  # [b, i, j]
        weight = np.where(leading.any(axis=2, keepdims=True), 1.0 - cfg.interaction_gain, 1.0)
        explicit = self.vel + dt * (cohesion + weight * noise)
        rel = self.pos[:, None, :, :] - self.pos[:, :, None, :]  # [b, i, j] = r_j − r_i
        rel_hat = np.nan_to_num(unit_vectors(rel)) * leading[..., None]
        projector = np.einsum("bijd,bije->bide", rel_hat, rel_hat)  # Σ_j P_ij
        c = cfg.interaction_gain * cfg.interaction_damping * dt
        pulled = np.einsum("bijd,bije,bje->bid", rel_hat, rel_hat, self.vel)  # Σ_j P_ij v_j
        system = np.eye(3) + c * projector
        return np.linalg.solve(system, (explicit + c * pulled)[..., None])[..., 0]


def simulate_swarm(config: SwarmModelConfig = SwarmModelConfig(), frames: int = 1000,
                   seed: int | None = None, warmup: int = 250, swarm: int = 0,
                   num_swarms: int = 1) -> Trajectories:
    """Trajectories (N, frames, 3) of swarm ``swarm`` of :class:`MosquitoSwarm`, recorded every
    Δt after ``warmup`` steps (the start at rest is not the stationary swarm)."""
    require_int("frames", frames, 1)
    require_int("warmup", warmup, 0)
    model = MosquitoSwarm(config, num_swarms, seed)
    for _ in range(warmup):
        model.step()
    pos = np.empty((frames, num_swarms, config.n_males, 3))
    vel = np.empty_like(pos)
    for t in range(frames):
        model.step()
        pos[t], vel[t] = model.pos, model.vel
    return Trajectories(np.moveaxis(pos[:, swarm], 0, 1), np.moveaxis(vel[:, swarm], 0, 1),
                        config.dt)


def random_walk(n_agents: int = 10, frames: int = 1000, dt: float = 0.04, step: float = 0.1,
                seed: int | None = None) -> Trajectories:
    """Fig. 2.3's random-walk reference: each agent's velocity takes independent Normal steps
    (standard deviation ``step`` m/s a frame, from a random start), so over a window its
    direction of motion persists, independently of the others'."""
    require_int("n_agents", n_agents, 1)
    require_int("frames", frames, 1)
    rng = np.random.default_rng(seed)
    vel = rng.normal(size=(n_agents, 1, 3)) + np.cumsum(
        rng.normal(scale=step, size=(n_agents, frames, 3)), axis=1)
    pos = np.cumsum(vel, axis=1) * dt
    return Trajectories(pos, vel, dt)
