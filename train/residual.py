"""Training a residual policy: PPO learns a bounded correction on top of a scripted base.

The hyperparameter ``residual`` (a mapping, see ``train/hyperparams/residual/``) makes
:func:`mozzie_train.sb3.train` wrap the training environment in :class:`ResidualVecEnv`. The
base (``"planner"``: the side's model-based reference,
:func:`mozzie_eval.ceiling.planner_teacher`; or any scripted spec of the learning team) is
stepped at every physics step through :class:`~mozzie_envs.sb3.SharedVecEnv`'s physics hook,
its memory restarted per row when that row's episode begins, and the action applied is
:func:`mozzie_envs.residual.compose` of its action and the model's. The model's action head
starts at exactly 0 (:func:`zero_residual`), so the first validation (timestep 0) scores the
base itself; it is kept on the learning curve but never becomes ``best_model.zip``, which is
always a trained correction. With ``critic_timesteps`` only the value function learns at first
(:class:`~mozzie_train.warm_start.FrozenActor`, Silver et al. 2018's critic burn-in), so that
the first corrections follow advantages of a critic that knows the base's returns. The
settings travel in the saved model
(:data:`~mozzie_envs.residual.RESIDUAL_ATTRIBUTE`), so evaluation plays the composed policy.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnvWrapper

from mozzie_envs.core.validation import require_range
from mozzie_envs.residual import RESIDUAL_ATTRIBUTE, compose
from mozzie_envs.sb3 import SharedVecEnv
from mozzie_train.warm_start import (
    act_on_rows,
    check_team_specs,
    ppo_settings,
    require_integers,
)

#: Keys of the ``residual`` hyperparameter and their defaults.
RESIDUAL_DEFAULTS: dict[str, Any] = {
    "base": None,   # scripted spec of the learning team, "planner", or {team: spec} (required)
    "scale": 0.2,   # the correction's bound, in the action's normalised units
    "critic_timesteps": 0,  # PPO timesteps during which only the critic learns (burn-in)
}


def check_residual(value: Any, algo: str, warm: Any = None) -> dict[str, Any] | None:
    """The ``residual`` hyperparameter with its defaults (None stays None); ValueError names a
    key that is unknown, missing or out of range, an algorithm other than PPO, or a warm start
    beside it (both would drive the same physics hook)."""
    out = ppo_settings(value, RESIDUAL_DEFAULTS, "residual", algo,
                       "a residual policy is trained with")
    if out is None:
        return None
    if warm is not None:
        raise ValueError("residual and warm_start cannot be combined: a residual starts at its "
                         "base already (drop warm_start, or residual)")
    check_team_specs(out["base"], "residual.base",
                     "a scripted policy spec of the learning team or 'planner', or a mapping of "
                     "team names to such (a game's two teams)")
    out["scale"] = require_range("residual.scale", out["scale"], 1e-3, 2.0)
    require_integers(out, "residual", (("critic_timesteps", 0),))
    return out


def zero_residual(model: Any, base: str, scale: float) -> None:
    """Start ``model`` (PPO) at the base itself: the mean action's layer set to 0, and the
    settings recorded on the model (:data:`RESIDUAL_ATTRIBUTE`) so that they are saved."""
    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
    setattr(model, RESIDUAL_ATTRIBUTE, {"base": str(base), "scale": float(scale)})


class ResidualVecEnv(VecEnvWrapper):
    """A :class:`SharedVecEnv` whose rows' actions are corrections to ``base``'s (a bound
    scripted batch policy of the learning team), composed at every physics step.

    The wrapper becomes the environment's physics hook (ValueError if another holds it): before
    each core step the base acts on the rows' observations, after ``base.reset_rows`` restarted
    the rows whose episode began (a base without ``reset_rows`` must be memoryless), and the
    composed actions are the ones applied. The base's RNG is the caller's (bind and reset it
    with the run's seed before training).
    """

    def __init__(self, venv: Any, base: Any, scale: float):
        env = getattr(venv, "unwrapped", venv)
        if not isinstance(env, SharedVecEnv):
            raise ValueError(f"venv={venv!r}: a residual's base is stepped through a "
                             "SharedVecEnv's physics hook, and this environment is not one")
        if env.physics_hook is not None:
            raise ValueError(f"physics_hook={env.physics_hook!r}: the environment is already "
                             "hooked, and one hook steps one base policy")
        super().__init__(venv)
        self.base, self.scale, self.env = base, float(scale), env
        self._residual: np.ndarray | None = None
        env.physics_hook = self._hook

    def reset(self) -> np.ndarray:
        # The inner reset marks every row as started: the hook restarts the base's memory.
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self._residual = np.asarray(actions, np.float32)
        self.venv.step_async(actions)

    def step_wait(self):
        return self.venv.step_wait()

    def _hook(self, obs: np.ndarray, started: np.ndarray, inner: int) -> np.ndarray:
        """The physics hook: the composed actions (B, N, A) for observations (B, N, D)."""
        envs, n, _ = obs.shape
        base = act_on_rows(self.base, obs, started)
        return compose(base, self._residual, self.scale).reshape(envs, n, -1)

    def close(self) -> None:
        if self.env.physics_hook == self._hook:
            self.env.physics_hook = None
        self.venv.close()
