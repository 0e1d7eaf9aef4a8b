"""RLlib face: the benchmark tasks as RLlib multi-agent environments, plain or batched.

Needs RLlib (``pip install "mozzie-envs[rllib]"``; ray 2.61 pins gymnasium 1.2.2, so use an
environment of its own). Two ways to give a task of :mod:`mozzie_envs.tasks` to RLlib's new API
stack, both with the task's ``action_repeat`` (the learners decide every k steps, the action is
held in between, as :class:`~mozzie_envs.sb3.SharedVecEnv` trains them):

* **plain** — :func:`make_plain_env`: the task's PettingZoo ``ParallelEnv`` (one environment,
  B = 1) under :class:`ActionRepeat`, wrapped in RLlib's ``ParallelPettingZooEnv``
  (:class:`TaskPettingZooEnv`). RLlib's ``MultiAgentEnvRunner`` then runs
  ``num_envs_per_env_runner`` Python copies of it in its ``SyncVectorMultiAgentEnv``.
* **batched** — :class:`BatchedTaskVectorEnv`: one batched core (``GuardiansBatch``,
  ``PursuitBatch``, ``MatingSwarm``) for all B = ``num_envs_per_env_runner`` environments of an
  env runner, a ``VectorMultiAgentEnv`` whose ``step`` is ``action_repeat`` core calls for the
  whole batch. Select it with ``config.env_runners(env_runner_cls=BatchedEnvRunner)``.

Why a runner class: RLlib 2.61 has no configuration switch for a native vector multi-agent
env. ``MultiAgentEnvRunner.make_env`` (``ray/rllib/env/multi_agent_env_runner.py``, the
``self.env = make_vec("rllib-multi-agent-env-v0", ...)`` call, line 876) always builds the
vector env with ``ray.rllib.env.vector.registration.make_vec``, which accepts only
``vectorization_mode="sync"`` (``registration.py`` line 75: "For `MultiAgentEnv` only
synchronous environment vectorization is implemented") and makes ``num_envs`` copies of the
single env (``SyncVectorMultiAgentEnv``, a Python loop over them in ``step``). The runner itself
only needs a ``VectorMultiAgentEnv``: :class:`BatchedEnvRunner` overrides ``make_env`` alone.

Agents and policies: agent ids are the faces' (``guardian_0``, ``intruder_0``, ``pursuer``,
``target``, ``male_0``, ``female_0``, …); :func:`policy_mapping_fn` maps each to its team by the
kind before the underscore (``guardian`` → ``"guardians"``, ``intruder`` → ``"intruders"``,
``pursuer`` → ``"pursuer"``, ``male`` → ``"males"``, …), so every agent of a team shares one
policy (parameter sharing), and in the game each team is a policy. Scripted sides stay inside
the environment. :func:`learning_teams` lists a task's policies with their spaces.

Contract of :class:`BatchedTaskVectorEnv` (as RLlib's ``SyncVectorMultiAgentEnv``):
``reset(seed=s)`` seeds environment b with ``s + b`` (so it equals B plain envs seeded
``s, s + 1, …``); ``step(actions)`` takes one dict of actions per environment and returns lists
of per-environment dicts (observations, rewards, terminateds, truncateds with ``"__all__"``,
infos); autoreset is ``"next_step"``: an environment that ended is reset at the next ``step``,
which ignores its actions and returns its first observation with zero rewards. Rewards are the
faces' (a team's shared reward, the pursuit and mating agents' own), summed over the inner
steps of the action repeat while the agent is in the game; an agent that leaves (a guardian that
captured, a resolved intruder, a male that coupled) reports ``terminated`` with its observation
of the step it left and then no longer appears. ``"__all__"`` is set when the environment ended
or all its agents have left. Infos are empty dicts (the plain path's per-agent infos cost more
than the step; episode records are in ``core`` for callbacks).

Equivalence (``tests/test_rllib_train.py``): under the same seed and actions the batched env
gives the plain path's observations, rewards, terminateds and truncateds exactly, for each
environment's first episode. Later episodes of pursuit stay exact (the finished environment's
extra step draws nothing: the core's ``active`` mask); for the guardians and the mating swarm
the batch steps a finished environment once more (a batch steps all its environments) before
resetting it, and that step draws from its streams where the dynamics are random (the mating
noise, alert drops), so its next episodes are other (equally valid, reproducible) draws.

The only per-agent Python work in ``step`` is converting RLlib's list of per-environment
action dicts into the core's arrays and its arrays back into dicts, which RLlib's API requires
(as SharedVecEnv builds SB3's list of info dicts); the physics is one core call per inner step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from ray.rllib.env.env_context import EnvContext
    from ray.rllib.env.multi_agent_env import MultiAgentEnv
    from ray.rllib.env.multi_agent_env_runner import MultiAgentEnvRunner
    from ray.rllib.env.vector.vector_multi_agent_env import VectorMultiAgentEnv
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
except ImportError as err:  # pragma: no cover - exercised in the dev environment only
    raise ImportError(
        "mozzie_envs.rllib needs RLlib: pip install 'mozzie-envs[rllib]' (ray[rllib] 2.61 pins "
        "gymnasium 1.2.2, so install it in an environment of its own)") from err

from gymnasium import spaces

from mozzie_envs.core.validation import check_seed, require_int, stack_actions
from mozzie_envs.guardians import layout
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.mosquito.mating import MatingModelConfig, MatingSwarm
from mozzie_envs.pursuit.batch import ACT_DIM, OBS_DIM, PURSUER, TARGET, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.tasks import Task, get_task

#: Agent kind (the id before its first underscore) -> the team (policy id) it belongs to.
KIND_TEAMS = {"guardian": "guardians", "intruder": "intruders", "pursuer": "pursuer",
              "target": "target", "male": "males", "female": "females"}


def team_of(agent_id: Any) -> str:
    """The team (policy id) of an agent id: ``"guardian_3"`` -> ``"guardians"``."""
    kind = str(agent_id).split("_", 1)[0]
    if kind not in KIND_TEAMS:
        raise ValueError(f"agent_id={agent_id!r}: its kind {kind!r} must be one of "
                         f"{sorted(KIND_TEAMS)}")
    return KIND_TEAMS[kind]


def policy_mapping_fn(agent_id: Any, episode: Any = None, **kwargs: Any) -> str:
    """RLlib's agent -> module mapping: one shared policy per team (:func:`team_of`)."""
    return team_of(agent_id)


