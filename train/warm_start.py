"""Warm start of an on-policy SB3 model from a scripted teacher: behaviour cloning with DAgger.

The hyperparameter ``warm_start`` (a mapping; see ``train/hyperparams/ppo.yml``) makes
:func:`mozzie_train.sb3.train` run :func:`behaviour_clone` on the fresh model before PPO starts:

1. **Behaviour cloning with DAgger** (Ross et al. 2011). Round 0 plays the teacher in the
   training environments; each later round plays the student (its deterministic action) and asks
   the teacher what it would have done in the states the student reached. Every round's
   (observation, teacher action) pairs are kept, and the policy's mean action is fitted to the
   teacher's by least squares over all of them. The learner decides every ``task.action_repeat``
   physics steps, but a scripted teacher acts at every one: it is stepped at its own rate
   (:class:`TeacherTrack`, through :class:`~mozzie_envs.sb3.SharedVecEnv`'s physics hook) on the
   states the episode visits, its memory reset per row when that row's episode begins, and its
   label at a decision is the action it takes at that physics step. In round 0 its actions are
   applied at every physics step, so the pairs are the teacher's own rollout.
2. The policy's exploration noise is set to ``log_std`` (PPO fine-tuning starts from the
   teacher with a chosen spread, not the untrained ``log_std_init``).
3. **Critic warm-up** (:class:`FrozenActor`): for the first ``critic_timesteps`` of PPO only the
   value network learns, so that the first policy updates use advantages of a critic that has
   seen the cloned policy's returns rather than of a random one (which would undo the clone).
4. **Kickstarting** (:class:`Kickstart`, after Schmitt et al. 2018), alternated with PPO: before
   each PPO update the policy takes ``kickstart_epochs`` passes of the cloning loss over the
   rollout's decisions, labelled by the teacher (stepped at every physics step as in cloning,
   its actions not applied), at a learning rate that fades linearly from the cloning's to 0 at
   ``kickstart_timesteps``. PPO alone drifts away from a good clone within a few updates; the
   pull towards the teacher lets it improve on it slowly.

The teacher ``planner`` is the side's model-based reference
(:func:`mozzie_eval.ceiling.planner_teacher`: the guardians' Planner on the task's tuned
formation, replanning at every step; the pursuer's Replanner). Otherwise the teacher is a
scripted spec of the learning team (e.g. ``VelocityAlignment`` or a tuned spec from
``mozzie_envs/tuned_baselines.json``); a game's phases (``mozzie-game``) share their
hyperparameters, so there it may map each team to its teacher
(``{guardians: Circling, intruders: BreakAway}``). Only PPO (a Gaussian policy with a
``log_std``) is supported.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from mozzie_envs.core.validation import require_bounded, require_positive
from mozzie_envs.sb3 import SharedVecEnv

#: Keys of the ``warm_start`` hyperparameter and their defaults.
WARM_START_DEFAULTS: dict[str, Any] = {
    "teacher": None,            # scripted spec of the learning team, or {team: spec} (required)
    "samples": 200_000,         # (observation, action) pairs collected per round
    "dagger_rounds": 2,         # rounds after the teacher's own (0: plain behaviour cloning)
    "epochs": 4,                # passes over the aggregated data after each round
    "batch_size": 4096,
    "learning_rate": 1.0e-3,
    "log_std": -1.5,            # exploration noise of the cloned policy (None: leave it)
    "critic_timesteps": 0,      # PPO timesteps during which only the critic learns
    "kickstart_timesteps": 0,   # PPO timesteps over which the cloning loss fades out (0: off)
    "kickstart_epochs": 1,      # cloning passes over each rollout, at full weight
}


def check_warm_start(value: Any, algo: str) -> dict[str, Any] | None:
    """The ``warm_start`` hyperparameter with its defaults filled in (None stays None);
    ValueError names a key that is unknown, missing or out of range."""
    out = ppo_settings(value, WARM_START_DEFAULTS, "warm_start", algo,
                       "behaviour cloning is implemented for")
    if out is None:
        return None
    check_team_specs(out["teacher"], "warm_start.teacher",
                     "a scripted policy spec or a mapping of team names to specs (a game's two "
                     "teams)")
    require_integers(out, "warm_start", (("samples", 1), ("dagger_rounds", 0), ("epochs", 1),
                                         ("batch_size", 1), ("critic_timesteps", 0),
                                         ("kickstart_timesteps", 0), ("kickstart_epochs", 1)))
    out["learning_rate"] = require_positive("warm_start.learning_rate", out["learning_rate"])
    if out["log_std"] is not None:
        out["log_std"] = require_bounded("warm_start.log_std", out["log_std"])
    return out


def ppo_settings(value: Any, defaults: dict[str, Any], name: str, algo: str, purpose: str
                 ) -> dict[str, Any] | None:
    """A mapping hyperparameter of PPO's learning aids (``warm_start``, ``residual``) with its
    ``defaults`` filled in (None stays None); ValueError when it is not a mapping, the algorithm
    is not PPO ("``name``: ``purpose`` PPO") or a key is unknown."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ValueError(f"{name}={value!r} must be a mapping with keys {sorted(defaults)}")
    if algo != "ppo":
        raise ValueError(f"{name}: {purpose} PPO, not {algo!r}")
    unknown = sorted(set(value) - set(defaults))
    if unknown:
        raise ValueError(f"{name} keys {unknown} are not among {sorted(defaults)}")
    return {**defaults, **value}


