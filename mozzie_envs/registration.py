"""Registration with Gymnasium and PettingZoo, run on ``import mozzie_envs``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NoReturn

import gymnasium
import pettingzoo
from pettingzoo.utils.deprecated_module import DeprecatedEnv

GYM_IDS = {
    "mozzie/Pursuit-v0": (
        "mozzie_envs.pursuit.gym_env:PursuitEnv",
        "mozzie_envs.pursuit.gym_env:PursuitVectorEnv",
    ),
}
PETTINGZOO_IDS = {
    "mozzie/pursuit-v0": ("mozzie_envs.pursuit_v0:env", "mozzie_envs.pursuit_v0:parallel_env"),
    "mozzie/guardians-v1": ("mozzie_envs.guardians_v1:env",
                            "mozzie_envs.guardians_v1:parallel_env"),
    "mozzie/guardians_vs_intruders-v1": ("mozzie_envs.guardians_vs_intruders_v1:env",
                                         "mozzie_envs.guardians_vs_intruders_v1:parallel_env"),
    "mozzie/mating_swarm-v0": ("mozzie_envs.mating_swarm_v0:env",
                               "mozzie_envs.mating_swarm_v0:parallel_env"),
}
#: Superseded PettingZoo ids: they stay registered, and making one raises DeprecatedEnv
#: (PettingZoo's stale-version error) naming the current id.
STALE_PETTINGZOO_IDS = {
    "mozzie/guardians-v0": ("mozzie_envs.guardians_v0:env",
                            "mozzie_envs.guardians_v0:parallel_env"),
    "mozzie/guardians_vs_intruders-v0": ("mozzie_envs.guardians_vs_intruders_v0:env",
                                         "mozzie_envs.guardians_vs_intruders_v0:parallel_env"),
}


def stale_entry_point(module: str, old: int, new: int) -> Callable[..., NoReturn]:
    """An env constructor of ``mozzie_envs.<module>_v<old>`` that raises DeprecatedEnv.

    PettingZoo's convention for a superseded version: the old name still imports, and making
    it says which version replaced it and where the changes are listed.
    """
    def make(*args: Any, **kwargs: Any) -> NoReturn:
        raise DeprecatedEnv(
            f"mozzie_envs.{module}_v{old} is stale: use mozzie_envs.{module}_v{new} (PettingZoo "
            f"id mozzie/{module}-v{new}); its 'Version History' lists what changed, and results "
            f"obtained with v{old} are not comparable")
    return make


def register_all() -> None:
    """Register every id once (re-importing does not re-register)."""
    for env_id, (entry, vector_entry) in GYM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry, vector_entry_point=vector_entry)
    for env_id, (aec_entry, parallel_entry) in {**PETTINGZOO_IDS, **STALE_PETTINGZOO_IDS}.items():
        if env_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", env_id, entry_point=aec_entry)
        if env_id not in pettingzoo.parallel_registry:
            pettingzoo.register("parallel", env_id, entry_point=parallel_entry)