def resolve_task(task: Task | str) -> Task:
    """A :class:`Task` from a task or its name/id (ValueError naming ``task`` otherwise)."""
    if isinstance(task, Task):
        return task
    if not isinstance(task, str):
        raise ValueError(f"task={task!r} must be a task name or id (mozzie_envs.tasks)")
    return get_task(task)


def parallel_env_for(config: Any) -> Any:
    """The PettingZoo ``ParallelEnv`` face of an environment configuration (B = 1)."""
    if isinstance(config, GuardiansConfig):
        from mozzie_envs.guardians.parallel import GuardiansParallelEnv

        return GuardiansParallelEnv(config)
    if isinstance(config, PursuitConfig):
        from mozzie_envs.pursuit.parallel import PursuitParallelEnv

        return PursuitParallelEnv(config)
    if isinstance(config, MatingModelConfig):
        from mozzie_envs.mating_swarm_v0 import MatingSwarmParallelEnv

        return MatingSwarmParallelEnv(config)
    raise ValueError(f"config={config!r} must be a GuardiansConfig, a PursuitConfig or a "
                     "MatingModelConfig")


def learning_teams(task: Task | str) -> dict[str, tuple[spaces.Box, spaces.Box]]:
    """The task's teams that RLlib trains (policy id -> (observation space, action space)),
    in the order of the environment's agents; the scripted sides are inside the env."""
    env = parallel_env_for(resolve_task(task).config)
    out: dict[str, tuple[spaces.Box, spaces.Box]] = {}
    for agent in env.possible_agents:
        out.setdefault(team_of(agent), (env.observation_space(agent), env.action_space(agent)))
    return out


