"""Gymnasium faces of the pursuit task: the pursuer learns, the target follows its script.

``PursuitEnv`` is the core at B = 1; ``PursuitVectorEnv`` is the core at B = ``num_envs``,
the ``vector_entry_point`` of ``mozzie/Pursuit-v0`` (so ``gymnasium.make_vec`` gets one batched
core, not B copies). See :mod:`mozzie_envs.pursuit_v0` for the specification.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mozzie_envs.core.validation import check_action, check_seed
from mozzie_envs.faces import RENDER_FPS, RenderedFace, finite
from mozzie_envs.pursuit import spaces
from mozzie_envs.pursuit.batch import ACT_DIM, PURSUER, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.pursuit.parallel import episode_metrics, pursuit_info
from mozzie_envs.pursuit.render import PursuitRenderer


def _single_agent_config(config: PursuitConfig | None, kwargs: dict[str, Any]) -> PursuitConfig:
    cfg = PursuitConfig.from_kwargs(config, **kwargs)
    if cfg.target == "agent":
        raise ValueError("target='agent' must be a scripted behaviour in the single-agent "
                         "Gymnasium env; use mozzie_envs.pursuit_v0.parallel_env() for two agents")
    return cfg


class PursuitEnv(RenderedFace, gym.Env):
    """The pursuer's single-agent task against a scripted target (Chapter 4)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, config: PursuitConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any):
        self.config = _single_agent_config(config, kwargs)
        self.observation_space = spaces.observation_space()
        self.action_space = spaces.action_space()
        self.render_mode = render_mode
        self._renderer = (None if render_mode is None else
                          PursuitRenderer(render_mode, self.config.capture_radius, RENDER_FPS))
        self._batch = PursuitBatch(self.config, 1)
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observation, info)."""
        seed = check_seed(seed)
        super().reset(seed=seed)
        obs = self._batch.reset(seed=seed)
        self._needs_reset = False
        if self._renderer is not None:
            self._renderer.reset()
            self._renderer.record(self._batch.pos[0])
        return obs[0, PURSUER].astype(np.float32), pursuit_info(self._batch, 0, "pursuer")

    def step(self, action):
        """Apply the pursuer's action; returns (obs, reward, terminated, truncated, info).

        Stepping before the first ``reset()``, or after the episode terminated or was
        truncated, raises RuntimeError: call ``reset()`` first.
        """
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode terminated "
                               "or was truncated; call reset() first")
        act = check_action(action, (ACT_DIM,), "pursuer")
        r = self._batch.step(act[None])
        if self._renderer is not None:
            self._renderer.record(self._batch.pos[0])
        terminated, truncated = bool(r.terminated[0]), bool(r.truncated[0])
        self._needs_reset = terminated or truncated
        info = pursuit_info(self._batch, 0, "pursuer")
        return (r.obs[0, PURSUER].astype(np.float32), float(r.reward[0, PURSUER]),
                terminated, truncated, info)


class PursuitVectorEnv(VectorEnv):
    """``num_envs`` pursuit tasks in one batched core, with next-step autoreset.

    As in Gymnasium's default ``AutoresetMode.NEXT_STEP``: the step after an episode ends resets
    that environment (its action is ignored) and returns the first observation of the new
    episode with reward 0. Sub-environment b reset with ``seed=s`` is seeded ``s + b``, like
    ``SyncVectorEnv``. ``infos`` holds the keys of the single environment's info, each batched
    with its ``_name`` mask as ``SyncVectorEnv`` gathers them; on the step an episode ends its
    entries are that episode's final metrics.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, config: PursuitConfig | None = None, **kwargs: Any):
        self.config = _single_agent_config(config, kwargs)
        self._batch = PursuitBatch(self.config, num_envs)
        self.num_envs = self._batch.num_envs
        self.single_observation_space = spaces.observation_space()
        self.single_action_space = spaces.action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._autoreset = np.zeros(self.num_envs, bool)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset every sub-environment; returns (observations (B, 5), infos).

        ``seed``: None, an int (sub-environment b gets ``seed + b``) or a list of one int or
        None per sub-environment (None: keep its stream), as for ``SyncVectorEnv``.
        """
        seed = check_seed(seed, self.num_envs)
        if not isinstance(seed, list):  # Gymnasium's own seeding takes an int or None only
            super().reset(seed=seed)
        obs = self._batch.reset(seed=seed)
        self._autoreset[:] = False
        return obs[:, PURSUER].astype(np.float32), self._infos()

    def step(self, actions):
        """Step all sub-environments at once (those that ended last step are reset instead)."""
        acts = check_action(actions, (self.num_envs, ACT_DIM), "pursuer")
        resetting = self._autoreset.copy()
        r = self._batch.step(acts, active=~resetting)
        reward = r.reward[:, PURSUER].copy()
        terminated, truncated = r.terminated.copy(), r.truncated.copy()
        done = terminated | truncated
        if resetting.any():
            self._batch.reset(envs=resetting)
            reward[resetting] = 0.0
            terminated[resetting] = truncated[resetting] = done[resetting] = False
        self._autoreset = done
        obs = self._batch.observations()[:, PURSUER].astype(np.float32)
        return obs, reward, terminated, truncated, self._infos()

    def _infos(self) -> dict[str, Any]:
        """The single environment's info keys as arrays (B, ...) with their all-True ``_key``
        masks, as ``SyncVectorEnv`` gathers them: every key at every step."""
        b = self._batch
        infos: dict[str, Any] = {"state": b.state.copy(), "measured": b.measured.copy(),
                                 "time": b.time.astype(float)}
        infos.update({k: finite(v) for k, v in b.metrics.items()})
        infos["captured"] = b.metrics["captured"] > 0
        for key in list(infos):
            infos["_" + key] = np.ones(self.num_envs, bool)
        return infos


__all__ = ["PursuitEnv", "PursuitVectorEnv", "episode_metrics"]
