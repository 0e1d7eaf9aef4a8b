"""The mosquito swarms of Chapters 2–3: the male swarm models of §2.3 (scripted, 3-D)."""

from mozzie_envs.mosquito.swarm_model import (
    MosquitoSwarm,
    SwarmModelConfig,
    random_walk,
    simulate_swarm,
)

__all__ = ["MosquitoSwarm", "SwarmModelConfig", "random_walk", "simulate_swarm"]