# ------------------------------------------------------------------------------ plain path
class ActionRepeat:
    """A PettingZoo ``ParallelEnv`` deciding every ``repeat`` steps: ``step`` applies the same
    actions ``repeat`` times (or until the episode ends) and returns per agent that was live at
    its start: the summed reward, the observation of its last step in the game (the step it
    left for one that leaves), and its terminated/truncated flags and info as of then."""

    def __init__(self, env: Any, repeat: int):
        self.env = env
        self.repeat = require_int("action_repeat", repeat, 1)
        self.possible_agents = list(env.possible_agents)
        self.metadata = getattr(env, "metadata", {})
        self.render_mode = getattr(env, "render_mode", None)

    @property
    def agents(self) -> list[str]:
        """The agents still in the game."""
        return self.env.agents

    @property
    def unwrapped(self) -> Any:
        """The wrapped face."""
        return self.env

    def observation_space(self, agent: str) -> spaces.Space:
        """The face's observation space of ``agent``."""
        return self.env.observation_space(agent)

    def action_space(self, agent: str) -> spaces.Space:
        """The face's action space of ``agent``."""
        return self.env.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """The face's reset."""
        return self.env.reset(seed=seed, options=options)

    def step(self, actions: dict[str, Any]):
        """``repeat`` face steps with ``actions`` (the face ignores those of departed agents)."""
        obs, rewards, terminated, truncated, infos = {}, {}, {}, {}, {}
        for _ in range(self.repeat):
            o, r, te, tr, inf = self.env.step(actions)
            obs.update(o)
            terminated.update(te)
            truncated.update(tr)
            infos.update(inf)
            for agent, value in r.items():
                rewards[agent] = rewards.get(agent, 0.0) + value
            if not self.env.agents:
                break
        return obs, rewards, terminated, truncated, infos

    def render(self) -> Any:
        """The face's render."""
        return self.env.render()

    def close(self) -> None:
        """Close the face."""
        self.env.close()


class TaskPettingZooEnv(ParallelPettingZooEnv):
    """RLlib's ``ParallelPettingZooEnv`` whose ``"__all__"`` flags also end an episode whose
    agents end in different ways on one step (some captured, the rest truncated): RLlib's own
    sets ``"__all__"`` only when every agent is terminated, or every one truncated, so such an
    episode would never end for RLlib while the face has ended it."""

    def step(self, action_dict: dict[str, Any]):
        """The wrapped face's step with consistent ``"__all__"`` flags."""
        obs, rewards, terminated, truncated, infos = self.par_env.step(action_dict)
        all_terminated = all(terminated.values())
        terminated["__all__"] = all_terminated
        truncated["__all__"] = not all_terminated and not self.par_env.agents
        return obs, rewards, terminated, truncated, infos


def make_plain_env(env_config: dict[str, Any] | None = None) -> TaskPettingZooEnv:
    """RLlib env creator of the plain path: ``env_config["task"]`` (name or id) as
    :class:`TaskPettingZooEnv` over :class:`ActionRepeat` of the task's parallel face."""
    task = resolve_task(dict(env_config or {}).get("task", ""))
    return TaskPettingZooEnv(ActionRepeat(parallel_env_for(task.config), task.action_repeat))


# ------------------------------------------------------------------------ core adapters
class _TeamRows:
    """One learning team of a batched core: its agent ids and spaces."""

    def __init__(self, name: str, ids: list[str], obs_size: int, act_size: int):
        self.name, self.ids, self.n = name, list(ids), len(ids)
        self.obs_space = spaces.Box(-np.inf, np.inf, (obs_size,), np.float32)
        self.act_space = spaces.Box(-1.0, 1.0, (act_size,), np.float32)
        self.act_size = act_size


