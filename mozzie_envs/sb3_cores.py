"""The batched cores as :class:`~mozzie_envs.sb3.SharedVecEnv` sees them: one adapter per task
family (guardians, pursuit, the mating swarm) that presents one team of its core as rows of
agents, with their observations, rewards, presence and end-of-episode summaries, and
:func:`_make_core`, which picks the adapter for a configuration and checks the team.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mozzie_envs.guardians import layout
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.guardians.parallel import episode_summary
from mozzie_envs.mosquito.mating import MatingModelConfig, MatingSwarm
from mozzie_envs.pursuit.batch import ACT_DIM, OBS_DIM, PURSUER, TARGET, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.pursuit.parallel import episode_metrics

GUARDIAN_TEAMS = ("guardians", "intruders")
PURSUIT_TEAMS = ("pursuer", "target")
MATING_TEAMS = ("males", "females")


class _GuardiansCore:
    """The guardians core seen from one team: its rows' observations, rewards, presence."""

    def __init__(self, config: GuardiansConfig, num_envs: int, team: str):
        # copy=False: the rows' observations are float32 copies of the core's buffer, made
        # before the next step overwrites it; what an opponent receives is copied (below).
        self.batch = b = GuardiansBatch(config, num_envs, copy=False)
        self.team = team
        learning_intruders = config.intruders == "agents"
        self.opponent_learnable = team == "intruders" or learning_intruders
        if team == "guardians":
            self.n_agents, self.obs_size, self.act_size = b.n_guardians, b.obs_size, b.act_size
            self.opponent_shape = (num_envs, b.n_intruders, layout.INTRUDER_ACT_SIZE)
        else:
            self.n_agents, self.obs_size = b.n_intruders, b.intruder_obs_size
            self.act_size = layout.INTRUDER_ACT_SIZE
            self.opponent_shape = (num_envs, b.n_guardians, b.act_size)
        # Guardian observations come with every step/reset; intruder ones are built on demand,
        # at most once per step (they cost a sensing pass).
        self._guardian_obs: np.ndarray | None = None
        self._intruder_obs: np.ndarray | None = None

    def reset(self, seed: Any, envs: np.ndarray | None = None) -> None:
        self._guardian_obs = self.batch.reset(seed=seed, envs=envs)
        self._intruder_obs = None

    def step(self, actions: np.ndarray, opponent: np.ndarray | None):
        if self.team == "guardians":
            r = self.batch.step(actions, opponent)
            reward = r.reward
        else:
            r = self.batch.step(opponent, actions)
            reward = r.intruder_rewards  # the team's, or each its own (intruder_credit)
        self._guardian_obs, self._intruder_obs = r.obs, None
        return reward, r.terminated, r.truncated

    def _guardians(self) -> np.ndarray:
        if self._guardian_obs is None:
            self._guardian_obs = self.batch.observations()
        return self._guardian_obs

    def _intruders(self) -> np.ndarray:
        if self._intruder_obs is None:
            self._intruder_obs = self.batch.intruder_observations()
        return self._intruder_obs

    def observations(self) -> np.ndarray:
        return self._guardians() if self.team == "guardians" else self._intruders()

    def opponent_observations(self) -> np.ndarray:
        # The guardians' are the core's buffer: the opponent gets a copy it may keep.
        return self._intruders() if self.team == "guardians" else self._guardians().copy()

    def alive(self) -> np.ndarray:
        return ~(self.batch.retired if self.team == "guardians" else self.batch.resolved)

    def summaries(self, envs: np.ndarray) -> dict[int, dict[str, Any]]:
        # One metrics() copy for all finished envs (episode_summary would copy once per env).
        snapshot = _MetricsSnapshot(self.batch.metrics(), self.batch.config)
        return {int(b): episode_summary(snapshot, int(b)) for b in envs}


class _MetricsSnapshot:
    """Stands in for a batch in :func:`episode_summary`: metrics read once, before a reset."""

    def __init__(self, metrics: dict[str, np.ndarray], config: GuardiansConfig):
        self._metrics, self.config = metrics, config

    def metrics(self) -> dict[str, np.ndarray]:
        return self._metrics


