"""Run a batched pursuit policy to the end of its episodes, optionally recording every step.

All B environments start together, so they share one clock; an environment is *done* at the
first step where it terminates (close encounter in "intercept" mode) or is truncated (horizon).
Its metrics are read at that step, and its recorded trace ends there (later entries are NaN),
while the batch keeps stepping the others. The loop runs over time steps only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mozzie_envs.pursuit.batch import PURSUER, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig

#: Cumulative metrics recorded per step (energies of §4.2.4 and the cost J of Fig. 4.7).
TRACE_METRICS = ("E_mu", "E_sigma", "E_tot", "E_mu_applied", "E_sigma_applied",
                 "E_tot_applied", "J")

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class RolloutResult:
    """What :func:`rollout` returns.

    ``metrics``: name → (B,) array, each read at the environment's last step (``batch.metrics``
    names: T_cap, captured, J, mu_max, U_max, E_mu, E_sigma, E_tot and the ``_applied`` ones).
    ``steps``: (B,) number of steps each environment ran.
    ``returns``: (B,) the pursuer's undiscounted return over those steps.
    ``trace``: None unless recorded; else name → array with time first (see :func:`rollout`).
    """

    metrics: dict[str, np.ndarray]
    steps: np.ndarray
    returns: np.ndarray
    trace: dict[str, np.ndarray] | None = None


def rollout(config: PursuitConfig, policy: Policy, num_envs: int = 1, seed: int | None = 0,
            record: bool = False) -> RolloutResult:
    """Run ``policy`` on ``num_envs`` environments of ``config`` until all are done.

    ``policy(obs)`` maps the pursuer's observations (B, 5) to normalised actions (B, 2); if it has
    a ``reset(seed=...)`` method it is called first with ``seed``. Environment b is seeded
    ``seed + b``. With ``record``, ``trace`` holds, for T steps:

    - ``time`` (T+1,) and, at those instants, ``pos``/``vel`` (T+1, B, 2, 2) [env, agent, xy],
      ``state`` (true [r, ṙ, rθ̇]) and ``measured`` (T+1, B, 3), the cumulative metrics
      :data:`TRACE_METRICS` (T+1, B) starting at 0;
    - ``step_time`` (T,) and ``command``/``applied`` (T, B, 2): the pursuer's LOS acceleration
      [μ_P, σ_P] commanded at ``step_time[k]`` and applied over the following step;
    - ``valid`` (T+1, B): True up to each environment's last step; other entries are NaN.
    """
    batch = PursuitBatch(config, num_envs)
    obs = batch.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset(seed=seed)
    max_steps = config.max_steps
    final = {name: values.copy() for name, values in batch.metrics.items()}
    done = np.zeros(num_envs, bool)
    steps = np.zeros(num_envs, np.int64)
    returns = np.zeros(num_envs)
    recorder = _Recorder(batch, max_steps) if record else None

    for k in range(1, max_steps + 1):
        result = batch.step(policy(obs[:, PURSUER]))
        obs = result.obs
        returns += np.where(done, 0.0, result.reward[:, PURSUER])
        newly = (result.terminated | result.truncated) & ~done
        if recorder is not None:
            recorder.record(k, batch, live=~done)
        # Snapshot at the done step: robust even for metrics that keep booking afterwards.
        for name, values in batch.metrics.items():
            final[name] = np.where(newly, values, final[name])
        steps[newly] = k
        done |= newly
        if done.all():
            break
    trace = recorder.finish(int(steps.max()), steps) if recorder is not None else None
    return RolloutResult(metrics=final, steps=steps, returns=returns, trace=trace)


class _Recorder:
    """Preallocated per-step arrays for :func:`rollout` (one slice written per step)."""

    def __init__(self, batch: PursuitBatch, max_steps: int):
        B, n = batch.num_envs, max_steps + 1
        self.dt = batch.config.dt
        self.arrays = {
            "pos": np.full((n, B, 2, 2), np.nan), "vel": np.full((n, B, 2, 2), np.nan),
            "state": np.full((n, B, 3), np.nan), "measured": np.full((n, B, 3), np.nan),
            "command": np.full((n - 1, B, 2), np.nan), "applied": np.full((n - 1, B, 2), np.nan),
            **{name: np.full((n, B), np.nan) for name in TRACE_METRICS},
        }
        self.record(0, batch, live=np.ones(B, bool))

    def record(self, k: int, batch: PursuitBatch, live: np.ndarray) -> None:
        """Store the state after step k (k = 0: the reset state) for the ``live`` environments."""
        a = self.arrays
        a["pos"][k, live] = batch.pos[live]
        a["vel"][k, live] = batch.vel[live]
        a["state"][k, live] = batch.state[live]
        a["measured"][k, live] = batch.measured[live]
        for name in TRACE_METRICS:
            a[name][k, live] = batch.metrics[name][live]
        if k > 0:
            a["command"][k - 1, live] = batch.command[live]
            a["applied"][k - 1, live] = batch.applied[live]

    def finish(self, last: int, steps: np.ndarray) -> dict[str, np.ndarray]:
        """Trim to the longest episode and add the clocks and the validity mask."""
        trace = {name: (values[:last] if name in ("command", "applied") else values[:last + 1])
                 for name, values in self.arrays.items()}
        time = np.arange(last + 1) * self.dt
        trace["time"] = time
        trace["step_time"] = time[:-1]
        trace["valid"] = np.arange(last + 1)[:, None] <= steps[None, :]
        return trace