class _GuardiansTeams:
    """GuardiansBatch seen by RLlib: the guardians, and the intruders when they are agents."""

    def __init__(self, config: GuardiansConfig, num_envs: int):
        self.batch = b = GuardiansBatch(config, num_envs, copy=False)
        self.teams = [_TeamRows("guardians", [f"guardian_{i}" for i in range(b.n_guardians)],
                                b.obs_size, b.act_size)]
        self.learning_intruders = config.intruders == "agents"
        if self.learning_intruders:
            self.teams.append(_TeamRows("intruders",
                                        [f"intruder_{j}" for j in range(b.n_intruders)],
                                        b.intruder_obs_size, layout.INTRUDER_ACT_SIZE))
        self._obs: np.ndarray | None = None

    def reset(self, seed: Any, envs: np.ndarray | None) -> None:
        self._obs = self.batch.reset(seed=seed, envs=envs)

    def step(self, actions: list[np.ndarray], active: np.ndarray):
        r = self.batch.step(actions[0], actions[1] if self.learning_intruders else None)
        self._obs = r.obs
        n_g = self.teams[0].n
        rewards = [np.broadcast_to(r.reward[:, None], (r.reward.shape[0], n_g))]
        if self.learning_intruders:
            rewards.append(r.intruder_rewards)  # the team's, or each its own (intruder_credit)
        return rewards, r.terminated, r.truncated

    def observations(self) -> list[np.ndarray]:
        out = [self._obs.astype(np.float32)]
        if self.learning_intruders:
            out.append(self.batch.intruder_observations().astype(np.float32))
        return out

    def alive(self) -> list[np.ndarray]:
        out = [~self.batch.retired]
        if self.learning_intruders:
            out.append(~self.batch.resolved)
        return out


class _PursuitTeams:
    """PursuitBatch seen by RLlib: the pursuer, and the target when it is an agent."""

    def __init__(self, config: PursuitConfig, num_envs: int):
        self.batch = PursuitBatch(config, num_envs)
        self.learning_target = config.target == "agent"
        self.teams = [_TeamRows("pursuer", ["pursuer"], OBS_DIM, ACT_DIM)]
        if self.learning_target:
            self.teams.append(_TeamRows("target", ["target"], OBS_DIM, ACT_DIM))
        self._obs = np.zeros((num_envs, 2, OBS_DIM))
        self._alive = np.ones((num_envs, 1), bool)

    def reset(self, seed: Any, envs: np.ndarray | None) -> None:
        self._obs = self.batch.reset(seed=seed, envs=envs)

    def step(self, actions: list[np.ndarray], active: np.ndarray):
        target = actions[1][:, 0] if self.learning_target else None
        # active: a finished environment's extra step draws nothing, so its reset stays exact.
        r = self.batch.step(actions[0][:, 0], target, active=active)
        self._obs = r.obs
        rewards = [r.reward[:, PURSUER:PURSUER + 1]]
        if self.learning_target:
            rewards.append(r.reward[:, TARGET:TARGET + 1])
        return rewards, r.terminated, r.truncated

    def observations(self) -> list[np.ndarray]:
        obs = self._obs.astype(np.float32)
        out = [obs[:, PURSUER:PURSUER + 1]]
        if self.learning_target:
            out.append(obs[:, TARGET:TARGET + 1])
        return out

    def alive(self) -> list[np.ndarray]:
        return [self._alive] * len(self.teams)


class _MatingTeams:
    """MatingSwarm seen by RLlib: the learning males and the learning females (own rewards:
    +1 on coupling; an episode ends when every female has coupled or at ``max_time``)."""

    def __init__(self, config: MatingModelConfig, num_envs: int):
        self.batch = MatingSwarm(config, num_envs)
        self.teams = []
        if config.n_learners:
            self.teams.append(_TeamRows("males", [f"male_{i}" for i in range(config.n_learners)],
                                        config.obs_size, config.dims))
        if config.n_female_learners:
            self.teams.append(_TeamRows("females", [f"female_{j}" for j in
                                                    range(config.n_female_learners)],
                                        config.female_obs_size, config.dims))
        if not self.teams:
            raise ValueError("config has n_learners=0 and n_female_learners=0: no agent learns")
        self._kinds = [t.name for t in self.teams]
        self._steps = np.zeros(num_envs, np.int64)
        self._max_steps = config.max_steps

    def reset(self, seed: Any, envs: np.ndarray | None) -> None:
        self.batch.reset(seed, swarms=envs)
        self._steps[slice(None) if envs is None else np.asarray(envs, bool)] = 0

    def _by_kind(self, actions: list[np.ndarray], kind: str) -> np.ndarray | None:
        return actions[self._kinds.index(kind)] if kind in self._kinds else None

    def step(self, actions: list[np.ndarray], active: np.ndarray):
        events = self.batch.step(self._by_kind(actions, "males"),
                                 self._by_kind(actions, "females"))
        self._steps += 1
        rewards = []
        for team in self.teams:
            won = events["success" if team.name == "males" else "female_success"]
            rewards.append(won[:, :team.n].astype(float))
        return rewards, self.batch.all_coupled.copy(), self._steps >= self._max_steps

    def observations(self) -> list[np.ndarray]:
        return [self.batch.observations() if t.name == "males"
                else self.batch.female_observations() for t in self.teams]

    def alive(self) -> list[np.ndarray]:
        return [~self.batch.male_coupled[:, :t.n] if t.name == "males"
                else self.batch.coupled_male[:, :t.n] < 0 for t in self.teams]