class _PursuitCore:
    """The pursuit core seen from the pursuer or the target (one row per environment)."""

    def __init__(self, config: PursuitConfig, num_envs: int, team: str):
        self.batch = PursuitBatch(config, num_envs)
        self.team = team
        self.index = PURSUER if team == "pursuer" else TARGET
        self.opponent_learnable = team == "target" or config.target == "agent"
        self.n_agents, self.obs_size, self.act_size = 1, OBS_DIM, ACT_DIM
        self.opponent_shape = (num_envs, ACT_DIM)
        self._obs = np.zeros((num_envs, 2, OBS_DIM))
        self._alive = np.ones((num_envs, 1), bool)

    def reset(self, seed: Any, envs: np.ndarray | None = None) -> None:
        self._obs = self.batch.reset(seed=seed, envs=envs)

    def step(self, actions: np.ndarray, opponent: np.ndarray | None):
        own = actions[:, 0]
        r = (self.batch.step(own, opponent) if self.team == "pursuer"
             else self.batch.step(opponent, own))
        self._obs = r.obs
        return r.reward[:, self.index], r.terminated, r.truncated

    def observations(self) -> np.ndarray:
        return self._obs[:, self.index:self.index + 1]

    def opponent_observations(self) -> np.ndarray:
        return self._obs[:, 1 - self.index]

    def alive(self) -> np.ndarray:
        return self._alive

    def summaries(self, envs: np.ndarray) -> dict[int, dict[str, Any]]:
        return {int(b): episode_metrics(self.batch, int(b)) for b in envs}


class _MatingCore:
    """The mating swarm's learning males (``n_learners`` rows per environment): each row's own
    reward (+1 when it couples), the episode ending when every female has coupled (terminated)
    or at ``max_time`` (truncated)."""

    def __init__(self, config: MatingModelConfig, num_envs: int, team: str):
        own, other = ((config.n_learners, config.n_female_learners) if team == "males"
                      else (config.n_female_learners, config.n_learners))
        if own < 1:
            raise ValueError(f"team={team!r} needs learners of its own in the config "
                             f"(n_learners={config.n_learners}, n_female_learners="
                             f"{config.n_female_learners})")
        if other:
            raise ValueError(f"team={team!r}: the other sex learns too in this config; "
                             "SharedVecEnv trains one side against scripted agents (use the "
                             "PettingZoo face for both)")
        self.batch = MatingSwarm(config, num_envs)
        self.team = team
        self.opponent_learnable = False
        self.n_agents, self.act_size = own, config.dims
        self.obs_size = config.obs_size if team == "males" else config.female_obs_size
        self.opponent_shape = None
        self._steps = np.zeros(num_envs, np.int64)
        self._max_steps = config.max_steps

    def reset(self, seed: Any, envs: np.ndarray | None = None) -> None:
        self.batch.reset(seed, swarms=envs)
        self._steps[slice(None) if envs is None else envs] = 0

    def step(self, actions: np.ndarray, opponent: np.ndarray | None):
        swarm = self.batch
        if self.team == "males":
            won = swarm.step(actions)["success"]
        else:  # +1 to a female on the step she couples
            won = swarm.step(None, actions)["female_success"]
        self._steps += 1
        reward = won[:, :self.n_agents].astype(float)
        return reward, swarm.all_coupled, self._steps >= self._max_steps

    def observations(self) -> np.ndarray:
        if self.team == "males":
            return self.batch.observations()
        return self.batch.female_observations()

    def opponent_observations(self) -> np.ndarray:
        raise ValueError("the mating swarm has no opponent team")

    def alive(self) -> np.ndarray:
        if self.team == "males":
            return ~self.batch.male_coupled[:, :self.n_agents]
        return self.batch.coupled_male[:, :self.n_agents] < 0

    def summaries(self, envs: np.ndarray) -> dict[int, dict[str, Any]]:
        records = self.batch.metrics()
        return {int(b): {k: float(v[b]) for k, v in records.items()} for b in envs}


def _make_core(config: Any, num_envs: int, team: str | None) -> _GuardiansCore | _PursuitCore:
    if isinstance(config, GuardiansConfig):
        team = "guardians" if team is None else team
        if team not in GUARDIAN_TEAMS:
            raise ValueError(f"team={team!r} must be one of {GUARDIAN_TEAMS} for a "
                             "GuardiansConfig")
        if team == "intruders" and config.intruders != "agents":
            raise ValueError(f"team='intruders' needs learning intruders (intruders='agents'), "
                             f"but the config has intruders={config.intruders!r}")
        return _GuardiansCore(config, num_envs, team)
    if isinstance(config, PursuitConfig):
        team = "pursuer" if team is None else team
        if team not in PURSUIT_TEAMS:
            raise ValueError(f"team={team!r} must be one of {PURSUIT_TEAMS} for a PursuitConfig")
        if team == "target" and config.target != "agent":
            raise ValueError(f"team='target' needs a learning target (target='agent'), but the "
                             f"config has target={config.target!r}")
        return _PursuitCore(config, num_envs, team)
    if isinstance(config, MatingModelConfig):
        team = "males" if team is None else team
        if team not in MATING_TEAMS:
            raise ValueError(f"team={team!r} must be one of {MATING_TEAMS} for a "
                             "MatingModelConfig")
        return _MatingCore(config, num_envs, team)
    raise ValueError(f"config={config!r} must be a GuardiansConfig, a PursuitConfig or a "
                     "MatingModelConfig")
