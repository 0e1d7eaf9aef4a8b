"""The quick report's PPO recipe learns to intercept, on more than one seed (a learning test, not
a timing test): each seed's model captures on the test episodes far more often than the untrained
policy and random actions can by chance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mozzie_envs.tasks import get_task
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.report_quick import DEFAULT_TRAIN_TASK, quick_train

#: A small budget of the quick recipe: seeds 0 and 1 capture every validation target by here
#: (seeds 0–7 of the recipe's full 250,000 by 175,000; train/hyperparams/ppo.yml).
BUDGET = 100_000
SEEDS = 2
EPISODES = 50


class RandomActions:
    """Uniform random commands: what capturing by chance looks like."""

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=(*obs.shape[:-1], 2))


class NoCommand:
    """Zero commands: an untrained PPO actor's mean action (its last layer starts near 0)."""

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((*obs.shape[:-1], 2))


def binomial_tail(k: int, n: int, p: float) -> float:
    """P(X ≥ k) for X ~ Binomial(n, p)."""
    return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k, n + 1))


def captures(task, policy) -> int:
    """Episodes of the test protocol's first :data:`EPISODES` that end in a capture."""
    result = evaluate(task, policy, episodes=EPISODES)
    return round(result["metrics"]["p_cap"]["estimate"] * EPISODES)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """The quick recipe at :data:`BUDGET` timesteps on seeds 0 and 1, side by side."""
    out = tmp_path_factory.mktemp("quick")
    return quick_train(DEFAULT_TRAIN_TASK, BUDGET, out, seeds=SEEDS, workers=SEEDS)


def test_the_quick_recipe_learns_to_intercept_on_every_seed(trained):
    task = get_task(DEFAULT_TRAIN_TASK)
    by_chance = max(captures(task, RandomActions()), captures(task, NoCommand()))
    chance = max(by_chance, 1) / EPISODES  # at least one in EPISODES
    for run_dir in trained:
        k = captures(task, str(run_dir / "best_model.zip"))
        # Far beyond chance (below one in a million at the chance rate), and most episodes.
        assert binomial_tail(k, EPISODES, chance) < 1e-6, (run_dir.name, k, by_chance)
        assert k >= EPISODES // 2, (run_dir.name, k)
