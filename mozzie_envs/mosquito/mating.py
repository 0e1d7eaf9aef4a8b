"""The Chapter 3 swarm with females: swarming, velocity alignment and pursuit (§3.4), batched.

N males and M females per swarm, B swarms, in D = 2 or 3 dimensions, unit masses. A male i
obeys (3.5) a_i = F^(space) + F^(align) + F^(ext) with

* (3.6) F^(space) = c Σ_{j∈Q_s} (1 − x_0/‖r_j/i‖) r_j/i over the particles within ρ_s, plus
  the swarm marker (a fixed virtual particle at O, §3.4.1);
* (3.7) F^(align) = b Σ_{j∈Q_a} v_j/i over the particles within ρ_s whose relative speed is
  ≤ ν_a;
* (3.8) F^(ext) = −d v_i + w_i;

and switches its constants with its state (§3.4.3, Table 3.1, Fig. 3.12): *swarming* (Q_a empty:
c_s, x_s), *alignment* (Q_a non-empty: c_s, x_a, b_a) and *pursuit* of a female f (started when
f comes within ρ_p, kept while f is within ρ_s; every other interaction ignored: c_p, x_0 = 0,
b_p on f alone). A female obeys (3.9): F^(space) = c_f r_G/f towards the centroid r_G of the males
she perceives within ρ_f, F^(ext) = −d v_f + w_f, no alignment.

Definition 3.1 is booked for every pursuit: it starts at the close encounter (‖r_f/i‖ ≤ ρ_p, the
first frame within) and ends when f leaves ρ_s; it is *successful* once its duration exceeds
T_dur, and the male then couples with the female (both leave the swarm: they stop being
perceived and stop moving).

Readings where §3.4–3.5 leave the model open (each repeated at the field or the code):

* the males' Q_s and Q_a hold every particle within range, females included (§3.4.1 defines
  them over "particles", and §3.5 has a male align with a female "without knowing that it is a
  female"); the female is singled out only by the pursuit;
* the marker is in every non-pursuing male's spacing sum whatever the distance (the swarm is
  held above it) and in no alignment sum (it does not move);
* a female who perceives no male is drawn towards O, and ‖r_G/f‖ is capped at ρ_f in every case,
  so that ‖F_f^(space)‖ ≤ c_f ρ_f as the proofs of Props. 3.1–3.2 use;
* w is uniform in the ball of radius ``noise`` (bounded, as the propositions assume), drawn
  each step;
* the parameters (the text gives none): see :class:`MatingModelConfig`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mozzie_envs.core.config_base import require_step_fits, steps_in
from mozzie_envs.core.dynamics import integrate_zoh
from mozzie_envs.core.streams import DEFAULT_CHUNK, ChunkedStream, env_generators
from mozzie_envs.core.validation import (
    check_known_keys,
    check_memory,
    real_array,
    require,
    require_int,
    require_nonnegative,
    require_positive,
)
from mozzie_envs.mosquito.slots import _nearest_slots
from mozzie_envs.swarm_analysis.coupling import pursuit_metrics

__all__ = ["MatingModelConfig", "MatingSwarm", "SWARMING", "ALIGNMENT", "PURSUIT",
           "swarming_force", "pursuit_force", "check_swarm_memory"]

#: Male states (§3.4.3).
SWARMING, ALIGNMENT, PURSUIT = 0, 1, 2


@dataclass(frozen=True)
class MatingModelConfig:
    """Parameters of the §3.4 model (our choices: the text gives no values; metres, seconds,
    unit masses). ValueError names a bad one, including Table 3.1's orderings."""

    n_males: int = 10
    n_females: int = 1
    dims: int = 3
    rho_s: float = 1.0
    """ρ_s, perceptual range (m)."""
    rho_p: float = 0.3
    """ρ_p ≤ ρ_s, close-encounter range that starts a pursuit (m)."""
    nu_a: float = 0.3
    """ν_a, interaction range in velocity space (m/s); 0 turns alignment off (Fig. 3.13-a)."""
    c_s: float = 0.5
    """Spacing spring, swarming and alignment (1/s²)."""
    x_s: float = 0.6
    """Rest length, swarming (m)."""
    x_a: float = 0.3
    """Rest length, alignment, ≤ x_s (m) (Fig. 2.5-a: interacting pairs fly closer)."""
    b_a: float = 1.0
    """Alignment damping (1/s)."""
    c_p: float = 1.0
    """Pursuit spring, ≥ c_s (1/s²) (Fig. 3.9: gains rise at the close encounter); with
    b_p = 1 about three pursuits in four that end do so by success (stronger gains never
    lose the female, and then success says nothing about the approach)."""
    b_p: float = 1.0
    """Pursuit damping, ≥ b_a (1/s)."""
    d: float = 0.5
    """Drag (1/s), males and females (3.8)–(3.9)."""
    noise: float = 5.0
    """w: bound of the random force (m/s²), uniform in the ball; 5 keeps the swarming males
    oscillating at about 0.5 m/s, intermittently aligned (about 30 % of male-steps)."""
    c_f: float = 1.0
    """Female spring towards the perceived centroid (1/s²) (3.9)."""
    rho_f: float = 2.0
    """ρ_f, the female's perceptual range (m)."""
    t_dur: float = 2.0
    """T_dur, the duration of a successful pursuit (s), Definition 3.1."""
    dt: float = 0.02
    """Integration step (s), exact zero-order hold."""
    swarm_radius: float = 0.6
    """Males start uniformly in a ball of this radius about O at rest (m)."""
    female_distance: float = 3.0
    """Females start this far from O (m), random direction ..."""
    female_speed: float = 1.0
    """... flying at O at this speed (m/s) (§3.1: the female is faster than the males)."""
    n_learners: int = 0
    """Males 0 … n_learners − 1 are flown by actions (:meth:`MatingSwarm.step`); the others
    follow the model."""
    accel_limit: float = 5.0
    """A learner's command: the action in [−1, 1]^D times this (m/s²), in place of the
    interaction forces (3.6)–(3.7) and the pursuit; drag and noise (3.8) still act."""
    n_female_learners: int = 0
    """Females 0 … n_female_learners − 1 are flown by actions too (the two-sided variant);
    the others follow (3.9)."""
    k_neighbors: int = 5
    """Male slots of a learner's observation (nearest first, within ρ_s; a female's within
    ρ_f)."""
    max_time: float = 30.0
    """Episode length (s) of the environment face."""

    def __post_init__(self) -> None:
        require_int("n_males", self.n_males, 1)
        require_int("n_females", self.n_females, 0)
        require(self.dims in (2, 3), "dims", self.dims, "be 2 or 3")
        for name in ("rho_s", "rho_p", "dt", "t_dur", "rho_f", "swarm_radius",
                     "female_distance"):
            require_positive(name, getattr(self, name))
        for name in ("nu_a", "c_s", "x_s", "x_a", "b_a", "c_p", "b_p", "d", "noise", "c_f",
                     "female_speed"):
            require_nonnegative(name, getattr(self, name))
        require(self.rho_p <= self.rho_s, "rho_p", self.rho_p, f"be <= rho_s={self.rho_s}")
        require(self.x_a <= self.x_s, "x_a", self.x_a, f"be <= x_s={self.x_s} (Table 3.1)")
        require(self.c_s <= self.c_p, "c_p", self.c_p, f"be >= c_s={self.c_s} (Table 3.1)")
        require(self.b_a <= self.b_p, "b_p", self.b_p, f"be >= b_a={self.b_a} (Table 3.1)")
        require_int("n_learners", self.n_learners, 0, self.n_males)
        require_int("n_female_learners", self.n_female_learners, 0, self.n_females)
        require_positive("accel_limit", self.accel_limit)
        require_int("k_neighbors", self.k_neighbors, 0)
        require_positive("max_time", self.max_time)
        require_step_fits(self.dt, self.max_time)

    @property
    def obs_size(self) -> int:
        """A learner's observation: own position and velocity (2D), K male slots and one female
        slot of 2D + 1 (relative position, relative velocity, mask), pursuing flag and the
        running pursuit's duration over T_dur (2)."""
        slot = 2 * self.dims + 1
        return 2 * self.dims + slot * (self.k_neighbors + 1) + 2

    @property
    def female_obs_size(self) -> int:
        """A learning female's observation: own position and velocity (2D), K male slots of
        2D + 1 (the males she perceives within ρ_f, nearest first), and whether some male is
        pursuing her (1)."""
        return 2 * self.dims + (2 * self.dims + 1) * self.k_neighbors + 1

    @classmethod
    def from_kwargs(cls, config: MatingModelConfig | None = None, **kwargs: Any
                    ) -> MatingModelConfig:
        """A config from keywords (over ``config`` if given); unknown keys raise ValueError."""
        check_known_keys(kwargs, cls.field_names(), cls.__name__)
        base = config if config is not None else cls()
        return dataclasses.replace(base, **kwargs) if kwargs else base

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names accepted as keywords."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict."""
        return dataclasses.asdict(self)

    @property
    def max_steps(self) -> int:
        """Steps of an episode of the environment faces (``max_time`` / dt)."""
        return steps_in(self.max_time, self.dt)

    @property
    def v_dur(self) -> float:
        """Prop. 3.1's v_dur = (ρ_s − ρ_p) / T_dur."""
        return (self.rho_s - self.rho_p) / self.t_dur

    def prop_3_1_gain_condition(self) -> bool:
        """(3.11): (b_p + d) v_dur > c_f ρ_f + 2w."""
        return (self.b_p + self.d) * self.v_dur > self.c_f * self.rho_f + 2 * self.noise


