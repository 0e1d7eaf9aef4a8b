"""The mosquito swarms of Chapters 2–3: the male swarm models of §2.3 and the swarm with
females, alignment and pursuit of §3.4 (scripted, batched)."""

from mozzie_envs.mosquito.mating import (
    ALIGNMENT,
    PURSUIT,
    SWARMING,
    MatingModelConfig,
    MatingSwarm,
)
from mozzie_envs.mosquito.swarm_model import (
    MosquitoSwarm,
    SwarmModelConfig,
    random_walk,
    simulate_swarm,
)

__all__ = ["ALIGNMENT", "PURSUIT", "SWARMING", "MatingModelConfig", "MatingSwarm",
           "MosquitoSwarm", "SwarmModelConfig", "random_walk", "simulate_swarm"]
