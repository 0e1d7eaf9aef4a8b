"""Seeded rollouts of the batched cores, step by step, against a recording: changes to how the
cores compute (buffers, kernels) must leave every episode bit-identical.

``tests/data/core_rollouts.json`` holds per-step digests of seeded rollouts recorded with
the code before the buffers (commit bc715d8, fresh arrays every step); ``python -m
tests.test_core_buffers`` re-records them (only ever from code known to be right).
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path

import numpy as np
import pytest

from mozzie_envs.core import kernels
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig

FIXTURE = Path(__file__).parent / "data" / "core_rollouts.json"
#: Short episodes, so that intruders appear, are locked, captured or gone within the rollout.
QUICK = dict(warmup=3.0, intruder_distance=3.0, arrival_spread=1.0)
ROLLOUT_CONFIGS = {
    "bench": dict(alert=True),
    "adaptive": dict(alert=True, alert_drop=0.1, n_intruders=2, intruders="adaptive"),
    "full_observation": dict(full_observation=True, n_intruders=2, alert=True, phi1=60.0),
    "cones": dict(alert=True, phi1=60.0, phi2=90.0, k_neighbors=4),
    "hold_latency": dict(capture="hold", hold_time=0.5, latency=0.04, alert=True, alert_delay=2),
    "shaped": dict(certificate_shaping=0.5, station_cost=0.1, k_neighbors=4, n_intruders=2),
    "agents": dict(intruders="agents", n_intruders=2, alert=True),
}
ROLLOUT_ENVS, ROLLOUT_STEPS, RANDOM_STEPS = 3, 360, 120


def _digest(*arrays: np.ndarray) -> str:
    """16 hex digits of the arrays' dtypes, shapes and values (−0.0 counted as 0.0: the
    reference NumPy kernels write −0.0 in some empty slots where the compiled ones write 0.0)."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a + 0.0 if a.dtype.kind == "f" else a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def rollout_digests(name: str, events: dict | None = None, **batch_kwargs) -> list[str]:
    """Per-step digests of a seeded rollout of ``ROLLOUT_CONFIGS[name]``: random actions, then a
    scripted swarm (captures, retired guardians, intruders that leave); an environment that ends
    is reset alone (its streams continue). Each digest covers the observations, rewards, flags,
    intruder observations and state; the last one the episode records. ``events`` (a dict), if
    given, counts the steps with a retired guardian and the partial resets."""
    from mozzie_baselines.guardians import RandomSwarming, VelocityAlignment

    cfg = GuardiansConfig(**QUICK, **ROLLOUT_CONFIGS[name])
    batch = GuardiansBatch(cfg, ROLLOUT_ENVS, **batch_kwargs)
    rng = np.random.default_rng(3)
    policy = (VelocityAlignment() if cfg.alert else RandomSwarming()).bind(cfg).reset(seed=0)
    obs = batch.reset(seed=11)
    out = [_digest(obs, batch.intruder_observations(), batch.pos, batch.vel)]
    for k in range(ROLLOUT_STEPS):
        if k < RANDOM_STEPS:
            actions = rng.uniform(-1, 1, (ROLLOUT_ENVS, cfg.n_guardians, batch.act_size))
        else:
            actions = policy(obs)
        intruder_actions = (rng.uniform(-1, 1, (ROLLOUT_ENVS, cfg.n_intruders, 2))
                            if cfg.intruders == "agents" else None)
        step = batch.step(actions, intruder_actions)
        out.append(_digest(step.obs, step.reward, step.intruder_reward, step.terminated,
                           step.truncated, batch.intruder_observations(), batch.pos, batch.vel))
        obs = step.obs
        ended = step.terminated | step.truncated
        if events is not None:
            events["retired"] = events.get("retired", 0) + int(batch.retired.any())
            events["resets"] = events.get("resets", 0) + int(ended.sum())
        if ended.any():
            obs = batch.reset(envs=ended)
            out.append(_digest(obs))
    out.append(_digest(batch._records.table))
    return out