def check_team_specs(value: Any, name: str, rule: str) -> None:
    """ValueError (``name``=value must be ``rule``) unless ``value`` is a non-blank policy spec
    or a non-empty mapping of team names to such (a game's phases share their settings)."""
    specs = value if isinstance(value, dict) else {None: value}
    if not specs or not all(isinstance(s, str) and s.strip() for s in specs.values()):
        raise ValueError(f"{name}={value!r} must be {rule}")


def require_integers(out: dict[str, Any], name: str,
                     minimums: tuple[tuple[str, int], ...]) -> None:
    """Each ``out[key]`` an integer >= its minimum (stored as int); ValueError names
    ``name.key`` otherwise (a bool is not an integer here)."""
    for key, minimum in minimums:
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer() \
                or v < minimum:
            raise ValueError(f"{name}.{key}={v!r} must be an integer >= {minimum}")
        out[key] = int(v)


def teacher_spec(settings: dict[str, Any], team: str) -> str:
    """The teacher of ``team``: ``settings["teacher"]``, or its entry for ``team`` when it maps
    teams to specs (ValueError when it has none)."""
    return team_spec(settings["teacher"], team, "warm_start.teacher", "teacher")


def team_spec(value: str | dict[str, str], team: str, name: str, role: str) -> str:
    """``value`` (a policy spec), or its entry for ``team`` when it maps teams to specs (a
    game's phases share their hyperparameters); ValueError names ``name`` and says it has no
    ``role`` (teacher, base) for ``team`` when it has none."""
    if not isinstance(value, dict):
        return value
    if team not in value:
        raise ValueError(f"{name}={value!r} names no {role} for team {team!r}")
    return value[team]


def _teacher_actions(actions: np.ndarray, space: Any) -> np.ndarray:
    """The teacher's ``actions`` clipped to the action ``space`` as the environment clips them,
    as the float32 cloning targets. Unclipped, a planner's command in
    a state far from its plan (a distant target to meet at once) is a label of 10³ that
    dominates the least squares and throws the student further off, round after round."""
    return np.clip(np.asarray(actions, dtype=np.float32), space.low, space.high)


def act_on_rows(policy: Any, obs: np.ndarray, started: np.ndarray) -> np.ndarray:
    """A scripted batch policy's actions (B·N, A) for a physics hook's observations (B, N, D),
    after ``policy.reset_rows`` has restarted the memory of the rows whose episode began
    (``started``, (B,)); a policy without ``reset_rows`` must be memoryless."""
    envs, n, dim = obs.shape
    reset_rows = getattr(policy, "reset_rows", None)
    if reset_rows is not None and started.any():
        reset_rows(np.repeat(started, n))  # row b·N + i is agent i of environment b
    return np.asarray(policy(obs.reshape(envs * n, dim)))


