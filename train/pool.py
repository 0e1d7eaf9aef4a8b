"""A pool of batch policies that plays one team, environment by environment.

:class:`PolicyPool` is the opponent of alternating best-response training
(:mod:`mozzie_train.game`):
the learner meets a mixture of the other team's scripted baselines and its earlier frozen models
in one :class:`~mozzie_envs.sb3.SharedVecEnv`, without one VecEnv per opponent.

Assignment: with M members, environment b of the batch is played by member ``b % M`` for its
whole life (every episode, across autoresets), so the assignment is deterministic, and balanced
whenever M divides the number of environments B (otherwise the first ``B % M`` members play one
environment more; members with index ≥ B play none). Choose B a multiple of M for an even
mixture.

Each step, every member that plays at least one environment is called on the WHOLE batch
(B, n, D) and its rows ``m::M`` are kept. Computing the rows nobody uses costs M times the
work of one policy, but it keeps stateful members (a ``Static`` guardian's home position, a
random-swarming RNG stream) consistent: each member sees the batch shape it was reset for, every
step, as if it played alone. There is no Python loop over environments, only over members.

Usage::

    from mozzie_eval.benchmark.policies import make_policy
    from mozzie_envs.sb3 import SharedVecEnv
    from mozzie_train.pool import PolicyPool

    pool = PolicyPool([make_policy("Straight", "intruders"),
                       make_policy("runs/…/round0_intruders/model.zip", "intruders")],
                      ["Straight", "ppo_round0"])
    venv = SharedVecEnv(config, num_envs=8, team="guardians", opponent=pool)

The pool has the baselines' interface: ``bind(config)`` binds every member that can be bound
and ``reset(seed=...)`` resets every member that can be reset, with distinct seeds derived from
``seed`` (:meth:`PolicyPool.member_seeds`).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np


class PolicyPool:
    """M batch policies of one team; environment b is played by member ``b % M``.

    ``members``: callables batch obs (B, n, D) → batch actions (B, n, A), or SB3 models
    (anything with ``predict``; wrapped in :class:`~mozzie_envs.sb3.FrozenPolicy`).
    ``labels``: one distinct name per member (for reports).
    """

    def __init__(self, members: Sequence[Any], labels: Sequence[str]):
        members, labels = list(members), [str(label) for label in labels]
        if not members:
            raise ValueError("members=[]: a PolicyPool needs at least one policy")
        if len(labels) != len(members):
            raise ValueError(f"labels has {len(labels)} entries for {len(members)} members: "
                             "give one label per member")
        if len(set(labels)) != len(labels):
            raise ValueError(f"labels={labels!r} must be distinct")
        self.members = [_as_policy(member, label) for member, label in zip(members, labels,
                                                                            strict=True)]
        self.labels = labels
        self._warned_unbalanced = False

    def __len__(self) -> int:
        return len(self.members)

    def assignment(self, num_envs: int) -> np.ndarray:
        """The member index of each environment, ``arange(num_envs) % M``."""
        return np.arange(int(num_envs)) % len(self.members)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Batch actions: rows ``m::M`` (environments b with b % M == m) from member m."""
        obs = np.asarray(obs)
        if obs.ndim < 2:
            raise ValueError(f"obs has shape {obs.shape}: need a batch (B, ..., D)")
        num_envs, count = obs.shape[0], len(self.members)
        if num_envs % count and not self._warned_unbalanced:
            self._warned_unbalanced = True
            warnings.warn(f"PolicyPool: {num_envs} environments for {count} members is not "
                          "balanced (environment b is played by member b % M); use a multiple "
                          f"of {count} environments for an even mixture", stacklevel=2)
        out: np.ndarray | None = None
        # Members m >= B play no environment: skipping them changes no action.
        for m, member in enumerate(self.members[:num_envs]):
            actions = np.asarray(member(obs), dtype=np.float64)
            if out is None:
                out = np.empty_like(actions)
            elif actions.shape != out.shape:
                raise ValueError(f"PolicyPool member {self.labels[m]!r} returned actions shaped "
                                 f"{actions.shape}, but member {self.labels[0]!r} returned "
                                 f"{out.shape}")
            out[m::count] = actions[m::count]
        return out

    def bind(self, config: Any) -> PolicyPool:
        """Bind every member that has ``bind(config)``; keep what it returns when callable."""
        for m, member in enumerate(self.members):
            bind = getattr(member, "bind", None)
            if callable(bind):
                bound = bind(config)
                if callable(bound):
                    self.members[m] = bound
        return self

    def member_seeds(self, seed: int | None) -> list[int | None]:
        """The reset seed of each member: word 0 of child m of ``SeedSequence(seed)``.

        Distinct members get unrelated streams even when they are the same class (two random
        swarms seeded alike would move alike). None gives None to every member (fresh entropy).
        """
        if seed is None:
            return [None] * len(self.members)
        children = np.random.SeedSequence(int(seed)).spawn(len(self.members))
        return [int(child.generate_state(1)[0]) for child in children]

    def reset(self, seed: int | None = None) -> PolicyPool:
        """Reset every member that has ``reset(seed=...)`` with its :meth:`member_seeds` seed."""
        for member, member_seed in zip(self.members, self.member_seeds(seed), strict=True):
            reset = getattr(member, "reset", None)
            if callable(reset):
                reset(seed=member_seed)
        return self

    def __repr__(self) -> str:
        return f"PolicyPool({self.labels!r})"


def _as_policy(member: Any, label: str) -> Any:
    # predict first, as SharedVecEnv does: an SB3 policy is also callable (a torch module).
    if callable(getattr(member, "predict", None)):
        from mozzie_envs.sb3 import FrozenPolicy

        return FrozenPolicy(member)
    if callable(member):
        return member
    raise ValueError(f"PolicyPool member {label!r}: {member!r} must be a callable batch-obs -> "
                     "batch-actions or have a predict(obs, deterministic) method")


__all__ = ["PolicyPool"]
