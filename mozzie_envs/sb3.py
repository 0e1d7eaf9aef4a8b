"""Stable-Baselines3 face: one batched core as a parameter-shared ``VecEnv``.

``SharedVecEnv(config, B)`` shows B environments × N agents of one team as B·N SB3
sub-environments ("rows"): row ``b·N + i`` is agent i of environment b. All rows share one
policy (parameter sharing) and every ``step`` is ONE call of the batched core
(:class:`~mozzie_envs.guardians.batch.GuardiansBatch` or
:class:`~mozzie_envs.pursuit.batch.PursuitBatch`), with no subprocesses and no loop over
environments or agents in the physics (the only per-row Python work is building the list of info
dicts that SB3's API requires).

Teams (``team=``):

* :class:`~mozzie_envs.guardians.config.GuardiansConfig`: ``"guardians"`` (default; N = N_P,
  reward = the guardians' team reward) or ``"intruders"`` (N = N_T, reward = the intruders'
  team reward; needs ``intruders="agents"``).
* :class:`~mozzie_envs.pursuit.config.PursuitConfig`: ``"pursuer"`` (default) or ``"target"``
  (needs ``target="agent"``); N = 1.
* :class:`~mozzie_envs.mosquito.MatingModelConfig`: ``"males"`` (default), the ``n_learners``
  learning males of :class:`~mozzie_envs.mosquito.MatingSwarm`, or ``"females"``, the
  ``n_female_learners`` learning females (the two-sided variant, one side at a time: the other
  sex must be scripted); each row's reward is its own (+1 when it couples, as in
  ``mating_swarm_v0``); an environment terminates when every female has coupled and is
  truncated at ``max_time``; an agent that couples leaves.

``opponent`` plays the other team when that team is learnable (``intruders="agents"``,
``target="agent"``, or always for ``team="intruders"``/``"target"``): any callable from the
other team's batch observations to its batch actions — guardians/intruders (B, n, D) → (B, n, A),
pursuer/target (B, 5) → (B, 2) — or an SB3 model (anything with ``predict``, wrapped in
:class:`FrozenPolicy`). If it has ``bind(config)`` (the guardian policies of ``baselines``) it is
bound once; if it has ``reset(seed=...)`` it is reset at every :meth:`SharedVecEnv.reset`.
When the other team is scripted inside the core, ``opponent`` must be None.

SB3 contract (as :class:`~stable_baselines3.common.vec_env.DummyVecEnv`):

* ``reset()`` → obs (B·N, D) float32; seeds from :meth:`SharedVecEnv.seed` (or the ``seed``
  argument) apply at that next reset only: ``seed(s)`` gives environment b the seed s + b, exactly
  as ``core.reset(seed=s)``. Reset options are not supported (the cores take none): a non-empty
  ``set_options`` raises ``ValueError`` at the next reset.
* ``step`` autoresets every environment that ended, in the same call; each done row's info has
  ``"terminal_observation"`` (its real last observation) and ``"TimeLimit.truncated"``
  (truncated and not terminated); every info has ``"TimeLimit.truncated"`` and ``"alive"``.
* rewards are float32, the row's team reward of that step (the mating males: its own); dones
  are bool.

Agents that leave mid-episode (a guardian that captured is ``retired``; a learning intruder
that is ``resolved``, i.e. captured or gone) follow one rule, since SB3 needs a fixed number of
rows: on the step it leaves, its row reports ``done=True`` with its ``terminal_observation``
(``TimeLimit.truncated=False``: it terminated), ``info["left"] = True`` and that step's team
reward. From then until its environment resets the row is *absent*: observation zeros, reward
0, ``done=False``, ``info["alive"] = False`` (its actions are ignored by the core). When the
environment ends, an absent row does not report ``done`` again (its episode already ended); it
simply gets the first observation of the new episode. ``info["alive"]`` is True when the row's
agent took part in this step (its action counted, its reward is real); mask transitions with it.
So at the end of an episode every row still in the game is done on the same step. Under
``VecMonitor``, episode returns are exact; the absent steps count towards the length of the
row's next monitored episode.

Episode info: the rows done because their environment ended carry ``info["metrics"]``, that
environment's final records, the same finite numbers the PettingZoo faces put in their infos
(guardians: :func:`~mozzie_envs.guardians.parallel.episode_summary`; pursuit:
:func:`~mozzie_envs.pursuit.parallel.episode_metrics`), like SB3's own ``info["episode"]``. The
rows of one environment share one dict: treat it as read-only, and count an environment once
with row // N.

Physics hook: with ``action_repeat = k`` the rows' action is held for k core steps. A callable
``physics_hook(obs, started, inner)`` (attribute, default None) sees every one of them: before
core step ``inner`` (0 … k − 1) of a decision it gets the observations (B, N, D) float32 the rows
have there (at ``inner = 0`` the ones the last ``reset``/``step`` returned; absent rows zeros) and
``started`` (B,), the environments whose episode began since the previous core step (all after
``reset``, the autoreset ones after a ``step``); it returns None to apply the held actions or
actions (B, N, A) for that core step. The warm start's scripted teachers step through it at
their own rate (``mozzie_train.warm_start``).

Attributes: ``get_attr(name)`` returns the batched core's attribute (e.g. ``"config"``,
``"retired"``, ``"time"``), else this VecEnv's own (e.g. ``"team"``, ``"render_mode"``), the same
object for every requested index; ``set_attr`` sets it on the core (all rows at once: it
refuses a strict subset of indices); ``env_method(name, ...)`` calls the core's method ONCE
and returns its result for every requested index (``reset``/``step`` are refused: use the
VecEnv's own, which keep the row bookkeeping); ``env_is_wrapped`` is False everywhere (no Gym
wrappers); ``render`` returns None.

Example::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from mozzie_envs.guardians import GuardiansConfig
    from mozzie_envs.sb3 import SharedVecEnv

    venv = VecMonitor(SharedVecEnv(GuardiansConfig(), num_envs=32, seed=0))
    PPO("MlpPolicy", venv, n_steps=64).learn(20_000)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from mozzie_envs.core.validation import check_seed, real_array, require_int
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.sb3_cores import _make_core

BatchPolicy = Callable[[np.ndarray], np.ndarray]
_ALIVE = {"alive": True, "TimeLimit.truncated": False}
_ABSENT = {"alive": False, "TimeLimit.truncated": False}


class FrozenPolicy:
    """A trained SB3 model as a batch policy: obs (..., D) → actions (..., A).

    Wraps anything with ``predict(obs, deterministic=...)`` (an SB3 algorithm or policy); the
    leading axes are flattened for ``predict`` and restored afterwards. With
    ``action_repeat=k`` the model decides every k-th call and its action is held in between
    (a zero-order hold, as ``SharedVecEnv(action_repeat=k)`` trains it); ``reset()`` makes the
    next call a decision, so the batch's environments must start their episodes together (as
    the evaluation loops do).
    """

    def __init__(self, model: Any, deterministic: bool = True, action_repeat: int = 1):
        if not callable(getattr(model, "predict", None)):
            raise ValueError(f"model={model!r} must have a predict(obs, deterministic) method")
        self.model = model
        self.deterministic = deterministic
        self.action_repeat = _check_repeat(action_repeat)
        self._held: np.ndarray | None = None
        self._calls = 0

    def reset(self, seed: int | None = None) -> FrozenPolicy:
        """Start new episodes: the next call decides afresh."""
        self._held, self._calls = None, 0
        return self

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        decide = (self._calls % self.action_repeat == 0 or self._held is None
                  or self._held.shape[:-1] != obs.shape[:-1])
        self._calls += 1
        if not decide:
            return self._held
        actions, _ = self.model.predict(obs.reshape(-1, obs.shape[-1]),
                                        deterministic=self.deterministic)
        actions = np.asarray(actions, dtype=np.float64).reshape(obs.shape[:-1] + (-1,))
        if self.action_repeat > 1:
            self._held = actions
        return actions

    def __deepcopy__(self, memo: dict) -> FrozenPolicy:
        # Evaluation copies its policies per chunk: the copies share the (read-only) model.
        return FrozenPolicy(self.model, self.deterministic, self.action_repeat)

    def __repr__(self) -> str:
        return f"FrozenPolicy({type(self.model).__name__})"


# --------------------------------------------------------------------------------- the VecEnv
class SharedVecEnv(VecEnv):
    """B environments × N agents of one team as a B·N-row SB3 ``VecEnv`` (one core call/step).

    See the module docstring for teams, the opponent, the leaving-agent rule and the attribute
    semantics. ``seed`` (optional) is applied at the first :meth:`reset`, like :meth:`seed`.
    """

    def __init__(self, config: GuardiansConfig | PursuitConfig, num_envs: int,
                 team: str | None = None, opponent: BatchPolicy | Any | None = None,
                 seed: int | None = None, action_repeat: int = 1):
        num_envs = require_int("num_envs", num_envs, 1)
        self._core = _make_core(config, num_envs, team)
        self.team = self._core.team
        self.batch = self._core.batch
        self.num_batch_envs = num_envs
        self.agents_per_env = self._core.n_agents
        self.opponent = self._check_opponent(opponent, config)
        self.action_repeat = _check_repeat(action_repeat)
        self.render_mode = None  # read by VecEnv.__init__ through get_attr
        obs_space = spaces.Box(-np.inf, np.inf, (self._core.obs_size,), np.float32)
        act_space = spaces.Box(-1.0, 1.0, (self._core.act_size,), np.float32)
        super().__init__(num_envs * self.agents_per_env, obs_space, act_space)
        self._alive = np.ones((num_envs, self.agents_per_env), bool)
        self._actions: np.ndarray | None = None
        self._was_reset = False
        self._opponent_seeds: np.random.Generator | None = None
        self.physics_hook: Callable[[np.ndarray, np.ndarray, int], np.ndarray | None] | None = None
        self._started = np.ones(num_envs, bool)  # episodes begun since the last core step
        self._last_obs: np.ndarray | None = None  # what the rows see before the next core step
        if seed is not None:
            self.seed(seed)

    @property
    def config(self) -> GuardiansConfig | PursuitConfig:
        """The core's configuration (``get_attr("config")`` gives the same object)."""
        return self.batch.config

    def _check_opponent(self, opponent: Any, config: Any) -> BatchPolicy | None:
        other = {"guardians": "intruders", "intruders": "guardians", "pursuer": "target",
                 "target": "pursuer"}.get(self.team, "other agents")
        if not self._core.opponent_learnable:
            if opponent is not None:
                raise ValueError(f"opponent={opponent!r} must be None: the {other} are scripted "
                                 "inside the core for this config")
            return None
        if opponent is None:
            raise ValueError(f"opponent=None: the {other} are learnable agents in this config, so "
                             f"team={self.team!r} needs an opponent policy for them (a callable "
                             "batch-obs -> batch-actions, or an SB3 model)")
        if callable(getattr(opponent, "predict", None)) and not isinstance(opponent, FrozenPolicy):
            opponent = FrozenPolicy(opponent)
        elif not callable(opponent):
            raise ValueError(f"opponent={opponent!r} must be a callable batch-obs -> "
                             "batch-actions or have a predict(obs, deterministic) method")
        bind = getattr(opponent, "bind", None)
        if callable(bind):  # the scripted guardian policies of baselines/ need the config
            bound = bind(config)
            opponent = bound if callable(bound) else opponent
        return opponent

    # -------------------------------------------------------------------------- seeding/reset
    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seeds for the next reset: environment b (rows b·N … b·N + N − 1) gets seed + b."""
        if seed is None:
            # As VecEnv.seed: the global RNG (so SB3's set_random_seed governs it) draws one.
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))  # noqa: NPY002
        seed = check_seed(seed)
        n = self.agents_per_env
        self._seeds = [int(seed) + row // n for row in range(self.num_envs)]
        return list(self._seeds)

    def reset(self) -> VecEnvObs:
        """Reset every environment; returns observations (B·N, D) float32."""
        # The seed of environment b is the one of its first row, b·N.
        env_seeds = list(self._seeds[::self.agents_per_env])
        options = [opt for opt in self._options if opt]
        self._reset_seeds()
        self._reset_options()
        if options:
            raise ValueError(f"options={options[0]!r}: reset options are not supported by the "
                             "batched cores (set them in the config instead)")
        seeds = (None if all(s is None for s in env_seeds)
                 else [None if s is None else int(s) for s in env_seeds])
        self._core.reset(seeds)
        self._reset_opponent(env_seeds)
        self._alive = self._core.alive().copy()
        self._actions = None
        self._was_reset = True
        self.reset_infos = [{"alive": True} for _ in range(self.num_envs)]
        self._started = np.ones(self.num_batch_envs, bool)
        self._last_obs = self._core.observations().astype(np.float32).reshape(self.num_envs, -1)
        return self._last_obs

    def _reset_opponent(self, env_seeds: list[int | None]) -> None:
        reset = getattr(self.opponent, "reset", None)
        if not callable(reset):
            return
        given = [s for s in env_seeds if s is not None]
        if given:
            seed = int(given[0])
            self._opponent_seeds = np.random.default_rng(seed)
        elif self._opponent_seeds is not None:  # later unseeded resets stay reproducible
            seed = int(self._opponent_seeds.integers(2**31))
        else:
            seed = None
        reset(seed=seed)

    # ---------------------------------------------------------------------------------- step
    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (B·N, A) of the next step: exactly that shape, one row per row
        (as SB3 passes a Box action); anything else, even of the same size, raises."""
        arr = real_array(actions, "actions")
        shape = (self.num_envs, self._core.act_size)
        if arr.shape != shape:
            raise ValueError(f"actions have shape {arr.shape}, but should have shape {shape} "
                             "(one row per agent of each environment)")
        if not np.isfinite(arr).all():
            raise ValueError("actions contain NaN or inf")
        self._actions = arr

    def step_wait(self) -> VecEnvStepReturn:
        """One core step for all rows, autoreset of finished environments, SB3 infos."""
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        core, n_envs, n = self._core, self.num_batch_envs, self.agents_per_env
        actions, self._actions = self._actions.reshape(n_envs, n, -1), None
        before = self._alive
        reward, terminated, truncated, left, summaries, obs = self._repeat(actions, before)
        env_done = terminated | truncated
        done = left | (before & env_done[:, None])
        rewards = np.where(before, reward, 0.0).astype(np.float32).reshape(-1)
        # Copying two template dicts is the cheapest way to build SB3's list of B·N dicts.
        infos = [_ALIVE.copy() if a else _ABSENT.copy() for a in before.reshape(-1).tolist()]
        if done.any():
            self._finish_rows(infos, obs, done, left, terminated, summaries)
        absent = ~before | left  # including the rows that left in this step
        if absent.any():
            obs[absent] = 0.0
        if env_done.any():
            core.reset(None, envs=env_done)  # no seed: each env continues its own streams
            obs[env_done] = core.observations()[env_done]
            for row in np.flatnonzero(np.repeat(env_done, n)).tolist():
                self.reset_infos[row] = {"alive": True}
        self._alive = core.alive().copy()
        self._started = env_done
        self._last_obs = obs.reshape(self.num_envs, -1)
        return self._last_obs, rewards, done.reshape(-1), infos

    def _repeat(self, actions: np.ndarray, before: np.ndarray):
        """``action_repeat`` core steps with the same actions (the opponent decides each step).

        A row's reward is summed while it is in the game; an environment that ends (or a row
        that leaves) at an inner step is settled there: its terminal observation and summary are
        read at that step and later steps do not count for it (the core keeps stepping it, as
        a batch must, until the environment is reset after the last inner step). Returns the
        summed rewards (B, N), terminated/truncated (B,), the rows that left (B, N), the
        summaries of the environments that ended and the observations (B, N, D): each ended
        environment's and each leaving row's as of its settling step.
        """
        core, shape = self._core, before.shape
        reward_sum = np.zeros(shape)
        terminated = np.zeros(shape[0], bool)
        truncated = np.zeros(shape[0], bool)
        left = np.zeros(shape, bool)
        summaries: dict[int, dict[str, Any]] = {}
        obs = None
        hook = self.physics_hook
        seen = None if hook is None else self._last_obs.reshape(shape + (-1,))
        for inner in range(self.action_repeat):
            applied = actions if hook is None else self._hooked(hook, seen, inner, actions)
            reward, term, trunc = core.step(applied, self._opponent_actions_for_step())
            settled = terminated | truncated
            live = before & ~left & ~settled[:, None]
            per_row = reward if reward.ndim == 2 else reward[:, None]  # own or team reward
            reward_sum += np.where(live, per_row, 0.0)
            now = core.observations().astype(np.float32)  # a fresh array: safe to edit below
            if hook is not None:  # as a step would return it: absent rows zeros
                seen = np.where(core.alive()[..., None], now, np.float32(0.0))
            newly_left = live & ~core.alive()
            ended = (term | trunc) & ~settled
            if obs is None:
                obs = now
            else:  # only the rows still open take this step's observation
                open_rows = ~settled[:, None] & ~left
                obs = np.where(open_rows[..., None], now, obs)
            terminated |= term & ~settled
            truncated |= trunc & ~term & ~settled
            left |= newly_left
            if ended.any():
                summaries.update(core.summaries(np.flatnonzero(ended)))
            if (terminated | truncated | ~(before & ~left).any(axis=1)).all():
                break
        return reward_sum, terminated, truncated, left, summaries, obs

    def _hooked(self, hook: Callable[..., np.ndarray | None], seen: np.ndarray, inner: int,
                held: np.ndarray) -> np.ndarray:
        """The actions of core step ``inner``: the physics hook's, or the held ones (None)."""
        started = self._started if inner == 0 else np.zeros_like(self._started)
        actions = hook(seen, started, inner)
        if actions is None:
            return held
        actions = real_array(actions, "physics hook actions")
        if actions.shape != held.shape or not np.isfinite(actions).all():
            raise ValueError(f"physics hook returned actions shaped {actions.shape}, but the "
                             f"rows need finite actions shaped {held.shape}")
        return actions

    def _finish_rows(self, infos: list[dict[str, Any]], obs: np.ndarray, done: np.ndarray,
                     left: np.ndarray, terminated: np.ndarray,
                     summaries: dict[int, dict[str, Any]]) -> None:
        """Terminal observation, truncation flag and metrics for the done rows (before reset)."""
        n = self.agents_per_env
        rows = np.flatnonzero(done)
        terminal = obs.reshape(self.num_envs, -1)[rows]  # a copy: later zeroing/reset won't touch
        row_terminated = (left | terminated[:, None]).reshape(-1)[rows].tolist()
        row_left = left.reshape(-1)[rows].tolist()
        for k, row in enumerate(rows.tolist()):
            info = infos[row]
            info["terminal_observation"] = terminal[k]
            info["TimeLimit.truncated"] = not row_terminated[k]
            if row_left[k]:
                info["left"] = True
            summary = summaries.get(row // n)
            if summary is not None:
                info["metrics"] = summary

    def _opponent_actions_for_step(self) -> np.ndarray | None:
        if self.opponent is None:
            return None
        actions = real_array(self.opponent(self._core.opponent_observations()),
                             "opponent actions")
        shape = self._core.opponent_shape
        if actions.shape != shape:
            raise ValueError(f"opponent returned actions shaped {actions.shape}, but the other "
                             f"team needs {shape}")
        if not np.isfinite(actions).all():
            raise ValueError("opponent returned NaN or inf actions")
        return actions

    # ------------------------------------------------------------------------- SB3 plumbing
    def close(self) -> None:
        """Nothing to release: the core lives in this process."""

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """Not supported: returns None (use the PettingZoo/Gymnasium faces to render)."""
        return None

    def get_images(self) -> list[np.ndarray | None]:
        """No images: one None per row."""
        return [None] * self.num_envs

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The core's attribute (else this VecEnv's), the same object for each index."""
        rows = self._rows(indices)
        if hasattr(self.batch, attr_name):
            value = getattr(self.batch, attr_name)
        elif attr_name in self.__dict__ or hasattr(type(self), attr_name):
            value = getattr(self, attr_name)
        else:
            raise AttributeError(f"neither the batched core nor SharedVecEnv has {attr_name!r}")
        return [value] * len(rows)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the core; all rows share it, so indices must cover every row."""
        rows = self._rows(indices)
        if len(set(rows)) != self.num_envs:
            raise ValueError(f"indices={indices!r}: all {self.num_envs} rows share one batched "
                             "core, so set_attr can only set an attribute for all of them")
        if attr_name == "render_mode" or (attr_name in self.__dict__
                                          and not hasattr(self.batch, attr_name)):
            setattr(self, attr_name, value)
        else:
            setattr(self.batch, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of the core once; its result is returned for every requested index."""
        rows = self._rows(indices)
        if method_name in ("reset", "step"):
            raise ValueError(f"method_name={method_name!r}: call the VecEnv's own {method_name}() "
                             "so that the rows' bookkeeping stays consistent")
        method = getattr(self.batch, method_name, None)
        if not callable(method):
            raise AttributeError(f"the batched core has no method {method_name!r}")
        result = method(*method_args, **method_kwargs)
        return [result] * len(rows)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        """No Gymnasium wrappers are involved: False for each index."""
        return [False] * len(self._rows(indices))

    def _rows(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        items: Iterable[Any] = ([indices] if isinstance(indices, (int, np.integer))
                                else indices)
        rows = [int(i) for i in items]
        bad = [i for i in rows if not 0 <= i < self.num_envs]
        if bad:
            raise ValueError(f"indices={indices!r} must lie in [0, {self.num_envs}); got {bad}")
        return rows

    def __repr__(self) -> str:
        return (f"SharedVecEnv(team={self.team!r}, num_envs={self.num_batch_envs} x "
                f"{self.agents_per_env} agents = {self.num_envs} rows)")


def _check_repeat(action_repeat: Any) -> int:
    return require_int("action_repeat", action_repeat, 1)


__all__ = ["FrozenPolicy", "SharedVecEnv"]