def _make_teams(config: Any, num_envs: int) -> Any:
    if isinstance(config, GuardiansConfig):
        return _GuardiansTeams(config, num_envs)
    if isinstance(config, PursuitConfig):
        return _PursuitTeams(config, num_envs)
    if isinstance(config, MatingModelConfig):
        return _MatingTeams(config, num_envs)
    raise ValueError(f"config={config!r} must be a GuardiansConfig, a PursuitConfig or a "
                     "MatingModelConfig")


# ------------------------------------------------------------------------ batched path
class _SubEnvSpec(MultiAgentEnv):
    """What RLlib's env runner reads from ``vector_env.envs[i]``: the agent ids and spaces of
    one environment. Not steppable: the environments step together in the vector env."""

    def __init__(self, teams: list[_TeamRows]):
        super().__init__()
        self.possible_agents = [a for t in teams for a in t.ids]
        self.agents = list(self.possible_agents)
        self.observation_spaces = {a: t.obs_space for t in teams for a in t.ids}
        self.action_spaces = {a: t.act_space for t in teams for a in t.ids}
        self.observation_space = spaces.Dict(self.observation_spaces)
        self.action_space = spaces.Dict(self.action_spaces)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Refused: reset the vector environment."""
        raise RuntimeError("a sub-environment of BatchedTaskVectorEnv is a view: reset the "
                           "vector environment")

    def step(self, action_dict: dict[str, Any]):
        """Refused: step the vector environment."""
        raise RuntimeError("a sub-environment of BatchedTaskVectorEnv is a view: step the "
                           "vector environment")


class BatchedTaskVectorEnv(VectorMultiAgentEnv):
    """B environments of a task in one batched core, as RLlib's ``VectorMultiAgentEnv``.

    ``task``: a :class:`Task` or its name/id; ``num_envs``: B. ``action_repeat`` defaults to the
    task's. See the module docstring for the contract.
    """

    metadata = {"autoreset_mode": "next_step"}

    def __init__(self, task: Task | str, num_envs: int, action_repeat: int | None = None):
        super().__init__()
        self.task = resolve_task(task)
        self.num_envs = require_int("num_envs", num_envs, 1)
        self.action_repeat = require_int(
            "action_repeat", self.task.action_repeat if action_repeat is None else action_repeat,
            1)
        self.core = _make_teams(self.task.config, self.num_envs)
        self.teams: list[_TeamRows] = self.core.teams
        view = _SubEnvSpec(self.teams)
        # One shared view: every environment has the same agents and spaces.
        self.envs = [view] * self.num_envs
        self.possible_agents = view.possible_agents
        self.single_observation_spaces = dict(view.observation_spaces)
        self.single_action_spaces = dict(view.action_spaces)
        self.single_observation_space = spaces.Dict(self.single_observation_spaces)
        self.single_action_space = spaces.Dict(self.single_action_spaces)
        self._zero_actions = [np.zeros(t.act_size) for t in self.teams]
        self._alive = [np.ones((self.num_envs, t.n), bool) for t in self.teams]
        self._autoreset = np.zeros(self.num_envs, bool)
        self._was_reset = False

    def get_observation_space(self, agent_id: str) -> spaces.Space:
        """The observation space of ``agent_id`` (the same in every environment)."""
        return self.single_observation_spaces[agent_id]

    def get_action_space(self, agent_id: str) -> spaces.Space:
        """The action space of ``agent_id`` (the same in every environment)."""
        return self.single_action_spaces[agent_id]

    # ---------------------------------------------------------------------------- reset
    def reset(self, *, seed: Any = None, options: dict | None = None):
        """Reset every environment (environment b seeded ``seed + b``); returns the list of
        per-environment observation dicts and the list of (empty) info dicts."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        if options:
            raise ValueError(f"options={options!r}: reset options are not supported by the "
                             "batched cores (set them in the task's config)")
        self.core.reset(check_seed(seed, self.num_envs), None)
        self._alive = [a.copy() for a in self.core.alive()]
        self._autoreset[:] = False
        self._was_reset = True
        everyone = np.ones(self.num_envs, bool)
        return self._dicts(self.core.observations(), self._alive, everyone), self._infos()

    def _infos(self) -> list[dict]:
        return [{} for _ in range(self.num_envs)]

    # ----------------------------------------------------------------------------- step
    def step(self, actions: list[dict[str, Any]]):
        """One decision for all B environments: ``action_repeat`` core steps, then the next-step
        autoreset of the environments that ended in the previous call."""
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        if len(actions) != self.num_envs:
            raise ValueError(f"actions is a list of {len(actions)} dicts, but there are "
                             f"{self.num_envs} environments (one dict per environment)")
        arrays = [self._team_actions(actions, t, zero)
                  for t, zero in zip(self.teams, self._zero_actions, strict=True)]
        restart = self._autoreset.copy()
        reward, terminated, truncated, left, obs = self._repeat(arrays, restart)
        # Agents in the game after the step; an environment ends for RLlib when it ended or
        # none of its agents remains (the plain path's "__all__": every agent terminated).
        remaining = [b & ~lft for b, lft in zip(self._alive, left, strict=True)]
        anyone = np.zeros(self.num_envs, bool)
        for rem in remaining:
            anyone |= rem.any(axis=1)
        all_terminated = (terminated | ~anyone) & ~restart
        all_truncated = truncated & ~all_terminated & ~restart
        acted = [b & ~restart[:, None] for b in self._alive]
        obs_dicts = self._dicts(obs, acted, ~restart)
        reward_dicts = self._dicts(reward, acted, ~restart, scalars=True)
        term_flags = [lft | terminated[:, None] for lft in left]
        trunc_flags = [truncated[:, None] & ~t for t in term_flags]
        term_dicts = self._dicts(term_flags, acted, ~restart, scalars=True)
        trunc_dicts = self._dicts(trunc_flags, acted, ~restart, scalars=True)
        for b, flag in enumerate(all_terminated.tolist()):
            term_dicts[b]["__all__"] = flag
        for b, flag in enumerate(all_truncated.tolist()):
            trunc_dicts[b]["__all__"] = flag
        if restart.any():  # the next-step autoreset: first observation, zero rewards
            self.core.reset(None, restart)
            first = self.core.observations()
            alive = self.core.alive()
            fresh = self._dicts(first, alive, restart)
            zeros = dict.fromkeys(self.possible_agents, 0.0)
            falses = {**dict.fromkeys(self.possible_agents, False), "__all__": False}
            for b in np.flatnonzero(restart).tolist():
                obs_dicts[b] = fresh[b]
                reward_dicts[b] = dict(zeros)
                term_dicts[b], trunc_dicts[b] = dict(falses), dict(falses)
        self._alive = [a.copy() for a in self.core.alive()]
        self._autoreset = all_terminated | all_truncated
        return obs_dicts, reward_dicts, term_dicts, trunc_dicts, self._infos()

    def _team_actions(self, actions: list[dict[str, Any]], team: _TeamRows,
                      zero: np.ndarray) -> np.ndarray:
        """(B, n, A) from the per-environment dicts; agents without an action get zeros (the
        departed, and every agent of an environment being reset)."""
        # Every environment's rows stacked and checked at once (stack_actions, as the faces
        # do): a bad action's error names its agent as (environment, agent id).
        ids = [(b, a) for b in range(self.num_envs) for a in team.ids]
        rows = {key: actions[key[0]].get(key[1], zero) for key in ids}
        arr = stack_actions(rows, ids, (team.act_size,))
        return arr.reshape(self.num_envs, team.n, team.act_size)

    def _repeat(self, actions: list[np.ndarray], restart: np.ndarray):
        """``action_repeat`` core steps with the same actions; each agent's reward is summed
        while it is in the game, and an environment that ends (an agent that leaves) at an
        inner step keeps that step's observation. Returns per team the summed rewards (B, n),
        the agents that left (B, n) and the observations (B, n, D), and terminated/truncated
        (B,) of the environments."""
        B = self.num_envs
        before = [a & ~restart[:, None] for a in self._alive]
        rewards = [np.zeros((B, t.n)) for t in self.teams]
        left = [np.zeros((B, t.n), bool) for t in self.teams]
        terminated, truncated = np.zeros(B, bool), np.zeros(B, bool)
        obs: list[np.ndarray] | None = None
        for _ in range(self.action_repeat):
            settled = terminated | truncated | restart
            step_rewards, term, trunc = self.core.step(actions, ~settled)
            now, alive = self.core.observations(), self.core.alive()
            if obs is None:
                obs = now
            for k in range(len(self.teams)):  # over the (one or two) teams, not the agents
                open_rows = ~settled[:, None] & ~left[k]  # agents that left earlier stay put
                live = before[k] & open_rows
                rewards[k] += np.where(live, step_rewards[k], 0.0)
                obs[k] = np.where(open_rows[..., None], now[k], obs[k])
                left[k] |= live & ~alive[k]
            terminated |= term & ~settled
            truncated |= trunc & ~term & ~settled
            if (terminated | truncated | restart).all():
                break
        return rewards, terminated, truncated, left, obs

    def _dicts(self, arrays: list[np.ndarray], present: list[np.ndarray], envs: np.ndarray,
               scalars: bool = False) -> list[dict[str, Any]]:
        """Per environment, ``{agent id: row}`` of the agents ``present`` (B, n) in the
        environments ``envs`` (B,); rows are array views, or Python scalars with ``scalars``."""
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for team, values, mask in zip(self.teams, arrays, present, strict=True):
            mask = mask & envs[:, None]
            if scalars:
                values = values.tolist()
            full = mask.all(axis=1).tolist()
            some = mask.any(axis=1).tolist()
            ids = team.ids
            for b in range(self.num_envs):  # RLlib's API: one dict per environment
                if full[b]:
                    out[b].update(zip(ids, values[b], strict=True))
                elif some[b]:
                    row = values[b]
                    out[b].update((ids[i], row[i]) for i in np.flatnonzero(mask[b]).tolist())
        return out

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the core lives in this process."""

    def __repr__(self) -> str:
        return (f"BatchedTaskVectorEnv({self.task.id}, num_envs={self.num_envs}, "
                f"action_repeat={self.action_repeat})")


class BatchedEnvRunner(MultiAgentEnvRunner):
    """RLlib's ``MultiAgentEnvRunner`` on a :class:`BatchedTaskVectorEnv` of
    ``num_envs_per_env_runner`` environments (the task: ``env_config["task"]``).

    Use with ``config.env_runners(env_runner_cls=BatchedEnvRunner)``; only ``make_env``
    differs from RLlib's runner (see the module docstring for why).
    """

    def make_env(self) -> None:
        """Build the batched vector env instead of RLlib's ``SyncVectorMultiAgentEnv``."""
        if self.env is not None:
            self.env.close()
        env_ctx = self.config.env_config
        if not isinstance(env_ctx, EnvContext):
            env_ctx = EnvContext(env_ctx, worker_index=self.worker_index,
                                 num_workers=self.config.num_env_runners,
                                 remote=self.config.remote_worker_envs)
        task = dict(env_ctx).get("task")
        if task is None:
            raise ValueError("env_config['task'] is missing: BatchedEnvRunner needs the task "
                             "name (env_config={'task': 'guardians-gamma0.9'})")
        self.env = BatchedTaskVectorEnv(task, self.config.num_envs_per_env_runner)
        self.num_envs = self.env.num_envs
        self._needs_initial_reset = True


__all__ = ["ActionRepeat", "BatchedEnvRunner", "BatchedTaskVectorEnv", "KIND_TEAMS",
           "TaskPettingZooEnv", "learning_teams", "make_plain_env", "parallel_env_for",
           "policy_mapping_fn", "resolve_task", "team_of"]