PURSUIT_CONFIGS = {
    "sinusoid": dict(),
    "random_noisy": dict(target="random", noise="hovercraft", latency=0.03, accel_limit=5.0),
    "evasive_tracking": dict(target="evasive", mode="tracking", saturation="component",
                             accel_limit=3.0),
    "agent": dict(target="agent", max_time=2.0),
}
PURSUIT_ENVS, PURSUIT_STEPS = 4, 300


def pursuit_rollout_digests(name: str) -> list[str]:
    """Per-step digests of a seeded pursuit rollout (random actions; an environment that ends is
    reset alone): observations, rewards, flags and state."""
    from mozzie_envs.pursuit.batch import PursuitBatch
    from mozzie_envs.pursuit.config import PursuitConfig

    cfg = PursuitConfig(**PURSUIT_CONFIGS[name])
    batch = PursuitBatch(cfg, PURSUIT_ENVS)
    rng = np.random.default_rng(5)
    out = [_digest(batch.reset(seed=2), batch.pos, batch.vel)]
    for _ in range(PURSUIT_STEPS):
        target = (rng.uniform(-1, 1, (PURSUIT_ENVS, 2)) if cfg.target == "agent" else None)
        step = batch.step(rng.uniform(-1, 1, (PURSUIT_ENVS, 2)), target)
        out.append(_digest(step.obs, step.reward, step.terminated, step.truncated, batch.pos,
                           batch.vel))
        ended = step.terminated | step.truncated
        if ended.any():
            out.append(_digest(batch.reset(envs=ended)))
    out.append(_digest(*(batch.metrics[k] for k in sorted(batch.metrics))))
    return out


def record() -> None:
    """Write the fixture from the code in this checkout."""
    import mozzie_envs
    from mozzie_envs.core import kernels

    data = {"recorded_with": {"mozzie_envs": mozzie_envs.__version__,
                              "numpy": np.__version__, "machine": platform.machine(),
                              "kernels": kernels.BACKEND},
            "digests": {name: rollout_digests(name) for name in ROLLOUT_CONFIGS},
            "pursuit_digests": {name: pursuit_rollout_digests(name) for name in PURSUIT_CONFIGS}}
    FIXTURE.parent.mkdir(exist_ok=True)
    FIXTURE.write_text(json.dumps(data, indent=0) + "\n", encoding="utf-8")


# ----------------------------------------------------------------- bit-identical to before
def _fixture() -> dict:
    data = json.loads(FIXTURE.read_text(encoding="utf-8"))
    made = data["recorded_with"]
    if (made["machine"], made["numpy"].split(".")[:2]) != (platform.machine(),
                                                            np.__version__.split(".")[:2]):
        pytest.skip(f"the digests were recorded on {made['machine']} with numpy "
                    f"{made['numpy']}: other arithmetic may round differently")
    return data


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("name", sorted(ROLLOUT_CONFIGS))
def test_guardian_episodes_are_bit_identical_to_the_fresh_array_code(monkeypatch, name,
                                                                     backend):
    """Every step of every rollout (observations, rewards, flags, intruder observations, state,
    records) equals the recording, whichever the kernel backend."""
    expected = _fixture()["digests"][name]
    if backend == "numba" and kernels.numba is None:
        pytest.skip("numba not installed")
    monkeypatch.setattr(kernels, "BACKEND", backend)
    got = rollout_digests(name)
    first = next((k for k, (a, b) in enumerate(zip(got, expected, strict=True)) if a != b), None)
    assert first is None, f"{name}: digest {first} of {len(expected)} differs"


@pytest.mark.parametrize("name", sorted(PURSUIT_CONFIGS))
def test_pursuit_episodes_are_bit_identical_to_before(name):
    assert pursuit_rollout_digests(name) == _fixture()["pursuit_digests"][name]


@pytest.mark.parametrize("name", sorted(ROLLOUT_CONFIGS))
def test_the_recorded_rollouts_see_captures_and_resets(name):
    """The recordings are worth comparing: guardians retire, episodes end and are reset."""
    events: dict = {}
    rollout_digests(name, events)
    assert events["retired"] > 0 and events["resets"] > 0


if __name__ == "__main__":
    record()
    sys.exit(0)
