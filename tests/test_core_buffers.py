"""The guardians core writes its observations into one buffer: episodes are bit-identical to the
code that built fresh arrays every step, and no face hands out an array that a later step
changes (Gymnasium's ``copy`` convention: the core copies unless told ``copy=False``).

``tests/data/core_rollouts.json`` holds per-step digests of seeded rollouts. They were recorded
with the code before the buffers (commit bc715d8, fresh arrays every step), which the buffered
code reproduced bit for bit; then re-recorded when the observations became float32, after
checking that with float64 observations the buffered code still gave the old digests and that
the float32 observations are the float64 ones rounded once
(:func:`test_float32_observations_are_the_float64_ones_rounded_once`). ``python -m
tests.test_core_buffers`` re-records them (only ever from code known to be right).
"""

from __future__ import annotations

import copy
import hashlib
import json
import platform
import sys
from pathlib import Path

import numpy as np
import pytest

from mozzie_envs import guardians_v1, guardians_vs_intruders_v1, pursuit_v0
from mozzie_envs.core import kernels
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig, layout
from mozzie_envs.guardians.layout import unpack
from mozzie_envs.pursuit.gym_env import PursuitEnv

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
@pytest.mark.parametrize("copy", [True, False])
@pytest.mark.parametrize("name", sorted(ROLLOUT_CONFIGS))
def test_guardian_episodes_are_bit_identical_to_the_recording(monkeypatch, name, copy, backend):
    """Every step of every rollout (observations, rewards, flags, intruder observations, state,
    records) equals the recording (see the module doc), whichever the ``copy`` flag and kernel
    backend."""
    expected = _fixture()["digests"][name]
    if backend == "numba" and kernels.numba is None:
        pytest.skip("numba not installed")
    monkeypatch.setattr(kernels, "BACKEND", backend)
    got = rollout_digests(name, copy=copy)
    first = next((k for k, (a, b) in enumerate(zip(got, expected, strict=True)) if a != b), None)
    assert first is None, f"{name}: digest {first} of {len(expected)} differs"


def _random_rollout(cfg: GuardiansConfig, steps: int = 240) -> list[np.ndarray]:
    """Guardian and intruder observations and the state of a seeded rollout on random actions."""
    batch, rng = GuardiansBatch(cfg, ROLLOUT_ENVS), np.random.default_rng(1)
    out = [batch.reset(seed=5), batch.intruder_observations()]
    for _ in range(steps):
        step = _step(batch, rng)
        out += [step.obs, batch.intruder_observations(), batch.pos.copy(), batch.vel.copy()]
    return out


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("name", ["bench", "full_observation", "hold_latency", "agents"])
def test_float32_observations_are_the_float64_ones_rounded_once(monkeypatch, name, backend):
    """The observations are computed in float64 and stored as float32: on the same actions the
    float32 core's observations are exactly the float64 core's rounded to float32, and its state
    is the float64 core's, bit for bit (the state does not depend on the observations' dtype)."""
    if backend == "numba" and kernels.numba is None:
        pytest.skip("numba not installed")
    monkeypatch.setattr(kernels, "BACKEND", backend)
    cfg = GuardiansConfig(**QUICK, **ROLLOUT_CONFIGS[name])
    got = _random_rollout(cfg)
    monkeypatch.setattr(layout, "OBS_DTYPE", np.float64)
    wide = _random_rollout(cfg)
    assert got[0].dtype == got[1].dtype == np.float32 and wide[0].dtype == np.float64
    for a, b in zip(got, wide, strict=True):
        np.testing.assert_array_equal(a, b.astype(a.dtype))  # the state: float64 both


@pytest.mark.parametrize("name", sorted(PURSUIT_CONFIGS))
def test_pursuit_episodes_are_bit_identical_to_before(name):
    assert pursuit_rollout_digests(name) == _fixture()["pursuit_digests"][name]


@pytest.mark.parametrize("name", sorted(ROLLOUT_CONFIGS))
def test_the_recorded_rollouts_see_captures_and_resets(name):
    """The recordings are worth comparing: guardians retire, episodes end and are reset."""
    events: dict = {}
    rollout_digests(name, events)
    assert events["retired"] > 0 and events["resets"] > 0