class TeacherTrack:
    """A scripted teacher stepped at every physics step of a :class:`SharedVecEnv` (its
    ``physics_hook``), however many of them a decision holds.

    Before each physics step the teacher is called on the rows' observations (B·N, D), after
    ``teacher.reset_rows`` has restarted the memory of the rows whose episode began (a teacher
    without ``reset_rows`` must be memoryless: the pursuit laws, the intruder and male
    policies, models). Its action at a decision's first physics step is that decision's label,
    kept in :attr:`labels`; with ``drive`` its actions are also the ones applied (the teacher's
    own rollout), else the behaviour's held actions are. Attach it before the environment's
    reset (``with TeacherTrack(...):``), so that its memory starts with the episodes.
    """

    def __init__(self, teacher: Any, venv: Any):
        env = getattr(venv, "unwrapped", venv)
        if not isinstance(env, SharedVecEnv):
            raise ValueError(f"venv={venv!r}: a teacher is stepped through a SharedVecEnv's "
                             "physics hook, and this environment is not one")
        self.teacher, self.env = teacher, env
        self.drive = False
        self.labels: list[np.ndarray] = []

    def attach(self) -> TeacherTrack:
        """Become the environment's physics hook (ValueError if another one holds it)."""
        if self.env.physics_hook not in (None, self):
            raise ValueError(f"physics_hook={self.env.physics_hook!r}: the environment is "
                             "already hooked, and one hook steps one teacher")
        self.env.physics_hook = self
        return self

    def detach(self) -> None:
        """Stop stepping the teacher (the environment's hook is cleared if it is this one)."""
        if self.env.physics_hook is self:
            self.env.physics_hook = None

    def __enter__(self) -> TeacherTrack:
        return self.attach()

    def __exit__(self, *exc: Any) -> None:
        self.detach()

    def __call__(self, obs: np.ndarray, started: np.ndarray, inner: int) -> np.ndarray | None:
        """The hook: step the teacher on ``obs`` (B, N, D); see the class docstring."""
        envs, n, _ = obs.shape
        action = _teacher_actions(act_on_rows(self.teacher, obs, started),
                                  self.env.action_space)
        if inner == 0:
            self.labels.append(action)
        return action.reshape(envs, n, -1) if self.drive else None

    def take(self, steps: int) -> np.ndarray:
        """The labels of the last ``steps`` decisions (steps, rows, A), in time order; clears
        them. RuntimeError if the environment took another number of decisions meanwhile."""
        if len(self.labels) != steps:
            raise RuntimeError(f"the teacher labelled {len(self.labels)} decisions where "
                               f"{steps} were taken: was the environment stepped without its "
                               "hook, or by someone else?")
        labels, self.labels = np.stack(self.labels), []
        return labels


