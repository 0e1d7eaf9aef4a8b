"""PettingZoo ``ParallelEnv`` face of the guardians task: the batched core at B = 1.

See :mod:`mozzie_envs.guardians_v1` for the full specification.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mozzie_envs.core.validation import check_seed, stack_actions
from mozzie_envs.faces import (
    RENDER_FPS,
    StatefulFace,
    check_step_actions,
    finite,
    parallel_metadata,
)
from mozzie_envs.guardians import layout
from mozzie_envs.guardians.batch import GuardiansBatch, check_batch_memory
from mozzie_envs.guardians.config import GuardiansConfig


class GuardiansParallelEnv(StatefulFace, ParallelEnv):
    """Guardians defending O against faster intruders (Chapters 5–6), acting simultaneously.

    Agents: ``guardian_i`` and, with ``intruders="agents"``, ``intruder_j``. An agent that leaves
    the game is removed from ``agents`` with ``terminated=True`` on that step.
    """

    metadata = parallel_metadata("mozzie_guardians_v1")

    def __init__(self, config: GuardiansConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any):
        self.config = cfg = GuardiansConfig.from_kwargs(config, **kwargs)
        # Before the per-agent names: for a swarm too large for memory they alone would take
        # minutes to build and then fail with a bare MemoryError.
        check_batch_memory(cfg, 1)
        self.guardians = [f"guardian_{i}" for i in range(cfg.n_guardians)]
        self.intruders = ([f"intruder_{j}" for j in range(cfg.n_intruders)]
                          if cfg.intruders == "agents" else [])
        self.possible_agents = self.guardians + self.intruders
        self.agents: list[str] = []
        # copy=False: the observations are read (converted to float32, a copy) before the next
        # step overwrites the core's buffer.
        self._batch = GuardiansBatch(cfg, 1, copy=False)
        self._summary: dict[str, Any] | None = None
        self._summary_stamp: bytes | None = None
        self._roster_key: tuple[str, ...] | None = None
        b = self._batch
        guardian_obs = spaces.Box(-np.inf, np.inf, (b.obs_size,), np.float32)
        guardian_act = spaces.Box(-1.0, 1.0, (b.act_size,), np.float32)
        intruder_obs = spaces.Box(-np.inf, np.inf, (b.intruder_obs_size,), np.float32)
        intruder_act = spaces.Box(-1.0, 1.0, (layout.INTRUDER_ACT_SIZE,), np.float32)
        self.observation_spaces = {a: guardian_obs for a in self.guardians}
        self.observation_spaces.update({a: intruder_obs for a in self.intruders})
        self.action_spaces = {a: guardian_act for a in self.guardians}
        self.action_spaces.update({a: intruder_act for a in self.intruders})
        self.state_space = spaces.Box(-np.inf, np.inf, (4 * cfg.n_agents,), np.float32)
        self._guardian_set = frozenset(self.guardians)
        self._index = {a: i for i, a in enumerate(self.guardians)}
        self._index.update({a: j for j, a in enumerate(self.intruders)})
        self.render_mode = render_mode
        self._renderer = None
        if render_mode is not None:
            from mozzie_envs.guardians.render import GuardiansRenderer

            self._renderer = GuardiansRenderer(render_mode, cfg, RENDER_FPS)

    def observation_space(self, agent: str):
        """Guardians: Box(4 + 7K,); intruders: Box(6 + 7K_T,) (see :mod:`layout`)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        """Guardians: Box(2,) or (3,) with the alert channel; intruders: Box(2,); in [−1, 1]."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observations, infos) keyed by agent."""
        guardian_obs = self._batch.reset(seed=check_seed(seed))
        self.agents = list(self.possible_agents)
        return self._observations(self.agents, guardian_obs), self._infos(self.agents)

    def step(self, actions: dict[str, Any]):
        """Apply one action per live agent; returns the five PettingZoo dictionaries.

        Actions for agents that have left the game are ignored (as in PettingZoo's reference
        environments); a name never in ``possible_agents`` raises ValueError.
        """
        check_step_actions(self.agents, self.possible_agents, actions,
                           f"guardian_0 … guardian_{len(self.guardians) - 1}"
                           + (f" and intruder_0 … intruder_{len(self.intruders) - 1}"
                              if self.intruders else ""))
        b = self._batch
        live_guardians, guardian_index, live_intruders, intruder_index = self._roster()
        guardian_actions = np.zeros((1, b.n_guardians, b.act_size))
        guardian_actions[0, guardian_index] = stack_actions(actions, live_guardians,
                                                            (b.act_size,))
        intruder_actions = None
        if self.intruders:
            intruder_actions = np.zeros((1, b.n_intruders, layout.INTRUDER_ACT_SIZE))
            if live_intruders:
                intruder_actions[0, intruder_index] = stack_actions(
                    actions, live_intruders, (layout.INTRUDER_ACT_SIZE,))
        result = b.step(guardian_actions, intruder_actions)
        ended = bool(result.terminated[0] or result.truncated[0])
        agents = self.agents
        obs = self._observations(agents, result.obs)
        rewards = dict.fromkeys(live_guardians, float(result.reward[0]))
        paid = result.intruder_rewards[0]  # the team's, or each its own (intruder_credit)
        rewards.update({a: float(paid[j])
                        for a, j in zip(live_intruders, intruder_index, strict=True)})
        left = self._left(agents)
        all_terminated, all_truncated = bool(result.terminated[0]), bool(result.truncated[0])
        terminated = {a: left[a] or all_terminated for a in agents}
        truncated = {a: all_truncated and not terminated[a] for a in agents}
        infos = self._infos(agents)
        self.agents = [] if ended else [a for a in agents if not left[a]]
        return obs, rewards, terminated, truncated, infos

    def _is_guardian(self, agent: str) -> bool:
        return agent in self._guardian_set

    def _roster(self, agents: list[str] | None = None
                ) -> tuple[list[str], list[int], list[str], list[int]]:
        """The guardians and intruders of ``agents`` (default: the live ones), in that order,
        with their indices; worked out again only when the agents have changed."""
        key = tuple(self.agents if agents is None else agents)
        if key != self._roster_key:
            guardians = [a for a in key if a in self._guardian_set]
            intruders = [a for a in key if a not in self._guardian_set]
            self._roster_cache = (guardians, [self._index[a] for a in guardians],
                                  intruders, [self._index[a] for a in intruders])
            self._roster_key = key
        return self._roster_cache

    def _left(self, agents: list[str]) -> dict[str, bool]:
        retired, resolved = self._batch.retired[0].tolist(), self._batch.resolved[0].tolist()
        return {a: (retired if self._is_guardian(a) else resolved)[self._index[a]] for a in agents}

    def _observations(self, agents: list[str], guardian_obs: np.ndarray
                      ) -> dict[str, np.ndarray]:
        guardian_obs = guardian_obs[0].astype(np.float32)
        intruder_obs = (self._batch.intruder_observations()[0].astype(np.float32)
                        if self.intruders else None)
        return {a: (guardian_obs if self._is_guardian(a) else intruder_obs)[self._index[a]]
                for a in agents}

    def _infos(self, agents: list[str]) -> dict[str, dict[str, Any]]:
        """Per agent, with the same keys at every step: ``time``; guardians ``locked``,
        ``alert``, ``retired``; intruders ``active``; and the episode's records so far
        (:func:`episode_summary`, read-only arrays shared by the agents: intruder j's entries are
        at index j)."""
        b = self._batch
        shared = {"time": float(b.time[0]), **self._shared_summary()}
        guardians, guardian_index, intruders, intruder_index = self._roster(agents)
        infos = {}
        if guardians:
            locked = b.lock[0].any(axis=1).tolist()
            alert, retired = b.alert_sent[0].tolist(), b.retired[0].tolist()
            for agent, i in zip(guardians, guardian_index, strict=True):
                infos[agent] = info = shared.copy()  # a copy is cheaper than a fresh dict
                info["locked"], info["alert"], info["retired"] = locked[i], alert[i], retired[i]
        if intruders:
            active = b.present[0].tolist()
            for agent, j in zip(intruders, intruder_index, strict=True):
                infos[agent] = info = shared.copy()
                info["active"] = active[j]
        return infos

    def episode_metrics(self) -> dict[str, Any]:
        """The records of the current (or just ended) episode: see :func:`episode_summary`."""
        return episode_summary(self._batch, 0)

    def _shared_summary(self) -> dict[str, Any]:
        """:meth:`episode_metrics` for the infos: read-only, since every agent's info shares it,
        and rebuilt only when a record has changed."""
        stamp = self._batch.records_stamp(0)
        if self._summary is None or stamp != self._summary_stamp:
            self._summary, self._summary_stamp = self.episode_metrics(), stamp
            for value in self._summary.values():
                if isinstance(value, np.ndarray):
                    value.flags.writeable = False
        return self._summary


def episode_summary(batch: GuardiansBatch, env: int) -> dict[str, Any]:
    """The records of environment ``env``'s episode so far, all finite: per intruder (arrays of
    length N_T) capture, capture time, capturer (−1: none), close encounter, its time and the
    relative speed then, intrusion and its time, and the payoff parts (see
    :meth:`GuardiansBatch.metrics`; times and speeds of what has not happened are
    :data:`~mozzie_envs.faces.NOT_YET`, −1); v0 of (5.6); the team payoffs J_I, J_G (6.1)."""
    m = batch.metrics()
    summary: dict[str, Any] = {k: finite(v[env]) if v.dtype.kind == "f" else v[env].copy()
                               for k, v in m.items()}
    j_intruders = float(np.sum(m["payoff"][env]))
    summary.update(v0=float(batch.config.v0), J_I=j_intruders, J_G=-j_intruders)
    return summary
