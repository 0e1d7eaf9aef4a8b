"""The infos contract that third-party clients rely on: the same keys at every step of an
episode, from reset on, finite numbers and fixed-shape arrays only, and the final values equal
to the episode's metrics (which the cores keep with NaN for "not yet")."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from mozzie_envs import guardians_v1, guardians_vs_intruders_v1, pursuit_v0
from mozzie_envs.faces import NOT_YET
from mozzie_envs.pursuit.gym_env import PursuitEnv, PursuitVectorEnv

SHORT_GUARDIANS = {"warmup": 1.0, "arrival_spread": 0.5, "intruder_distance": 2.0, "max_time": 4.0}
FACES = [
    pytest.param(lambda: pursuit_v0.parallel_env(max_time=1.0), id="pursuit-agent-target"),
    pytest.param(lambda: pursuit_v0.parallel_env(target="sinusoid"), id="pursuit-sinusoid"),
    pytest.param(lambda: guardians_v1.parallel_env(**SHORT_GUARDIANS), id="guardians"),
    pytest.param(lambda: guardians_vs_intruders_v1.parallel_env(n_intruders=2, **SHORT_GUARDIANS),
                 id="game"),
]


def _signature(info: dict) -> dict:
    """Key -> (type, shape, dtype) of one info: what a client builds its spec from."""
    out = {}
    for key, value in info.items():
        assert not isinstance(value, dict), f"nested dict under {key!r}"
        arr = np.asarray(value)
        assert arr.dtype.kind in "biuf", f"{key!r} is not numeric: {value!r}"
        assert np.isfinite(arr).all(), f"{key!r} is not finite: {value!r}"
        out[key] = (type(value), arr.shape, arr.dtype)
    return out


@pytest.mark.parametrize("make", FACES)
def test_parallel_infos_keep_their_keys_and_stay_finite(make):
    env = copy.deepcopy(make())  # as vectorising wrappers copy it: the copy keeps its records
    _, infos = env.reset(seed=3)
    spec = {a: _signature(i) for a, i in infos.items()}
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        actions = {a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}
        *_, infos = env.step(actions)
        steps += 1
        for agent, info in infos.items():
            assert _signature(info) == spec[agent], agent
    assert steps > 1
    final = env.unwrapped.episode_metrics()
    for key, value in final.items():
        np.testing.assert_array_equal(next(iter(infos.values()))[key], value)


def test_pursuit_final_info_holds_the_capture_and_not_yet_before_it():
    head_on = {"positions": ((0.0, 0.0), (1.0, 0.0)), "velocities": ((0.0, 0.0), (-1.0, 0.0))}
    env = pursuit_v0.parallel_env(target="constant_velocity", initial_state=head_on,
                                  capture_radius=0.105)
    _, infos = env.reset(seed=0)
    assert infos["pursuer"]["T_cap"] == NOT_YET and infos["pursuer"]["captured"] is False
    while env.agents:
        *_, infos = env.step({"pursuer": np.zeros(2)})
    assert infos["pursuer"]["captured"] is True
    assert infos["pursuer"]["T_cap"] == pytest.approx(0.90)
    # The core keeps NaN for "not captured": the face alone turns it into NOT_YET.
    env.reset(seed=0)
    assert math.isnan(env.unwrapped._batch.metrics["T_cap"][0])


def test_guardian_records_are_per_intruder_arrays_with_not_yet_times():
    env = guardians_vs_intruders_v1.parallel_env(n_intruders=3, **SHORT_GUARDIANS)
    _, infos = env.reset(seed=0)
    info = infos["guardian_0"]
    for key in ("captured", "capture_time", "capturer", "encounter_time", "intrusion_time"):
        assert info[key].shape == (3,), key
    assert (info["capture_time"] == NOT_YET).all() and (info["capturer"] == -1).all()
    assert info["J_G"] == -info["J_I"] == 0.0
    with pytest.raises(ValueError):
        info["captured"][0] = True  # shared by every agent's info: read-only


def test_gymnasium_infos_single_and_vector_agree():
    single = PursuitEnv(max_time=0.5)
    vec = PursuitVectorEnv(2, max_time=0.5)
    _, info = single.reset(seed=4)
    _, vinfo = vec.reset(seed=4)
    spec = _signature(info)
    assert set(vinfo) == set(spec) | {"_" + k for k in spec}
    for _ in range(60):
        *_, terminated, truncated, info = single.step(np.ones(2))
        if terminated or truncated:
            _, info = single.reset()
        *_, vinfo = vec.step(np.ones((2, 2)))
        assert _signature(info) == spec
        for key in spec:
            assert vinfo[key].shape[0] == 2 and vinfo["_" + key].all()
            assert np.isfinite(vinfo[key]).all()
