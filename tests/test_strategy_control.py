"""The "strategy" control (5.9): the action is the swarming force and the alert bit; a guardian
with a recognised intruder runs the pursuit law (5.5) at every step, as the scripted strategies
do. Oracles: a scripted strategy plays the same episodes under either control, and a swarm that
commands nothing captures under "strategy" where Prop. 5.1's regime allows it."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from mozzie_baselines.guardians import RandomSwarming, VelocityAlignment
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig
from mozzie_eval.common.sweep import capture_probability


def _both(config: GuardiansConfig, policy, trials: int = 40, seed: int = 3):
    strategy = dataclasses.replace(config, control="strategy")
    return (capture_probability(config, policy, trials, seed=seed, chunk=20),
            capture_probability(strategy, policy, trials, seed=seed, chunk=20))


@pytest.mark.parametrize("policy, changes", [
    (VelocityAlignment(), {"alert": True}),
    (RandomSwarming(k_r=0.3), {}),
    (VelocityAlignment(), {"alert": True, "latency": 0.17, "dt": 0.01}),
])
def test_a_scripted_strategy_plays_the_same_episodes_under_either_control(policy, changes):
    """Its own pursuit and the environment's are the same operations on the same observation,
    so every trial's outcome (capture, times, speeds, steps) is the same, bit for bit."""
    config = GuardiansConfig.from_nondimensional(0.9, 0.5, 10, **changes)
    full, strategy = _both(config, policy)
    assert full.p_cap.successes > 0
    for name, values in full.outcomes.items():
        np.testing.assert_array_equal(values, strategy.outcomes[name], err_msg=name)


class Hover:
    """Commands no acceleration (and no alert): all that moves a guardian is the control."""

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(obs.shape[:-1] + (2,))


def test_a_swarm_that_commands_nothing_pursues_under_the_strategy_control():
    """At Γ = 2 a guardian at rest that pursues captures (Cor. 5.1's regime; the static ring
    captures every intruder from Γ ≈ 1.25): under "full" control the hovering swarm never
    pursues and captures nothing, under "strategy" its recognising guardians do."""
    config = GuardiansConfig.from_nondimensional(2.0, 0.5, 10)
    full, strategy = _both(config, Hover())
    assert full.p_cap.successes == 0
    assert strategy.p_cap.estimate >= 0.9


def test_the_callers_actions_are_left_as_they_were():
    config = GuardiansConfig(control="strategy", full_observation=True, warmup=0.5,
                             intruder_distance=1.0, arrival_spread=0.0)
    batch = GuardiansBatch(config, 2)
    batch.reset(seed=0)
    actions = np.full((2, config.n_guardians, 2), 0.5)
    pursued = False
    for _ in range(60):
        batch.step(actions)
        pursued |= bool(batch.lock.any())
    assert pursued and np.all(actions == 0.5)


@pytest.mark.parametrize("bad, name", [({"control": "auto"}, "control"),
                                       ({"pursuit_c": -1.0}, "pursuit_c"),
                                       ({"pursuit_b": 0.0}, "pursuit_b")])
def test_bad_control_settings_are_refused_naming_the_parameter(bad, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        GuardiansConfig(**bad)