def bytes_per_swarm(config: MatingModelConfig) -> int:
    """A rough count of one swarm's array bytes, to refuse what cannot fit.

    The random streams keep DEFAULT_CHUNK steps of D + 1 draws per particle; the state a few
    numbers per particle; the males' forces (3.6)–(3.7) pairwise arrays of every male against
    every particle (relative positions and velocities, distances, masks and temporaries,
    about 4D + 4 numbers a pair), the females' (3.9) D + 2 a female–male pair; each learner's
    observation is float32 (twice: the buffer and a face's copy) built from its own
    relative-position temporaries to every male.
    """
    n, m, d = config.n_males, config.n_females, config.dims
    particles = n + m
    learners = (config.n_learners * config.obs_size
                + config.n_female_learners * config.female_obs_size)
    temporaries = (config.n_learners + config.n_female_learners) * n * (3 * d + 2)
    return (8 * DEFAULT_CHUNK * particles * (d + 1) + 8 * particles * (2 * d + 6)
            + 8 * n * particles * (4 * d + 4) + 8 * m * n * (d + 2) + 12 * learners
            + 8 * temporaries)


def check_swarm_memory(config: MatingModelConfig, num_swarms: int) -> None:
    """Refuse (ValueError naming the sizes) ``num_swarms`` swarms of ``config`` whose arrays
    would not fit in this machine's memory, before anything of their size is built."""
    check_memory(num_swarms * bytes_per_swarm(config),
                 f"num_swarms={num_swarms} with n_males={config.n_males}, n_females="
                 f"{config.n_females}, dims={config.dims}, k_neighbors={config.k_neighbors}, "
                 f"n_learners={config.n_learners}, n_female_learners={config.n_female_learners}")


