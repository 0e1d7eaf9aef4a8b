"""PettingZoo ``ParallelEnv`` face of the guardians task: the batched core at B = 1.

See :mod:`mozzie_envs.guardians_v0` for the full specification.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import logger, spaces
from pettingzoo import ParallelEnv

from mozzie_envs.core.validation import check_action
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig

RENDER_FPS = 25


class GuardiansParallelEnv(ParallelEnv):
    """N_P guardians defending O against a faster intruder (Chapter 5), acting simultaneously."""

    metadata = {
        "name": "mozzie_guardians_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": RENDER_FPS,
        "is_parallelizable": True,
    }

    def __init__(self, config: GuardiansConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any):
        self.config = GuardiansConfig.from_kwargs(config, **kwargs)
        self.possible_agents = [f"guardian_{i}" for i in range(self.config.n_guardians)]
        self.agents: list[str] = []
        self._batch = GuardiansBatch(self.config, 1)
        obs_space = spaces.Box(-np.inf, np.inf, (self._batch.obs_size,), np.float32)
        act_space = spaces.Box(-1.0, 1.0, (self._batch.act_size,), np.float32)
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: act_space for a in self.possible_agents}
        n = self.config.n_agents
        self.state_space = spaces.Box(-np.inf, np.inf, (4 * n,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        if render_mode is not None:
            from mozzie_envs.guardians.render import GuardiansRenderer

            self._renderer = GuardiansRenderer(render_mode, self.config, RENDER_FPS)

    def observation_space(self, agent: str):
        """Box(4 + 7K,): see :mod:`mozzie_envs.guardians.layout`."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        """Box(2,) (or (3,) with the alert channel) in [−1, 1]."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observations, infos) keyed by agent."""
        obs = self._batch.reset(seed=seed)[0].astype(np.float32)
        self.agents = list(self.possible_agents)
        return ({a: obs[i] for i, a in enumerate(self.agents)},
                {a: self._info(i, final=False) for i, a in enumerate(self.agents)})

    def step(self, actions: dict[str, Any]):
        """Apply one action per guardian; returns the five PettingZoo dictionaries."""
        if not self.agents:
            raise RuntimeError("step() called before reset() or after the episode ended; "
                               "call reset() first")
        unknown = set(actions) - set(self.agents)
        if unknown:
            raise ValueError(f"actions given for unknown or finished agents {sorted(unknown)}")
        shape = (self._batch.act_size,)
        stacked = np.empty((1, len(self.agents)) + shape)
        for i, agent in enumerate(self.agents):
            if agent not in actions:
                raise ValueError(f"no action given for agent {agent!r}")
            stacked[0, i] = check_action(actions[agent], shape, agent)
        result = self._batch.step(stacked)
        done = bool(result.terminated[0] or result.truncated[0])
        obs = result.obs[0].astype(np.float32)
        reward, term, trunc = float(result.reward[0]), bool(result.terminated[0]), bool(
            result.truncated[0])
        agents = self.agents
        out = ({a: obs[i] for i, a in enumerate(agents)}, {a: reward for a in agents},
               {a: term for a in agents}, {a: trunc for a in agents},
               {a: self._info(i, final=done) for i, a in enumerate(agents)})
        if done:
            self.agents = []
        return out

    def state(self) -> np.ndarray:
        """Global state: positions then velocities of every guardian and intruder (m, m/s)."""
        b = self._batch
        return np.concatenate([b.pos[0].ravel(), b.vel[0].ravel()]).astype(np.float32)

    def render(self):
        """An RGB frame in "rgb_array" mode, a window in "human" mode."""
        if self._renderer is None:
            logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        return self._renderer.render(self._batch)

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()

    def _info(self, guardian: int, final: bool) -> dict[str, Any]:
        b = self._batch
        info: dict[str, Any] = {"time": float(b.time[0]), "locked": bool(b.lock[0, guardian].any()),
                                "alert": bool(b.alert_sent[0, guardian])}
        if final:
            info["metrics"] = episode_summary(b, 0)
        return info


def episode_summary(batch: GuardiansBatch, env: int) -> dict[str, Any]:
    """Final info of one environment: capture, capture time, capturer, close encounter and the
    relative speed at the first close encounter against v0 (5.6), per intruder and overall."""
    m = batch.metrics()
    per = {k: v[env].tolist() for k, v in m.items()}
    first = {k: v[0] for k, v in per.items()}
    return {**first, "v0": batch.config.v0, "per_intruder": per}
