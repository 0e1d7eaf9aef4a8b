"""The permutation-invariant slot encoder for guardian observations."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
import torch  # noqa: E402

from mozzie_envs.core import kernels  # noqa: E402
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig  # noqa: E402
from mozzie_envs.guardians.layout import PERCEIVED_INTRUDER, unpack  # noqa: E402
from mozzie_train.extractors import (  # noqa: E402
    IntruderSlotExtractor,
    SlotSetExtractor,
    features_extractor,
)

torch.set_num_threads(1)


def _observations(k: int = 12, rows: int = 50) -> np.ndarray:
    """Real guardian observations: K = 12 slots for at most 10 other agents, so some are empty."""
    config = GuardiansConfig(k_neighbors=k, alert=True, full_observation=True, warmup=1.0,
                             intruder_distance=2.0)
    batch = GuardiansBatch(config, rows // config.n_guardians)
    batch.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        obs = batch.step(rng.uniform(-1, 1, (batch.num_envs, config.n_guardians, 3))).obs
    return obs.reshape(-1, obs.shape[-1])


def _extractor(k: int = 12) -> SlotSetExtractor:
    torch.manual_seed(0)
    space = gym.spaces.Box(-np.inf, np.inf, (4 + 7 * k,), np.float32)
    return SlotSetExtractor(space, slot_dim=16, features_dim=8)


def test_features_do_not_depend_on_the_order_of_the_slots():
    obs = _observations()
    net = _extractor()
    slots = obs[:, 4:].reshape(len(obs), 12, 7)
    shuffled = slots[:, np.random.default_rng(1).permutation(12)]
    other = np.concatenate([obs[:, :4], shuffled.reshape(len(obs), -1)], axis=1)
    with torch.no_grad():
        a, b = net(torch.as_tensor(obs)), net(torch.as_tensor(other))
    assert a.shape == (len(obs), 8)
    torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


def test_empty_slots_do_not_count_and_filled_ones_do():
    obs = _observations()
    net = _extractor()
    slots = obs[:, 4:].reshape(len(obs), 12, 7).copy()
    empty = slots[..., 6] == 0
    assert empty.any() and (~empty).any()
    noisy = slots.copy()
    noisy[empty] = np.random.default_rng(2).normal(size=(empty.sum(), 7))
    noisy[empty, 6] = 0.0  # still empty
    moved = slots.copy()
    moved[~empty, 0] += 1.0  # a perceived agent elsewhere
    with torch.no_grad():
        base = net(torch.as_tensor(obs))
        junk = net(torch.as_tensor(np.concatenate([obs[:, :4], noisy.reshape(len(obs), -1)], 1)))
        shifted = net(torch.as_tensor(np.concatenate([obs[:, :4], moved.reshape(len(obs), -1)],
                                                     1)))
    torch.testing.assert_close(base, junk, rtol=1e-5, atol=1e-6)
    assert not torch.allclose(base, shifted)


@pytest.mark.parametrize("bad", [gym.spaces.Box(-1, 1, (5,)), gym.spaces.Box(-1, 1, (2, 11))])
def test_other_observations_are_refused(bad):
    with pytest.raises(ValueError, match="4 \\+ 7K"):
        SlotSetExtractor(bad)


def test_hyperparameters_name_the_extractor():
    assert features_extractor("SlotSet") is SlotSetExtractor
    with pytest.raises(ValueError, match="features_extractor_class='DeepSet'"):
        features_extractor("DeepSet")


def test_ppo_trains_with_the_slot_encoder(tmp_path):
    """A tiny guardians run through mozzie-train's path, the encoder selected by name; the
    saved model loads with it."""
    from stable_baselines3 import PPO

    from tests.test_train import quick, short

    hp = {"policy_kwargs": {"net_arch": [16], "features_extractor_class": "SlotSet",
                            "features_extractor_kwargs": {"slot_dim": 8, "features_dim": 8}}}
    result = quick(short("guardians-gamma0.9"), run_dir=tmp_path / "run", hyperparams=hp)
    recorded = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    assert recorded["hyperparams"]["policy_kwargs"]["features_extractor_class"] == "SlotSet"
    model = PPO.load(result.model_path)
    assert isinstance(model.policy.features_extractor, SlotSetExtractor)


def test_the_intruder_slot_is_the_one_the_planner_reads_passed_unchanged():
    """IntruderSlot hands over the nearest flagged intruder's slot exactly (kernels'
    nearest_flagged, as the Planner picks it), the own entries and the commands in flight."""
    obs = _observations()
    rng = np.random.default_rng(4)
    slots = obs[:, 4:].reshape(len(obs), 12, 7)  # a view: flag some filled slots as intruders
    slots[..., 5] = np.where(slots[..., 6] > 0, rng.choice([0.0, 0.0, 0.5, 1.0], (len(obs), 12)),
                             0.0)
    slots[::3, :, 5] = 0.0  # a third of the rows see no intruder
    flight = np.random.default_rng(3).uniform(-1, 1, (len(obs), 2 * 3)).astype(np.float32)
    obs = np.concatenate([obs, flight], axis=1)
    space = gym.spaces.Box(-np.inf, np.inf, obs.shape[1:], np.float32)
    net = IntruderSlotExtractor(space, slot_dim=8, in_flight=3)
    assert net.features_dim == 4 + 6 + 7 + 8 + 1
    with torch.no_grad():
        out = net(torch.as_tensor(obs)).numpy()
    view = unpack(obs, 3)
    seen, r_rel, v_rel = kernels.nearest_flagged(
        view.rel_pos, view.rel_vel, (view.intruder > 0.5 * PERCEIVED_INTRUDER) & (view.mask > 0.5))
    assert seen.any() and (~seen).any()
    np.testing.assert_array_equal(out[:, :4], obs[:, :4])
    np.testing.assert_array_equal(out[:, 4:10], flight)
    np.testing.assert_allclose(out[seen, 10:12], r_rel[seen], rtol=1e-6)
    np.testing.assert_allclose(out[seen, 12:14], v_rel[seen], rtol=1e-6)
    assert np.all(out[~seen, 10:17] == 0)
    with pytest.raises(ValueError, match="in_flight = 2"):
        IntruderSlotExtractor(space, in_flight=2)
    assert features_extractor("IntruderSlot") is IntruderSlotExtractor
