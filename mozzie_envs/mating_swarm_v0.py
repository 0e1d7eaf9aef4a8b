"""Mating swarm, version 0: males of a mosquito swarm compete to couple with a female (Ch. 3).

Description
    The swarm of §3.4 (:mod:`mozzie_envs.mosquito.mating`): N males held above a marker at O by
    their spacing springs (3.6), aligning their velocities with neighbours within ρ_s whose
    relative speed is ≤ ν_a (3.7), under drag and bounded noise (3.8); M females enter from
    ``female_distance`` and are drawn to the centroid of the males they perceive (3.9), crossing
    the swarm. A male comes within ρ_p of a female (the close encounter) and pursues her while
    she stays within ρ_s; a pursuit that lasts longer than T_dur is successful (Definition 3.1)
    and the male couples: the pair leaves the swarm. The first ``n_learners`` males are the
    agents; the rest fly the Chapter 3 model (swarming, alignment and pursuit switching, Table
    3.1).

Agents
    ``male_0 … male_{n_learners−1}`` and, in the two-sided variant (``n_female_learners`` > 0),
    ``female_0 … female_{n_female_learners−1}`` (the first females; the others follow (3.9)),
    acting simultaneously. An agent that couples leaves
    ``agents`` with ``terminated=True`` on that step. The episode terminates when every female has
    coupled (never without females) and is truncated at ``max_time``.

Observation space — ``Box(-inf, inf, (4D + 2 + (2D + 1)(K + 1),), float32)``, D = ``dims``
    own position relative to O (D, m), own velocity (D, m/s); K male slots (nearest first, males
    within ρ_s, not coupled): relative position (D), relative velocity (D), mask; one female slot
    (the nearest female within ρ_s, not coupled), the same layout; the pursuing flag (0/1) and
    the running pursuit's duration over T_dur. Default D = 3, K = 5: 50 entries.

A learning female's observation — ``Box(-inf, inf, (2D + (2D + 1)K + 1,), float32)``
    own position and velocity; K male slots (the males she perceives within ρ_f, nearest
    first): relative position, relative velocity, mask; whether some male is pursuing her.

Action space — ``Box(-1, 1, (D,), float32)``
    The male's commanded acceleration over ``accel_limit`` (default 5 m/s²): clipped to [−1, 1]
    per component, times ``accel_limit``. It replaces the model's interaction forces
    (3.6)–(3.7) and its pursuit; drag −d v and the noise w (3.8) still act on the male. A
    learning female's command replaces (3.9)'s spring the same way.
    A wrongly shaped or NaN/inf action raises ValueError naming the agent.

Rewards (competitive)
    +1 to the male that couples, on the step he couples; 0 otherwise. Males compete: one
    female, one winner (with scripted males in the swarm, they may win her too). A learning
    female gets +1 on the step she couples (whichever male wins her).

Infos
    Per agent, every step, all finite: ``time``; males ``state`` (0 swarming, 1 alignment,
    2 pursuit) and ``pursuing``, females ``mated`` and ``pursued``; the episode's records so
    far (:meth:`MatingSwarm.metrics`): ``coupled``,
    ``success``, ``success_time`` (−1 before a success), ``pursuits``, ``longest_pursuit``,
    and the means of Λ_MP, Λ_FP, Λ_MC (3.1) at the close encounters (``male_pursuit``,
    ``female_pursuit``, ``motion_camouflage``; −1 while ``pursuits`` is 0: read them with it,
    since −1 is also a value they can take).

Arguments
    ``parallel_env(config=None, render_mode=None, **kwargs)``: a
    :class:`~mozzie_envs.mosquito.MatingModelConfig` or its fields as keywords (``n_learners``
    defaults to 1 here; unknown keywords raise ValueError). No renderer: ``render_mode`` must be
    None.

Version History
    v0: first version.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mozzie_envs.core.validation import check_seed, stack_actions
from mozzie_envs.faces import aec_factories, check_step_actions, finite, parallel_metadata
from mozzie_envs.mosquito.mating import MatingModelConfig, MatingSwarm, check_swarm_memory

__all__ = ["MatingSwarmParallelEnv", "parallel_env", "env", "raw_env"]


class MatingSwarmParallelEnv(ParallelEnv):
    """The learning males (and females) of the Chapter 3 mating swarm (the module docstring)."""

    metadata = parallel_metadata("mozzie_mating_swarm_v0")
    metadata["render_modes"] = []

    def __init__(self, config: MatingModelConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any):
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: the mating swarm has no renderer "
                             "(pass None)")
        base = config if config is not None else MatingModelConfig(n_learners=1)
        self.config = cfg = MatingModelConfig.from_kwargs(base, **kwargs)
        if cfg.n_learners + cfg.n_female_learners < 1:
            raise ValueError(f"n_learners={cfg.n_learners} and n_female_learners="
                             f"{cfg.n_female_learners}: the environment needs at least one "
                             "learner (the scripted model alone is mozzie_envs.mosquito."
                             "MatingSwarm)")
        # Here, not at the first reset (which builds the swarm): a swarm too large for memory
        # is refused naming its sizes when the environment is made, as the other families do.
        check_swarm_memory(cfg, 1)
        self.render_mode = None
        self.males = [f"male_{i}" for i in range(cfg.n_learners)]
        self.females = [f"female_{j}" for j in range(cfg.n_female_learners)]
        self.possible_agents = self.males + self.females
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.males)}
        self._index.update({a: j for j, a in enumerate(self.females)})
        self._female_set = frozenset(self.females)
        male_obs = spaces.Box(-np.inf, np.inf, (cfg.obs_size,), np.float32)
        female_obs = spaces.Box(-np.inf, np.inf, (cfg.female_obs_size,), np.float32)
        act = spaces.Box(-1.0, 1.0, (cfg.dims,), np.float32)
        self.observation_spaces = {a: female_obs if a in self._female_set else male_obs
                                   for a in self.possible_agents}
        self.action_spaces = dict.fromkeys(self.possible_agents, act)
        self._names = " and ".join(
            f"{kind}_0 … {kind}_{n - 1}" for kind, n in (("male", cfg.n_learners),
                                                       ("female", cfg.n_female_learners)) if n)
        self._steps = cfg.max_steps
        self._swarm: MatingSwarm | None = None
        self._step_count = 0

    def observation_space(self, agent: str):
        """Males: Box(obs_size,); females: Box(female_obs_size,) (the module docstring)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        """Box(-1, 1, (dims,))."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observations, infos) keyed by agent."""
        seed = check_seed(seed)
        if self._swarm is None:
            self._swarm = MatingSwarm(self.config, 1, seed)
        else:
            self._swarm.reset(seed)
        self._step_count = 0
        self.agents = list(self.possible_agents)
        return self._observations(self.agents), self._infos(self.agents)

    def _commands(self, actions: dict[str, Any], agents: list[str], count: int
                  ) -> np.ndarray | None:
        """The actions of the live ``agents`` of one kind as the core's (1, count, D)."""
        if count == 0:
            return None
        command = np.zeros((1, count, self.config.dims))
        if agents:
            command[0, [self._index[a] for a in agents]] = stack_actions(
                actions, agents, (self.config.dims,))
        return command

    def step(self, actions: dict[str, Any]):
        """Apply one action per live agent; returns the five PettingZoo dictionaries."""
        check_step_actions(self.agents, self.possible_agents, actions, self._names)
        cfg, swarm = self.config, self._swarm
        agents = self.agents
        males = [a for a in agents if a not in self._female_set]
        females = [a for a in agents if a in self._female_set]
        events = swarm.step(self._commands(actions, males, cfg.n_learners),
                            self._commands(actions, females, cfg.n_female_learners))
        self._step_count += 1
        left = self._left(agents)
        # +1 to the male that couples and to the female he couples with, on that step.
        male_won, female_won = events["success"][0], events["female_success"][0]
        rewards = {a: float((female_won if a in self._female_set else male_won)[self._index[a]])
                   for a in agents}
        all_coupled = bool(swarm.all_coupled[0])
        timeout = self._step_count >= self._steps
        terminated = {a: left[a] or all_coupled for a in agents}
        truncated = {a: timeout and not terminated[a] for a in agents}
        obs, infos = self._observations(agents), self._infos(agents)
        self.agents = [] if (all_coupled or timeout) else [a for a in agents
                                                           if not terminated[a]]
        return obs, rewards, terminated, truncated, infos

    def _left(self, agents: list[str]) -> dict[str, bool]:
        """Agents that have coupled (they leave the swarm)."""
        swarm = self._swarm
        male, female = swarm.male_coupled[0], swarm.coupled_male[0] >= 0
        return {a: bool((female if a in self._female_set else male)[self._index[a]])
                for a in agents}

    def _observations(self, agents: list[str]) -> dict[str, np.ndarray]:
        male = self._swarm.observations()[0]
        female = self._swarm.female_observations()[0]
        return {a: (female if a in self._female_set else male)[self._index[a]] for a in agents}

    def _infos(self, agents: list[str]) -> dict[str, dict[str, Any]]:
        swarm = self._swarm
        records = {k: (float(finite(np.asarray(v[0], float))) if np.asarray(v).dtype.kind == "f"
                       else (bool(v[0]) if np.asarray(v).dtype == bool else int(v[0])))
                   for k, v in swarm.metrics().items()}
        shared = {"time": float(swarm.time[0]), **records}
        infos = {}
        for a in agents:
            i = self._index[a]
            if a in self._female_set:
                infos[a] = {**shared, "mated": bool(swarm.coupled_male[0, i] >= 0),
                            "pursued": bool((swarm.target[0] == i).any())}
            else:
                infos[a] = {**shared, "state": int(swarm.state[0, i]),
                            "pursuing": bool(swarm.target[0, i] >= 0)}
        return infos

    def state(self) -> np.ndarray:
        """Global state: male positions, male velocities, female positions, female velocities."""
        s = self._swarm
        return np.concatenate([s.male_pos[0].ravel(), s.male_vel[0].ravel(),
                               s.female_pos[0].ravel(), s.female_vel[0].ravel()]
                              ).astype(np.float32)

    @property
    def state_space(self) -> spaces.Box:
        """Box for :meth:`state`: 2D entries per particle."""
        cfg = self.config
        size = 2 * cfg.dims * (cfg.n_males + cfg.n_females)
        return spaces.Box(-np.inf, np.inf, (size,), np.float32)

    def episode_metrics(self) -> dict[str, Any]:
        """The current (or just ended) episode's records (:meth:`MatingSwarm.metrics`)."""
        return {k: v[0] for k, v in self._swarm.metrics().items()}

    def render(self) -> None:
        """No renderer for this environment."""
        return None

    def close(self) -> None:
        """Nothing to release."""


def parallel_env(config: MatingModelConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any) -> MatingSwarmParallelEnv:
    """The parallel face (see the module docstring)."""
    return MatingSwarmParallelEnv(config, render_mode, **kwargs)


raw_env, env = aec_factories(parallel_env)
