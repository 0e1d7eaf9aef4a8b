"""What a guardian swarm does: how fast its guardians fly, the relative speed at which it
meets the intruder, against the capture ball v0 of (5.6), and whether its guardians align with
each other the way mosquitoes do (Chapter 2's correlation analysis).

Prop. 5.1 rules out a static defence below Γ = 1, and §5.3.1 calls a guardian's close encounter
(within ρ_p) *aligned* when the intruder's velocity relative to it is within v0 =
v_T √(Γ(1 − α)/2) (5.6), the ball of Prop. 5.2. These statistics show how a (learned) swarm
compares with the scripted ones: a swarm at rest meets every intruder at v_T.

:func:`swarm_trajectories` and :func:`alignment_statistics` put a guardian swarm through the
toolkit of :mod:`mozzie_envs.swarm_analysis`: the pair correlation C_ij (2.3) of its guardians
in the swarming phase, the share of pairs above r* = 0.75 (interacting, §2.2.1) and the size of
the subgroups they form, beside the mosquito models of §2.3.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mozzie_envs.swarm_analysis import (
    R_STAR,
    Trajectories,
    correlation_matrix,
    interaction_graph,
    pair_values,
    subgroup_sizes,
    subgroups,
)
from mozzie_envs.tasks import Task
from mozzie_eval.benchmark.evaluate import mean
from mozzie_eval.benchmark.policies import task_policy
from mozzie_eval.common.sweep import play_chunk

#: Frame interval of the tracking data (§2.1, s): guardian states are sampled at it.
FRAME_INTERVAL = 0.04
#: Seconds of the swarming phase recorded: the end of the warm-up, before any intruder.
SWARMING_WINDOW = 5.0


def encounter_statistics(task: Task, spec: Any, episodes: int = 100,
                         seed: int | None = None) -> dict[str, Any]:
    """Play the first ``episodes`` episodes of the guardian task ``task``'s protocol (seeds
    ``seed + t``, default ``task.seed + t``, in one batch) under the guardian policy ``spec``;
    returns

    * ``speed``: every guardian's speed ‖v_P‖ at every step after the warm-up (m/s);
    * ``encounter_speed``: per intruder met, the relative speed ‖v_T − v_P‖ at its first close
      encounter, with the nearest guardian (the environment's record, m/s);
    * ``aligned``: per intruder, whether some guardian's own first close encounter with it was
      aligned (‖v_T/P‖ ≤ v0, §5.3.1; the environment's record); ``v0`` (5.6); ``episodes``.
    """
    cfg = task.config
    seed = task.seed if seed is None else int(seed)
    n = cfg.n_guardians
    speeds: list[np.ndarray] = []

    def sample(batch: Any, playing: np.ndarray) -> None:
        moving = playing & (batch.time >= cfg.warmup)
        speeds.append(np.linalg.norm(batch.vel[moving, :n], axis=-1).ravel())

    records, _, _ = play_chunk(cfg, task_policy(spec, "guardians", task), seed, episodes, 0,
                               episodes, observe=sample)
    met = records["encounter"] > 0
    return {"speed": np.concatenate(speeds), "encounter_speed": records["encounter_speed"][met],
            "aligned": records["aligned"] > 0, "v0": float(cfg.v0), "episodes": int(episodes)}


def summary(stats: dict[str, Any]) -> dict[str, float]:
    """Median guardian speed, median encounter speed, the fraction of encounters at a relative
    speed within v0, and the fraction of intruders met aligned by some guardian (P_align)."""
    def median(x: np.ndarray) -> float:
        return float(np.median(x)) if x.size else float("nan")

    enc = stats["encounter_speed"]
    return {"median_speed": median(stats["speed"]), "median_encounter_speed": median(enc),
            "encounters_within_v0": float(np.mean(enc <= stats["v0"])) if enc.size
            else float("nan"),
            "p_align": float(np.mean(stats["aligned"])), "intruders_met": int(enc.size)}


def swarm_trajectories(task: Task, spec: Any, episodes: int = 50, seed: int | None = None
                       ) -> list[Trajectories]:
    """The guardians' positions and velocities in the last :data:`SWARMING_WINDOW` seconds of the
    warm-up (the formed swarm, before any intruder appears), every 0.04 s (the tracking data's
    frame interval, so that §2.1's T_w and m_max mean the same times), for the first
    ``episodes`` episodes of the protocol; one :class:`Trajectories` (N_P, T, 2) per episode."""
    cfg = task.config
    seed = task.seed if seed is None else int(seed)
    n = cfg.n_guardians
    every = max(int(round(FRAME_INTERVAL / cfg.dt)), 1)
    start = cfg.warmup - SWARMING_WINDOW
    frames: list[tuple[np.ndarray, np.ndarray]] = []
    step = [0]

    def sample(batch: Any, playing: np.ndarray) -> None:
        step[0] += 1
        time = float(batch.time[0])
        if start <= time < cfg.warmup and step[0] % every == 0:
            frames.append((batch.pos[:, :n].copy(), batch.vel[:, :n].copy()))

    play_chunk(cfg, task_policy(spec, "guardians", task), seed, episodes, 0, episodes,
               observe=sample)
    pos = np.stack([f[0] for f in frames], axis=2)  # (B, N, T, 2)
    vel = np.stack([f[1] for f in frames], axis=2)
    return [Trajectories(pos[b], vel[b], cfg.dt * every) for b in range(episodes)]


def alignment_statistics(swarms: list[Trajectories]) -> dict[str, Any]:
    """Chapter 2's statistics of each swarm (one sample per swarm): the share of pair
    correlations C_ij(t) above r* (mean with a 95 % interval), the mean size of the subgroups of
    two or more that an agent belongs to, every C_ij(t) (for the density), and ``snapshot``:
    the first swarm's instantaneous interaction graph at its middle frame (``positions`` (N, 2),
    the first two axes; ``edges``, (leader, follower) pairs) for a figure."""
    shares, group_sizes, values = [], [], []
    snapshot: dict[str, Any] = {"positions": np.zeros((0, 2)), "edges": []}
    for k, swarm in enumerate(swarms):
        corr, lag = correlation_matrix(swarm)
        pair = pair_values(corr)
        values.append(pair)
        shares.append(float((pair > R_STAR).mean()) if pair.size else float("nan"))
        graph = interaction_graph(corr, lag)
        sizes = subgroup_sizes(subgroups(graph))
        grouped = sizes[sizes >= 2]
        group_sizes.append(float(grouped.mean()) if grouped.size else 1.0)
        if k == 0:
            middle = swarm.n_frames // 2
            leaders, followers = np.nonzero(graph[:, :, middle])
            snapshot = {"positions": swarm.positions[:, middle, :2],
                        "edges": list(zip(leaders.tolist(), followers.tolist(), strict=True))}
    return {"above_r_star": mean(np.array(shares)), "mean_subgroup_size":
            mean(np.array(group_sizes)), "values": np.concatenate(values) if values
            else np.array([]), "swarms": len(swarms), "snapshot": snapshot}
