"""Registration with Gymnasium and PettingZoo, run on ``import mozzie_envs``."""

from __future__ import annotations

import gymnasium
import pettingzoo

GYM_IDS = {
    "mozzie/Pursuit-v0": (
        "mozzie_envs.pursuit.gym_env:PursuitEnv",
        "mozzie_envs.pursuit.gym_env:PursuitVectorEnv",
    ),
}
PETTINGZOO_IDS = {
    "mozzie/pursuit-v0": ("mozzie_envs.pursuit_v0:env", "mozzie_envs.pursuit_v0:parallel_env"),
    "mozzie/guardians-v0": ("mozzie_envs.guardians_v0:env",
                            "mozzie_envs.guardians_v0:parallel_env"),
    "mozzie/guardians_vs_intruders-v0": ("mozzie_envs.guardians_vs_intruders_v0:env",
                                         "mozzie_envs.guardians_vs_intruders_v0:parallel_env"),
}


def register_all() -> None:
    """Register every id once (re-importing does not re-register)."""
    for env_id, (entry, vector_entry) in GYM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry, vector_entry_point=vector_entry)
    for env_id, (aec_entry, parallel_entry) in PETTINGZOO_IDS.items():
        if env_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", env_id, entry_point=aec_entry)
        if env_id not in pettingzoo.parallel_registry:
            pettingzoo.register("parallel", env_id, entry_point=parallel_entry)