def swarming_force(own_pos: np.ndarray, rel: np.ndarray, rel_v: np.ndarray,
                   perceived: np.ndarray, config: MatingModelConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
    """A non-pursuing male's interaction force (3.6) + (3.7) and whether he is aligning.

    ``own_pos`` (..., D) relative to O; ``rel``, ``rel_v`` (..., J, D) the positions and
    velocities of J particles relative to him, ``perceived`` (..., J) the ones in Q_s. Q_a is
    the perceived ones within ν_a in velocity; with Q_a non-empty the rest length is x_a, else
    x_s (Table 3.1); the marker at O pulls like a perceived particle (§3.4.1)."""
    cfg = config
    dist = np.linalg.norm(rel, axis=-1)
    q_a = perceived & (np.linalg.norm(rel_v, axis=-1) <= cfg.nu_a)
    aligning = q_a.any(axis=-1)
    rest = np.where(aligning, cfg.x_a, cfg.x_s)[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        pull = np.where(perceived[..., None], 1.0 - rest[..., None, :] / dist[..., None], 0.0)
        marker = 1.0 - rest / np.linalg.norm(own_pos, axis=-1, keepdims=True)
    pull = np.nan_to_num(pull)  # coincident particles: no direction, no force
    space = cfg.c_s * (np.sum(pull * rel, axis=-2) - np.nan_to_num(marker) * own_pos)  # (3.6)
    align = cfg.b_a * np.sum(q_a[..., None] * rel_v, axis=-2)  # (3.7)
    return space + align, aligning


def pursuit_force(to_female: np.ndarray, female_rel_v: np.ndarray, config: MatingModelConfig
                  ) -> np.ndarray:
    """A pursuing male's interaction force: (3.6)–(3.7) on the female alone with c_p, x_0 = 0
    and b_p (§3.4.2, Table 3.1): c_p r_f/i + b_p v_f/i."""
    return config.c_p * to_female + config.b_p * female_rel_v


def _in_ball(normal: np.ndarray, uniform: np.ndarray, radius: float) -> np.ndarray:
    """Uniform points in the ball of ``radius`` from standard-normal (..., D) and uniform (...)
    draws: the normal's direction, the radius scaled by u^(1/D)."""
    direction = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    return direction * radius * uniform[..., None] ** (1.0 / normal.shape[-1])


class MatingSwarm:
    """B swarms of the §3.4 model. State (B, ·, D): ``male_pos``, ``male_vel``, ``female_pos``,
    ``female_vel``; ``state`` (B, N) of SWARMING / ALIGNMENT / PURSUIT, ``target`` (B, N) the
    pursued female (−1: none), ``pursuit_time`` (B, N) the running pursuit's duration (s);
    ``coupled_male`` (B, M) the male a female coupled with (−1: none); ``time`` (B,) (s).
    :meth:`step` returns the events of the step (see there).

    Each swarm draws its randomness from its own streams (:mod:`mozzie_envs.core.streams`),
    seeded ``seed + b`` by an integer seed: a batch of B swarms equals B single swarms seeded
    the same way, step for step."""

    def __init__(self, config: MatingModelConfig = MatingModelConfig(), num_swarms: int = 1,
                 seed: int | Sequence[int | None] | None = None):
        require_int("num_swarms", num_swarms, 1)
        check_swarm_memory(config, num_swarms)
        self.config, self.num_swarms = config, num_swarms
        particles = config.n_males + config.n_females
        # One normal (direction) and one uniform (radius) draw per particle and step: the noise
        # w, and at a reset the start of the males and the females' directions.
        self._normal = ChunkedStream(num_swarms, (particles, config.dims), "normal")
        self._uniform = ChunkedStream(num_swarms, (particles,), "uniform")
        self._seeded = np.zeros(num_swarms, bool)
        b, n, m, d = num_swarms, config.n_males, config.n_females, config.dims
        self.male_pos, self.male_vel = np.zeros((b, n, d)), np.zeros((b, n, d))
        self.female_pos, self.female_vel = np.zeros((b, m, d)), np.zeros((b, m, d))
        self.state = np.zeros((b, n), int)
        self.target = np.full((b, n), -1)
        self.pursuit_time = np.zeros((b, n))
        self.coupled_male = np.full((b, m), -1)
        self.time = np.zeros(b)
        # Episode records (:meth:`metrics`).
        self.success_time = np.full(b, np.nan)
        self.pursuits = np.zeros((b, n), int)
        self.longest_pursuit = np.zeros((b, n))
        # Σ Λ_MP, Λ_FP, Λ_MC (3.1) at the close encounters, and their count.
        self._lambdas = np.zeros((4, b))
        self._last_noise = np.zeros((b, n, d))
        self.reset(seed)

    def reset(self, seed: int | Sequence[int | None] | None = None,
              swarms: np.ndarray | None = None) -> None:
        """Restart ``swarms`` (indices or a (B,) mask; default all): males at rest in the swarm
        ball, each female at ``female_distance`` from O in a random direction flying at O at
        ``female_speed``, nobody pursuing or coupled. ``seed``: an integer gives swarm b the
        seed ``seed + b``; a sequence one seed per swarm (None: keep its streams); None keeps
        the streams (fresh entropy for a swarm never seeded)."""
        cfg, b = self.config, self.num_swarms
        if swarms is None:
            idx = np.arange(b)
        else:
            swarms = np.asarray(swarms)
            idx = np.flatnonzero(swarms) if swarms.dtype == bool else swarms.astype(int)
        todo, (normal, uniform) = env_generators(seed, idx, b, self._seeded, 2)
        if todo.size:
            self._normal.seed(normal, todo)
            self._uniform.seed(uniform, todo)
            self._seeded[todo] = True
        active = np.zeros(b, bool)
        active[idx] = True
        draw_n, draw_u = self._normal.draw(active)[idx], self._uniform.draw(active)[idx]
        n = cfg.n_males
        self.male_pos[idx] = _in_ball(draw_n[:, :n], draw_u[:, :n], cfg.swarm_radius)
        self.male_vel[idx] = 0.0
        direction = draw_n[:, n:]
        direction = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
        self.female_pos[idx] = cfg.female_distance * direction
        self.female_vel[idx] = -cfg.female_speed * direction
        self.state[idx] = SWARMING
        self.target[idx] = -1
        self.pursuit_time[idx] = 0.0
        self.coupled_male[idx] = -1
        self.time[idx] = 0.0
        self.success_time[idx] = np.nan
        self.pursuits[idx] = 0
        self.longest_pursuit[idx] = 0.0
        self._lambdas[:, idx] = 0.0

    def _draw_noise(self) -> None:
        """This step's w (3.8)–(3.9) for every particle, uniform in the ball of ``noise``."""
        w = _in_ball(self._normal.draw(), self._uniform.draw(), self.config.noise)
        n = self.config.n_males
        self._last_noise, self._female_noise = w[:, :n], w[:, n:]

    @property
    def all_coupled(self) -> np.ndarray:
        """(B,) bool: every female has coupled (the episode's end; never without females)."""
        return (self.coupled_male >= 0).all(axis=1) & (self.config.n_females > 0)

    @property
    def male_coupled(self) -> np.ndarray:
        """(B, N) bool: the male has coupled (left the swarm)."""
        out = np.zeros(self.state.shape, bool)
        swarm, female = np.nonzero(self.coupled_male >= 0)
        out[swarm, self.coupled_male[swarm, female]] = True
        return out

    def _male_forces(self, pursuing: np.ndarray) -> np.ndarray:
        """(3.5)–(3.8) for every male in its state (coupled males are masked by the caller)."""
        cfg = self.config
        # Q_s and Q_a range over every particle, females included: a male aligns with a female
        # "without knowing that it is a female" (§3.5, after Prop. 3.2).
        pos = np.concatenate([self.male_pos, self.female_pos], axis=1)
        vel = np.concatenate([self.male_vel, self.female_vel], axis=1)
        active = np.concatenate([~self.male_coupled, self.coupled_male < 0], axis=1)
        rel = pos[:, None, :, :] - self.male_pos[:, :, None, :]  # [b, i, j] r_j/i
        rel_v = vel[:, None, :, :] - self.male_vel[:, :, None, :]
        n = cfg.n_males
        perceived = ((np.linalg.norm(rel, axis=-1) <= cfg.rho_s)
                     & ~np.eye(n, pos.shape[1], dtype=bool) & active[:, None, :])
        force, aligning = swarming_force(self.male_pos, rel, rel_v, perceived, cfg)
        self.state = np.where(aligning, ALIGNMENT, SWARMING)
        if not cfg.n_females:
            return force - cfg.d * self.male_vel + self._last_noise
        f = np.clip(self.target, 0, None)
        to_f = np.take_along_axis(self.female_pos, f[..., None], axis=1) - self.male_pos
        v_f = np.take_along_axis(self.female_vel, f[..., None], axis=1) - self.male_vel
        interaction = np.where(pursuing[..., None], pursuit_force(to_f, v_f, cfg), force)
        self.state = np.where(pursuing, PURSUIT, self.state)
        return interaction - cfg.d * self.male_vel + self._last_noise  # (3.8)

    def _female_forces(self) -> np.ndarray:
        """(3.9): towards the centroid of the males within ρ_f (O if none), capped at ρ_f."""
        cfg = self.config
        visible = ~self.male_coupled[:, None, :] & (np.linalg.norm(
            self.male_pos[:, None, :, :] - self.female_pos[:, :, None, :], axis=-1) <= cfg.rho_f)
        count = visible.sum(axis=2, keepdims=True)
        centroid = np.einsum("bfn,bnd->bfd", visible, self.male_pos) / np.maximum(count, 1)
        to_g = np.where(count > 0, centroid, 0.0) - self.female_pos
        length = np.linalg.norm(to_g, axis=-1, keepdims=True)
        to_g = to_g * np.minimum(1.0, cfg.rho_f / np.maximum(length, 1e-12))
        return cfg.c_f * to_g - cfg.d * self.female_vel + self._female_noise

    def _distances_to_females(self) -> np.ndarray:
        """(B, N, M) male–female distances; coupled females are infinitely far."""
        dist = np.linalg.norm(self.male_pos[:, :, None, :] - self.female_pos[:, None, :, :],
                              axis=-1)
        return np.where((self.coupled_male >= 0)[:, None, :], np.inf, dist)

    def metrics(self) -> dict[str, np.ndarray]:
        """Per swarm: ``coupled`` (females coupled), ``success`` (any), ``success_time`` (s of
        the first coupling, NaN: none), ``pursuits`` (close encounters, all males),
        ``longest_pursuit`` (s, the longest δt so far of any male), and the means of the
        pursuit metrics (3.1) at the close encounters, pursuer against pursued female:
        ``male_pursuit`` (Λ_MP), ``female_pursuit`` (Λ_FP), ``motion_camouflage`` (Λ_MC);
        NaN before any."""
        count = self._lambdas[3]
        with np.errstate(invalid="ignore", divide="ignore"):
            lambdas = np.where(count > 0, self._lambdas[:3] / count, np.nan)
        longest = np.maximum(self.longest_pursuit, self.pursuit_time).max(axis=1)
        coupled = (self.coupled_male >= 0).sum(axis=1)
        return {"coupled": coupled, "success": coupled > 0,
                "success_time": self.success_time.copy(),
                "pursuits": self.pursuits.sum(axis=1), "longest_pursuit": longest,
                "male_pursuit": lambdas[0], "female_pursuit": lambdas[1],
                "motion_camouflage": lambdas[2]}

    def observations(self) -> np.ndarray:
        """(B, n_learners, obs_size) float32: see :attr:`MatingModelConfig.obs_size`. Slots of
        males and the female within ρ_s hold positions and velocities relative to the learner
        (nearest first; empty slots are 0 with mask 0); coupled agents are not perceived."""
        cfg, n_l = self.config, self.config.n_learners
        b, d, k = self.num_swarms, cfg.dims, cfg.k_neighbors
        out = np.zeros((b, n_l, cfg.obs_size), np.float32)
        if n_l == 0:
            return out
        own_p, own_v = self.male_pos[:, :n_l], self.male_vel[:, :n_l]
        out[..., :d], out[..., d:2 * d] = own_p, own_v
        slot = 2 * d + 1
        hidden = np.eye(n_l, cfg.n_males, dtype=bool)[None] | self.male_coupled[:, None, :]
        males = _nearest_slots(own_p, own_v, self.male_pos, self.male_vel, hidden, k, cfg.rho_s)
        out[..., 2 * d:2 * d + slot * k] = males.reshape(b, n_l, -1)
        if cfg.n_females:
            female = _nearest_slots(own_p, own_v, self.female_pos, self.female_vel,
                                    self._female_hidden()[:, None, :], 1, cfg.rho_s)
            out[..., 2 * d + slot * k:2 * d + slot * (k + 1)] = female[:, :, 0]
        out[..., -2] = self.target[:, :n_l] >= 0
        out[..., -1] = self.pursuit_time[:, :n_l] / cfg.t_dur
        return out

    def female_observations(self) -> np.ndarray:
        """(B, n_female_learners, female_obs_size) float32: see
        :attr:`MatingModelConfig.female_obs_size`."""
        cfg, n_f = self.config, self.config.n_female_learners
        b, d, k = self.num_swarms, cfg.dims, cfg.k_neighbors
        out = np.zeros((b, n_f, cfg.female_obs_size), np.float32)
        if n_f == 0:
            return out
        own_p, own_v = self.female_pos[:, :n_f], self.female_vel[:, :n_f]
        out[..., :d], out[..., d:2 * d] = own_p, own_v
        hidden = np.broadcast_to(self.male_coupled[:, None, :], (b, n_f, cfg.n_males))
        males = _nearest_slots(own_p, own_v, self.male_pos, self.male_vel, hidden, k, cfg.rho_f)
        out[..., 2 * d:-1] = males.reshape(b, n_f, -1)
        chased = (self.target[:, :, None] == np.arange(n_f)[None, None, :]).any(axis=1)
        out[..., -1] = chased
        return out

    def _female_hidden(self) -> np.ndarray:
        """(B, M): coupled females are not perceived."""
        return self.coupled_male >= 0

    def step(self, actions: np.ndarray | None = None,
             female_actions: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Advance every swarm by dt; ``actions`` (B, n_learners, D) fly the learning males and
        ``female_actions`` (B, n_female_learners, D) the learning females (clipped to [−1, 1],
        times ``accel_limit``, in place of the interaction forces, resp. (3.9)'s spring; drag
        and noise still act; ValueError for another shape or NaN/inf). Returns
        the step's events, (B, N) arrays: ``started``
        (pursuits begun: close encounters), ``ended`` (pursuits lost: the female left ρ_s) with
        ``ended_duration`` (their δt, s), and ``success`` (males that coupled this step: their
        pursuit passed T_dur); and ``female_success`` (B, M), the females that coupled this step.
        A male still pursuing a female whom another male couples with drops the pursuit without
        an ``ended`` event."""
        cfg = self.config
        command = self._command(actions, cfg.n_learners, "actions")
        female_command = self._command(female_actions, cfg.n_female_learners, "female_actions")
        coupled_before = self.male_coupled
        mated_before = self.coupled_male >= 0
        active = ~coupled_before
        dist = self._distances_to_females()
        # Pursuit bookkeeping (Definition 3.1) from the state at the start of the step.
        target = np.clip(self.target, 0, None)
        pursuing = (self.target >= 0) & active
        if cfg.n_females:
            kept = np.take_along_axis(dist, target[..., None], axis=2)[..., 0]
            ended = pursuing & (kept > cfg.rho_s)
        else:
            ended = np.zeros_like(pursuing)
        ended_duration = np.where(ended, self.pursuit_time, 0.0)
        self.longest_pursuit = np.maximum(self.longest_pursuit, ended_duration)
        self.target = np.where(ended, -1, self.target)
        if cfg.n_females:
            close = np.min(dist, axis=2) <= cfg.rho_p
            started = active & (self.target < 0) & close
            self.target = np.where(started, np.argmin(dist, axis=2), self.target)
        else:
            started = np.zeros_like(ended)
        pursuing = (self.target >= 0) & active
        self.pursuit_time = np.where(pursuing & ~started, self.pursuit_time, 0.0)
        self._book_encounters(started)

        frozen_males = coupled_before[..., None]
        frozen_females = (self.coupled_male >= 0)[..., None]
        self._draw_noise()
        male_acc = self._male_forces(pursuing)
        if command is not None:  # a learner's command replaces (3.6)-(3.7) and the pursuit
            n_l = cfg.n_learners
            male_acc[:, :n_l] = (command - cfg.d * self.male_vel[:, :n_l]
                                 + self._last_noise[:, :n_l])
        male_acc = np.where(frozen_males, 0.0, male_acc)
        female_acc = self._female_forces()
        if female_command is not None:  # a learning female's command replaces (3.9)'s spring
            n_f = cfg.n_female_learners
            female_acc[:, :n_f] = (female_command - cfg.d * self.female_vel[:, :n_f]
                                   + self._female_noise[:, :n_f])
        female_acc = np.where(frozen_females, 0.0, female_acc)
        self.male_vel = np.where(frozen_males, 0.0, self.male_vel)
        self.female_vel = np.where(frozen_females, 0.0, self.female_vel)
        integrate_zoh(self.male_pos, self.male_vel, male_acc, cfg.dt)
        integrate_zoh(self.female_pos, self.female_vel, female_acc, cfg.dt)
        self.time += cfg.dt
        self.pursuit_time = np.where(pursuing, self.pursuit_time + cfg.dt, 0.0)

        # Definition 3.1: success once δt > T_dur; the first such male of a female couples
        # with her (ties in one step: the lowest index).
        for b, i in zip(*np.nonzero(pursuing & (self.pursuit_time > cfg.t_dur)), strict=True):
            f = self.target[b, i]  # rare events, not the hot path
            if self.coupled_male[b, f] < 0:
                self.coupled_male[b, f] = i
        success = self.male_coupled & ~coupled_before
        self.longest_pursuit = np.maximum(self.longest_pursuit,
                                          np.where(success, self.pursuit_time, 0.0))
        first = success.any(axis=1) & np.isnan(self.success_time)
        self.success_time = np.where(first, self.time, self.success_time)
        events = {"started": started, "ended": ended, "ended_duration": ended_duration,
                  "success": success, "female_success": (self.coupled_male >= 0) & ~mated_before}
        if not cfg.n_females:
            return events
        lost = (self.target >= 0) & ~self.male_coupled & np.take_along_axis(
            self.coupled_male >= 0, np.clip(self.target, 0, None), axis=1)
        self.target = np.where(lost, -1, self.target)
        self.pursuit_time = np.where(lost, 0.0, self.pursuit_time)
        return events

    def _command(self, actions: np.ndarray | None, learners: int, name: str
                 ) -> np.ndarray | None:
        """The accelerations of ``learners`` learners from ``actions`` (see :meth:`step`)."""
        cfg = self.config
        if learners == 0:
            if actions is not None:
                raise ValueError(f"{name} given, but the config has no learners for them")
            return None
        shape = (self.num_swarms, learners, cfg.dims)
        if actions is None:
            raise ValueError(f"{name} of shape {shape} are needed: the config has {learners} "
                             "learner(s) for them")
        arr = real_array(actions, name)
        if arr.shape != shape:
            raise ValueError(f"{name} have shape {arr.shape}, but should have shape {shape}")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name} contain NaN or inf")
        return np.clip(arr, -1.0, 1.0) * cfg.accel_limit

    def _book_encounters(self, started: np.ndarray) -> None:
        """Count the close encounters and their Λ_MP, Λ_FP, Λ_MC (3.1), male against the
        female he pursues (an encounter where one is undefined, e.g. a male at rest, is left
        out of the means)."""
        if not started.any():
            return
        swarm, male = np.nonzero(started)
        female = self.target[swarm, male]
        m = pursuit_metrics(self.male_pos[swarm, male], self.male_vel[swarm, male],
                            self.female_pos[swarm, female], self.female_vel[swarm, female])
        values = np.stack([m.male_pursuit, m.female_pursuit, m.motion_camouflage])
        self.pursuits += started
        finite = np.isfinite(values).all(axis=0)
        for row in range(3):
            np.add.at(self._lambdas[row], swarm[finite], values[row, finite])
        np.add.at(self._lambdas[3], swarm[finite], 1.0)
