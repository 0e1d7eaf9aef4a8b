"""What a guardian swarm does: how fast its guardians fly, and the relative speed at which it
meets the intruder, against the capture ball v0 of (5.6).

Prop. 5.1 rules out a static defence below Γ = 1, and §5.3.1 calls a guardian's close encounter
(within ρ_p) *aligned* when the intruder's velocity relative to it is within v0 =
v_T √(Γ(1 − α)/2) (5.6), the ball of Prop. 5.2. These statistics show how a (learned) swarm
compares with the scripted ones: a swarm at rest meets every intruder at v_T.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mozzie_envs.tasks import Task
from mozzie_eval.policies import task_policy
from mozzie_eval.sweep import play_chunk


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
