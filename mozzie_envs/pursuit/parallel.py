"""PettingZoo ``ParallelEnv`` face of the pursuit task: the batched core at B = 1.

See :mod:`mozzie_envs.pursuit_v0` for the full specification.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from mozzie_envs.core.validation import check_action, check_seed
from mozzie_envs.faces import (
    NOT_YET,
    RENDER_FPS,
    StatefulFace,
    check_step_actions,
    parallel_metadata,
)
from mozzie_envs.pursuit import spaces
from mozzie_envs.pursuit.batch import ACT_DIM, PURSUER, TARGET, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.pursuit.render import PursuitRenderer

AGENT_INDEX = {"pursuer": PURSUER, "target": TARGET}


class PursuitParallelEnv(StatefulFace, ParallelEnv):
    """One pursuer against one target (Chapter 4), both acting simultaneously.

    Agents are ``["pursuer", "target"]`` when ``target="agent"`` (the default of this face) and
    ``["pursuer"]`` alone when the target follows a scripted behaviour.
    """

    metadata = parallel_metadata("mozzie_pursuit_v0")

    def __init__(self, config: PursuitConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any):
        if config is None:
            kwargs.setdefault("target", "agent")
        self.config = PursuitConfig.from_kwargs(config, **kwargs)
        learning_target = self.config.target == "agent"
        self.possible_agents = ["pursuer", "target"] if learning_target else ["pursuer"]
        self.agents: list[str] = []
        self.observation_spaces = {a: spaces.observation_space() for a in self.possible_agents}
        self.action_spaces = {a: spaces.action_space() for a in self.possible_agents}
        self.state_space = spaces.state_space()
        self.render_mode = render_mode
        self._renderer = (None if render_mode is None else
                          PursuitRenderer(render_mode, self.config.capture_radius, RENDER_FPS))
        self._batch = PursuitBatch(self.config, 1)

    def observation_space(self, agent: str):
        """Box(5,): [r, ṙ, rθ̇, v·ê_r, v·ê_θ] (see the module docstring)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        """Box(2,) in [−1, 1]: normalised LOS-frame acceleration [μ, σ]."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observations, infos) keyed by agent."""
        self._batch.reset(seed=check_seed(seed))
        self.agents = list(self.possible_agents)
        if self._renderer is not None:
            self._renderer.reset()
            self._renderer.record(self._batch.pos[0])
        obs = self._batch.observations()[0].astype(np.float32)
        return ({a: obs[AGENT_INDEX[a]] for a in self.agents},
                {a: pursuit_info(self._batch, 0, a) for a in self.agents})

    def step(self, actions: dict[str, Any]):
        """Apply one action per live agent; returns the five PettingZoo dictionaries.

        Actions for agents that have left are ignored; an agent never in ``possible_agents``
        raises ValueError.
        """
        check_step_actions(self.agents, self.possible_agents, actions,
                           str(self.possible_agents))
        pursuer = check_action(actions["pursuer"], (ACT_DIM,), "pursuer")[None]
        target = (check_action(actions["target"], (ACT_DIM,), "target")[None]
                  if "target" in self.agents else None)
        result = self._batch.step(pursuer, target)
        if self._renderer is not None:
            self._renderer.record(self._batch.pos[0])
        done = bool(result.terminated[0] or result.truncated[0])
        obs = result.obs[0].astype(np.float32)
        agents = self.agents
        out = (
            {a: obs[AGENT_INDEX[a]] for a in agents},
            {a: float(result.reward[0, AGENT_INDEX[a]]) for a in agents},
            {a: bool(result.terminated[0]) for a in agents},
            {a: bool(result.truncated[0]) for a in agents},
            {a: pursuit_info(self._batch, 0, a) for a in agents},
        )
        if done:
            self.agents = []
        return out

    def episode_metrics(self) -> dict[str, float | bool]:
        """The metrics of the current (or just ended) episode: see :func:`episode_metrics`."""
        return episode_metrics(self._batch, 0)


def pursuit_info(batch: PursuitBatch, env: int, agent: str) -> dict[str, Any]:
    """The ``info`` of one agent, with the same keys at every step: the true LOS ``state``
    (and the pursuer's ``measured`` one), ``time``, and the episode's metrics so far."""
    info: dict[str, Any] = {"state": batch.state[env].copy(), "time": float(batch.time[env])}
    if agent == "pursuer":
        info["measured"] = batch.measured[env].copy()
    info.update(episode_metrics(batch, env))
    return info


def episode_metrics(batch: PursuitBatch, env: int) -> dict[str, float | bool]:
    """The metrics of environment ``env``'s episode so far, as plain finite Python numbers:
    ``captured`` is a bool and ``T_cap`` is :data:`~mozzie_envs.faces.NOT_YET` (−1) until then."""
    out: dict[str, float | bool] = {k: float(v[env]) for k, v in batch.metrics.items()}
    if out["T_cap"] != out["T_cap"]:  # NaN: not captured (yet)
        out["T_cap"] = NOT_YET
    out["captured"] = bool(out["captured"])
    return out