# ----------------------------------------------------------------------- the copy flag
def _step(batch: GuardiansBatch, rng: np.random.Generator):
    actions = rng.uniform(-1, 1, (batch.num_envs, batch.n_guardians, batch.act_size))
    intruders = (rng.uniform(-1, 1, (batch.num_envs, batch.n_intruders, 2))
                 if batch.config.intruders == "agents" else None)
    return batch.step(actions, intruders)


def test_batch_observations_are_copies_by_default():
    cfg = GuardiansConfig(**dict(QUICK, warmup=1.0), alert=True)
    batch, rng = GuardiansBatch(cfg, 3), np.random.default_rng(0)
    received = [batch.reset(seed=0)]
    for _ in range(30):
        received.append(_step(batch, rng).obs)
    received.append(batch.observations())
    received.append(batch.reset(envs=np.array([True, False, True])))
    snapshot = [a.copy() for a in received]
    for _ in range(5):
        _step(batch, rng)
    batch.reset(seed=1)
    for got, then in zip(received, snapshot, strict=True):
        np.testing.assert_array_equal(got, then)
        assert got.flags.writeable
    assert not any(np.shares_memory(a, b) for a, b in zip(received, received[1:], strict=False))


def test_copy_false_hands_out_the_read_only_buffer_the_next_step_overwrites():
    cfg = GuardiansConfig(**dict(QUICK, warmup=1.0), alert=True)
    batch, rng = GuardiansBatch(cfg, 3, copy=False), np.random.default_rng(0)
    first = batch.reset(seed=0)
    assert not first.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        first[0, 0, 0] = 1.0
    then = first.copy()
    second = _step(batch, rng).obs
    assert np.shares_memory(first, second) and not np.array_equal(first, then)
    np.testing.assert_array_equal(first, second)
    assert np.shares_memory(batch.observations(), second)
    with pytest.raises(ValueError, match="copy='yes' must be True"):
        GuardiansBatch(cfg, 1, copy="yes")


def test_observations_rebuilt_between_steps_equal_the_steps_own():
    """``observations()`` (and the ``dist``/``visible`` views of the last sensing) rebuilt from
    the state at any time equal what the step returned, captures and departures included."""
    from mozzie_baselines.guardians import VelocityAlignment

    cfg = GuardiansConfig(**QUICK, **ROLLOUT_CONFIGS["full_observation"])
    batch, rng = GuardiansBatch(cfg, 3), np.random.default_rng(2)
    policy = VelocityAlignment().bind(cfg).reset(seed=0)
    obs = batch.reset(seed=4)
    for k in range(300):
        obs = _step(batch, rng).obs if k < 100 else batch.step(policy(obs)).obs
        np.testing.assert_array_equal(batch.observations(), obs)
        view = unpack(obs)
        # Slot masks agree with what ``visible`` says each guardian perceives.
        np.testing.assert_array_equal(view.mask.sum(axis=-1),
                                      np.minimum(batch.visible.sum(axis=-1), cfg.k_neighbors))
    assert batch.retired.any()


# ---------------------------------------------------------------------------------- faces
class Received:
    """What a user was handed, kept as handed and as a deep copy made at once: a later step
    must not change it (unless they opted out with copy=False on the core itself)."""

    def __init__(self):
        self.items: list[tuple[str, object, object]] = []

    def __call__(self, label: str, value):
        self.items.append((label, value, copy.deepcopy(value)))
        return value

    def check(self) -> int:
        for label, value, then in self.items:
            _assert_same(value, then, label)
        return len(self.items)


def _assert_same(value, then, label: str) -> None:
    if isinstance(then, dict):
        assert isinstance(value, dict) and value.keys() == then.keys(), label
        for key in then:
            _assert_same(value[key], then[key], f"{label}[{key!r}]")
    elif isinstance(then, (list, tuple)):
        assert len(value) == len(then), label
        for k, (a, b) in enumerate(zip(value, then, strict=True)):
            _assert_same(a, b, f"{label}[{k}]")
    elif isinstance(then, np.ndarray):
        assert value.dtype == then.dtype, label
        np.testing.assert_array_equal(value, then, err_msg=label)
    else:
        assert value == then or (value != value and then != then), label


SHORT = dict(warmup=1.0, arrival_spread=0.5, intruder_distance=2.0, max_time=3.0)
PARALLEL_FACES = {
    "guardians": lambda: guardians_v1.parallel_env(alert=True, **SHORT),
    "game": lambda: guardians_vs_intruders_v1.parallel_env(n_intruders=2, **SHORT),
    "pursuit": lambda: pursuit_v0.parallel_env(target="agent", max_time=1.0),
}