def collect(venv: Any, track: TeacherTrack, student: Any | None, obs: np.ndarray, samples: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Play ``student`` (or, where None, the teacher of ``track`` at every physics step) for
    ``samples`` rows from ``obs``; returns the observations at the decisions, the teacher's
    labels there, and the observation to continue from. ``track`` must be attached."""
    rows = obs.shape[0]
    steps = max(1, math.ceil(samples / rows))
    track.drive, track.labels = student is None, []
    held = np.zeros((rows,) + venv.action_space.shape, np.float32)  # unused: the teacher drives
    seen = []
    for _ in range(steps):
        seen.append(obs.copy())
        obs, _, _, _ = venv.step(held if student is None else student(obs))
    labels = track.take(steps)
    return (np.concatenate(seen)[:samples], labels.reshape(-1, labels.shape[-1])[:samples],
            obs)


def _fit(policy: Any, obs: np.ndarray, actions: np.ndarray, epochs: int, batch_size: int,
         optimizer: torch.optim.Optimizer, rng: np.random.Generator) -> float:
    """Least squares of the policy's mean action on the teacher's; returns the last epoch's
    mean loss."""
    obs_t = torch.as_tensor(obs, device=policy.device)
    act_t = torch.as_tensor(actions, device=policy.device)
    loss_sum = 0.0
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(obs)), device=policy.device)
        loss_sum, batches = 0.0, 0
        for start in range(0, len(obs), batch_size):
            idx = order[start:start + batch_size]
            mean = policy.get_distribution(obs_t[idx]).mode()
            loss = torch.mean((mean - act_t[idx]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            loss_sum, batches = loss_sum + loss.item(), batches + 1
        loss_sum /= max(batches, 1)
    return loss_sum


def _student(policy: Any):
    """The policy's deterministic action (its mean, clipped to the action space)."""
    return lambda obs: policy.predict(obs, deterministic=True)[0]


def behaviour_clone(model: Any, teacher: Any, settings: dict[str, Any], seed: int
                    ) -> dict[str, Any]:
    """Fit ``model.policy`` to ``teacher`` (a bound scripted batch policy) in ``model``'s
    training environments by DAgger (module docstring); returns a report (settings, per-round
    loss and teacher agreement, seconds) for ``run.json``."""
    start = time.perf_counter()
    venv, policy = model.get_env(), model.policy
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    optimizer = cloning_optimizer(policy, settings)
    teacher.reset(seed)
    data_obs, data_act, rounds = [], [], []
    with TeacherTrack(teacher, venv) as track:
        obs = venv.reset()  # after attaching: the teacher's memory starts with the episodes
        for r in range(settings["dagger_rounds"] + 1):
            student = None if r == 0 else _student(policy)
            o, a, obs = collect(venv, track, student, obs, settings["samples"])
            if student is not None:  # how far the student is from the teacher where it goes
                gap = float(np.mean((student(o) - a) ** 2))
            data_obs.append(o)
            data_act.append(a)
            loss = _fit(policy, np.concatenate(data_obs), np.concatenate(data_act),
                        settings["epochs"], settings["batch_size"], optimizer, rng)
            rounds.append({"round": r, "pairs": int(sum(len(x) for x in data_obs)),
                           "fit_mse": loss, "student_mse": None if student is None else gap})
    if settings["log_std"] is not None and hasattr(policy, "log_std"):
        with torch.no_grad():
            policy.log_std.fill_(float(settings["log_std"]))
    return {**settings, "rounds": rounds, "seconds": time.perf_counter() - start}


def cloning_optimizer(policy: Any, settings: dict[str, Any]) -> torch.optim.Optimizer:
    """Adam over the policy's parameters at the cloning learning rate."""
    return torch.optim.Adam(policy.parameters(), lr=settings["learning_rate"])


class Kickstart(BaseCallback):
    """The cloning loss between PPO's updates, fading out (module docstring, step 4).

    The teacher (reset with ``seed`` when training starts) is stepped at every physics step of
    the training environment (:class:`TeacherTrack`, not applied) from the reset that starts
    training until the weight has faded to 0, so that its labels of each rollout's decisions
    come from its memory of the whole episode so far.
    """

    def __init__(self, teacher: Any, settings: dict[str, Any], seed: int):
        super().__init__()
        self.teacher, self.settings = teacher, settings
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self._optimizer: torch.optim.Optimizer | None = None
        self._track: TeacherTrack | None = None

    def weight(self, timesteps: int) -> float:
        """The fraction of the cloning learning rate used at ``timesteps``."""
        until = self.settings["kickstart_timesteps"]
        return max(0.0, 1.0 - timesteps / until) if until > 0 else 0.0

    def _on_training_start(self) -> None:
        # learn() has just reset the environment: the teacher's episodes begin with its own.
        if self.weight(self.model.num_timesteps) > 0.0:
            self.teacher.reset(self.seed)
            self._track = TeacherTrack(self.teacher, self.model.get_env()).attach()

    def _on_rollout_start(self) -> None:
        if self._track is not None:
            self._track.labels = []

    def _on_rollout_end(self) -> None:
        if self._track is None:
            return
        observations = self.model.rollout_buffer.observations
        labels = self._track.take(len(observations))  # the teacher's, at the same decisions
        weight = self.weight(self.model.num_timesteps)
        policy = self.model.policy
        if weight <= 0.0:  # faded out: the teacher need not be stepped any more
            self._on_training_end()
            return
        if not policy.log_std.requires_grad:  # critic warm-up: the teacher still keeps pace
            return
        if self._optimizer is None:
            self._optimizer = cloning_optimizer(policy, self.settings)
        for group in self._optimizer.param_groups:
            group["lr"] = weight * self.settings["learning_rate"]
        dim = observations.shape[-1]
        _fit(policy, observations.reshape(-1, dim), labels.reshape(-1, labels.shape[-1]),
             self.settings["kickstart_epochs"], self.settings["batch_size"], self._optimizer,
             self.rng)
        self.logger.record("train/kickstart_weight", weight)

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        if self._track is not None:
            self._track.detach()
            self._track = None


def actor_parameters(policy: Any) -> list[torch.nn.Parameter]:
    """The parameters that shape the action distribution: everything but the value head
    and the value-only layers (with a shared features extractor, the extractor is the actor's)."""
    value_only = {id(p) for module in (policy.value_net, policy.mlp_extractor.value_net)
                  for p in module.parameters()}
    if not getattr(policy, "share_features_extractor", True):
        value_only |= {id(p) for p in policy.vf_features_extractor.parameters()}
    return [p for p in policy.parameters() if id(p) not in value_only]


class FrozenActor(BaseCallback):
    """Keeps the actor's parameters fixed until ``num_timesteps`` reaches ``until`` (critic
    warm-up): their gradients are off, so PPO's updates change only the value function."""

    def __init__(self, until: int):
        super().__init__()
        self.until = int(until)
        self._frozen: list[torch.nn.Parameter] = []

    def _on_training_start(self) -> None:
        if self.model.num_timesteps < self.until:
            self._frozen = actor_parameters(self.model.policy)
            for p in self._frozen:
                p.requires_grad_(False)

    def _on_rollout_end(self) -> None:
        # A rollout ends just before an update: thaw when the next update is past the warm-up.
        if self._frozen and self.model.num_timesteps >= self.until:
            self._thaw()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._thaw()

    def _thaw(self) -> None:
        for p in self._frozen:
            p.requires_grad_(True)
        self._frozen = []