@pytest.mark.parametrize("name", sorted(PARALLEL_FACES))
def test_parallel_observations_and_infos_never_change_after_a_later_step(name):
    env = PARALLEL_FACES[name]()
    got, rng = Received(), np.random.default_rng(0)
    for episode in range(2):
        got(f"reset {episode}", env.reset(seed=episode))
        while env.agents:
            actions = {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32)
                       for a in env.agents}
            got("step", env.step(actions))
            got("state", env.state())
    assert got.check() > 100


@pytest.mark.parametrize("make", [guardians_v1.env, guardians_vs_intruders_v1.env, pursuit_v0.env])
def test_aec_observations_and_infos_never_change_after_a_later_step(make):
    env = make(**(SHORT if make is not pursuit_v0.env else dict(max_time=0.5)))
    got, rng = Received(), np.random.default_rng(0)
    env.reset(seed=0)
    for agent in env.agent_iter():
        got(agent, env.last())
        got(f"observe {agent}", env.observe(agent))
        done = env.terminations[agent] or env.truncations[agent]
        env.step(None if done else rng.uniform(-1, 1, env.action_space(agent).shape)
                 .astype(np.float32))
    assert got.check() > 100


def test_gymnasium_faces_never_change_what_they_returned():
    import gymnasium

    got, rng = Received(), np.random.default_rng(0)
    single = PursuitEnv(max_time=0.5)
    got("reset", single.reset(seed=0))
    for _ in range(120):  # past the end: reset when done
        out = got("step", single.step(single.action_space.sample()))
        if out[2] or out[3]:
            got("reset", single.reset())
    vector = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=3,
                                vectorization_mode="vector_entry_point", max_time=0.3)
    got("vector reset", vector.reset(seed=0))
    for _ in range(80):  # next-step autoresets
        got("vector step", vector.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32)))
    assert got.check() > 200


SB3_CASES = {
    "guardians": (dict(n_guardians=3, k_neighbors=4, n_intruders=2, alert=True), None),
    "intruders": (dict(n_guardians=3, k_neighbors=4, n_intruders=2, intruders="agents"),
                  "intruders"),
    "pursuer": (None, None),
}


@pytest.mark.parametrize("name", sorted(SB3_CASES))
def test_shared_vec_env_never_changes_what_it_returned(name):
    """Observations, infos (terminal observations, metrics), reset infos, and what the
    opponent policy is handed, through captures, leaving rows and autoresets."""
    pytest.importorskip("stable_baselines3")
    from mozzie_baselines.guardians import RandomSwarming
    from mozzie_envs.pursuit import PursuitConfig
    from mozzie_envs.sb3 import SharedVecEnv

    got = Received()
    changes, team = SB3_CASES[name]
    if changes is None:
        config, opponent = PursuitConfig(max_time=0.3), None
    else:  # Γ = 4.5: guardians capture, so rows leave mid-episode
        config = GuardiansConfig.from_nondimensional(4.5, 0.5, **QUICK, max_time=4.0, **changes)
        opponent = None
        if team == "intruders":
            guardians = RandomSwarming().bind(config).reset(seed=0)

            def opponent(obs):
                return guardians(got("opponent obs", obs))
    venv = SharedVecEnv(config, 4, team=team, opponent=opponent, seed=0)
    rng = np.random.default_rng(0)
    pursue = (RandomSwarming().bind(config).reset(seed=1) if name == "guardians" else None)
    obs = got("reset", venv.reset())
    got("reset infos", list(venv.reset_infos))
    left = done = 0
    for _ in range(300):
        if pursue is not None:
            actions = pursue(obs.reshape(4, venv.agents_per_env, -1)).reshape(venv.num_envs, -1)
        else:
            actions = rng.uniform(-1, 1, (venv.num_envs, venv.action_space.shape[0]))
        obs, rewards, dones, infos = got("step", venv.step(actions.astype(np.float32)))
        left += sum("left" in info for info in infos)
        done += int(dones.sum())
    assert done > 0 and (left > 0 or name != "guardians")  # guardians captured and left
    assert got.check() > 300


if __name__ == "__main__":
    record()
    sys.exit(0)
