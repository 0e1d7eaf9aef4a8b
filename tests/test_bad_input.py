"""Bad input: every configuration, seed and action a user can get wrong gives a clear error
naming the parameter or the agent, or is handled as documented."""

from __future__ import annotations

import dataclasses
import math
import re
import time

import gymnasium
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mozzie_envs import guardians_v1, mating_swarm_v0, pursuit_v0
from mozzie_envs.core import kernels, validation
from mozzie_envs.guardians import GuardiansConfig
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.intruders import BreakAway
from mozzie_envs.mosquito.mating import MatingModelConfig, MatingSwarm
from mozzie_envs.pursuit import PursuitConfig
from mozzie_envs.pursuit.batch import PursuitBatch
from mozzie_envs.pursuit.gym_env import PursuitEnv, PursuitVectorEnv
from mozzie_envs.sb3 import SharedVecEnv

CONFIGS = (PursuitConfig, GuardiansConfig)
SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}


def _fields(cls, annotation):
    """The init fields of ``cls`` whose annotation (a string) mentions ``annotation``."""
    return [f.name for f in dataclasses.fields(cls) if f.init and annotation in str(f.type)]


# ------------------------------------------------------------------------ types of fields
def test_every_bool_field_refuses_what_is_not_a_bool():
    bools = {cls: _fields(cls, "bool") for cls in CONFIGS}
    assert bools[GuardiansConfig] == ["observe_in_flight", "full_observation",
                                      "alert"]  # not vacuous
    for cls, names in bools.items():
        for name in names:
            for bad in ("False", "no", 0, 1, 1.0, None):
                with pytest.raises(ValueError, match=rf"{name}={re.escape(repr(bad))} must be a "
                                                     r"bool \(True or False\)"):
                    cls(**{name: bad})
            config = cls(**{name: np.bool_(True)})
            assert getattr(config, name) is True  # stored as a Python bool


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_number_field_refuses_bools_and_strings(cls):
    numbers = [f.name for f in dataclasses.fields(cls)
               if f.init and str(f.type).split(" | ")[0] in ("int", "float")]
    assert len(numbers) >= 10
    for name in numbers:
        for bad in (True, np.bool_(False), "1"):
            with pytest.raises(ValueError, match=rf"^{name}="):
                cls(**{name: bad})


def test_payoff_tau_true_is_not_one_second_and_numpy_numbers_are_accepted():
    with pytest.raises(ValueError, match="payoff_tau=True must be a real number"):
        GuardiansConfig(payoff_tau=True)
    config = GuardiansConfig(payoff_tau=np.float32(2.0), n_guardians=np.int64(4))
    assert type(config.payoff_tau) is float and type(config.n_guardians) is int
    assert config == GuardiansConfig(payoff_tau=2.0, n_guardians=4)
    assert GuardiansConfig(payoff_tau=math.inf).payoff_tau == math.inf


# ------------------------------------------------------------- values that used to blow up
@pytest.mark.parametrize("make, kwargs, name", [
    (pursuit_v0.parallel_env, {"command_limit": 1e200}, "command_limit"),
    (pursuit_v0.parallel_env, {"initial_target_speed": 1e200}, "initial_target_speed"),
    (pursuit_v0.parallel_env, {"initial_range": (1.0, 1e200)}, "initial_range"),
    (pursuit_v0.parallel_env, {"energy_weight": 1e300}, "energy_weight"),
    (pursuit_v0.parallel_env, {"latency": 1e9}, "latency"),
    (pursuit_v0.parallel_env, {"latency": 20.0, "max_time": 10.0}, "latency"),
    (guardians_v1.parallel_env, {"latency": 1e9}, "latency"),
    (guardians_v1.parallel_env, {"accel_bias": 1e200}, "accel_bias"),
    (guardians_v1.parallel_env, {"initial_radius": 1e200}, "initial_radius"),
    (guardians_v1.parallel_env, {"guardian_init": {"positions": [[1e200, 0.0]] * 10}},
     "guardian_init.positions"),
    (guardians_v1.parallel_env, {"n_guardians": 10**6, "k_neighbors": 1000},
     "n_guardians=1000000"),
    (guardians_v1.parallel_env, {"k_neighbors": 10**12}, "k_neighbors=1000000000000"),
])
def test_values_that_would_blow_up_are_refused_naming_the_parameter(make, kwargs, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        make(**kwargs)


def test_the_largest_accepted_command_limit_keeps_everything_finite():
    env = pursuit_v0.parallel_env(command_limit=1e6, target="sinusoid")
    env.reset(seed=0)
    for _ in range(env.config.max_steps):
        obs, rew, term, trunc, info = env.step({"pursuer": np.ones(2)})
        assert np.isfinite(obs["pursuer"]).all() and math.isfinite(rew["pursuer"])
        if term["pursuer"] or trunc["pursuer"]:
            break
    assert all(np.isfinite(v).all() for v in info["pursuer"].values())


def test_latency_up_to_the_horizon_is_accepted():
    assert PursuitConfig(latency=10.0, max_time=10.0).delay == 1000
    assert GuardiansConfig(latency=1.0, max_time=1.0).delay == 50


@pytest.mark.parametrize("cls", CONFIGS)
def test_dt_longer_than_the_horizon_is_refused_alike(cls):
    with pytest.raises(ValueError, match=re.escape(
            "dt=1.0 must be <= the episode horizon max_time=0.5 s")):
        cls(dt=1.0, max_time=0.5)
    assert cls(dt=0.5, max_time=0.5).max_steps == 1


def test_mating_swarm_dt_longer_than_the_horizon_is_refused_like_the_others():
    with pytest.raises(ValueError, match=re.escape(
            "dt=5 must be <= the episode horizon max_time=1 s")):
        mating_swarm_v0.parallel_env(dt=5, max_time=1)
    with pytest.raises(ValueError, match=re.escape("dt=1.0 must be <= the episode horizon")):
        MatingModelConfig(dt=1.0, max_time=0.5)
    assert MatingModelConfig(dt=0.5, max_time=0.5).max_steps == 1


@pytest.mark.parametrize("make, name", [
    (lambda: guardians_v1.parallel_env(n_guardians=10**12), "n_guardians=1000000000000"),
    (lambda: guardians_v1.parallel_env(n_guardians=10**9, intruders="agents"),
     "n_guardians=1000000000"),
    (lambda: mating_swarm_v0.parallel_env(n_males=10**12), "n_males=1000000000000"),
    (lambda: mating_swarm_v0.parallel_env(n_females=10**12), "n_females=1000000000000"),
    (lambda: mating_swarm_v0.parallel_env(k_neighbors=10**12), "k_neighbors=1000000000000"),
    (lambda: MatingSwarm(MatingModelConfig(n_males=10**7), 1), "n_males=10000000"),
])
def test_a_swarm_larger_than_memory_is_refused_at_once_naming_its_size(make, name):
    # Before the per-agent names, the spaces or any array are built (a MemoryError after
    # 43 s, or a raw numpy one, before).
    start = time.perf_counter()
    with pytest.raises(ValueError, match=re.escape(name) + r".*more than this machine's"):
        make()
    assert time.perf_counter() - start < 5


def test_a_batch_larger_than_memory_is_refused_naming_its_sizes(monkeypatch):
    monkeypatch.setattr(validation, "physical_memory", lambda: 10**6)
    with pytest.raises(ValueError, match=r"num_envs=1000 with n_guardians=10, .*more than "
                                         r"this machine's"):
        GuardiansBatch(GuardiansConfig(), 1000)
    with pytest.raises(ValueError, match=r"num_envs=100 with latency=5 s \(500 steps\)"):
        PursuitBatch(PursuitConfig(latency=5.0), 100)
    GuardiansBatch(GuardiansConfig(), 1)  # small enough
    with pytest.raises(ValueError, match=r"num_swarms=1000 with n_males=10, n_females=1, "):
        MatingSwarm(MatingModelConfig(), 1000)
    MatingSwarm(MatingModelConfig(), 1)
    monkeypatch.setattr(validation, "physical_memory", lambda: None)  # unknown: no check
    PursuitBatch(PursuitConfig(latency=5.0), 100)


@pytest.mark.parametrize("make", [
    lambda n: gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=n),
    lambda n: PursuitBatch(PursuitConfig(), n),
    lambda n: GuardiansBatch(GuardiansConfig(), n),
    lambda n: SharedVecEnv(GuardiansConfig(), n),
])
@pytest.mark.parametrize("bad", [True, 2.0, "2", 0])
def test_num_envs_must_be_a_positive_integer_not_a_bool(make, bad):
    with pytest.raises(ValueError, match=rf"num_envs={re.escape(repr(bad))} must be an integer"):
        make(bad)


def test_initial_state_needs_its_velocities():
    with pytest.raises(ValueError, match=r"initial_state=.* is missing the key\(s\) "
                                         r"\['velocities'\]"):
        pursuit_v0.parallel_env(initial_state={"positions": [[0, 0], [1, 0]]})
    with pytest.raises(ValueError, match="initial_state.velocities"):
        PursuitConfig(initial_state={"positions": [[0, 0], [1, 0]],
                                     "velocities": [[0, 0], [1j, 0]]})
    with pytest.raises(ValueError, match=r"guardian_init=.* is missing the key\(s\) "
                                         r"\['positions'\]"):
        GuardiansConfig(guardian_init={"velocities": [[0, 0]] * 10})
    with pytest.raises(ValueError, match=r"intruder_schedule=.* is missing the key\(s\) "
                                         r"\['azimuths'\]"):
        GuardiansConfig(intruders="schedule", intruder_schedule={"arrival_times": [12.0]})
    # guardian_init documents its velocities as optional (at rest).
    cfg = GuardiansConfig(n_guardians=2, guardian_init={"positions": [[0.1, 0], [0, 0.1]]})
    assert cfg.guardian_init.velocities == ((0.0, 0.0), (0.0, 0.0))


# -------------------------------------------------------------------------------- seeds
def _seed_entry_points():
    cfg = GuardiansConfig(n_guardians=3, **SHORT)
    return {
        "pursuit parallel": lambda s: pursuit_v0.parallel_env().reset(seed=s),
        "pursuit aec": lambda s: pursuit_v0.env().reset(seed=s),
        "guardians parallel": lambda s: guardians_v1.parallel_env(**SHORT).reset(seed=s),
        "gymnasium env": lambda s: gymnasium.make("mozzie/Pursuit-v0").reset(seed=s),
        "gymnasium vector env": lambda s: PursuitVectorEnv(num_envs=2).reset(seed=s),
        "pursuit batch": lambda s: PursuitBatch(PursuitConfig(), 2).reset(seed=s),
        "guardians batch": lambda s: GuardiansBatch(cfg, 2).reset(seed=s),
        "sb3": lambda s: SharedVecEnv(cfg, 2, seed=s).reset(),
    }


@pytest.mark.parametrize("entry", list(_seed_entry_points()))
@pytest.mark.parametrize("bad", [-1, 1.5, "5", True, np.float64(3.0)])
def test_bad_seeds_are_refused_naming_seed_and_the_rule(entry, bad):
    with pytest.raises(ValueError, match=rf"^seed={re.escape(repr(bad))} must be None or a "
                                         "non-negative integer"):
        _seed_entry_points()[entry](bad)


@pytest.mark.parametrize("entry", list(_seed_entry_points()))
def test_numpy_integer_seeds_equal_python_ones(entry):
    reset = _seed_entry_points()[entry]
    first, second = reset(np.int64(5)), reset(5)
    obs = [r[0] if isinstance(r, tuple) else r for r in (first, second)]
    if isinstance(obs[0], dict):
        obs = [np.stack(list(o.values())) for o in obs]
    np.testing.assert_array_equal(obs[0], obs[1])


def test_batches_take_one_seed_per_environment():
    batch = PursuitBatch(PursuitConfig(), 2)
    np.testing.assert_array_equal(batch.reset(seed=[7, 8]), batch.reset(seed=7))
    batch.reset(seed=[np.int64(3), None])
    with pytest.raises(ValueError, match=r"seed\[1\]=-2 must be None or a non-negative"):
        batch.reset(seed=[1, -2])
    with pytest.raises(ValueError, match=r"seed=\[1, 2, 3\] must give one entry per "
                                         r"environment \(2\)"):
        batch.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match=r"seed=\[1\] must be None or a non-negative integer"):
        pursuit_v0.parallel_env().reset(seed=[1])  # a single environment takes one seed


# ------------------------------------------------------------------------------ actions
def test_complex_actions_are_refused_naming_the_agent():
    env = pursuit_v0.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action for agent 'target' must be real numbers"):
        env.step({"pursuer": np.zeros(2), "target": np.array([0.5 + 0.5j, 0])})
    env = guardians_v1.parallel_env(**SHORT)
    env.reset(seed=0)
    actions = {a: np.zeros(2) for a in env.agents}
    actions["guardian_3"] = np.array([0.5 + 1j, 0.0])
    with pytest.raises(ValueError, match="action for agent 'guardian_3' must be real numbers"):
        env.step(actions)
    actions["guardian_3"] = ["0.5", "0"]  # text is not a number either
    with pytest.raises(ValueError, match="'guardian_3' must be real numbers"):
        env.step(actions)
    gym_env = PursuitEnv()
    gym_env.reset(seed=0)
    with pytest.raises(ValueError, match="'pursuer' must be real numbers"):
        gym_env.step(np.array([1j, 0]))
    vec = PursuitVectorEnv(num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="'pursuer' must be real numbers"):
        vec.step(np.zeros((2, 2), complex))


@pytest.mark.parametrize("make", [lambda: pursuit_v0.parallel_env(),
                                  lambda: guardians_v1.parallel_env(**SHORT)])
@pytest.mark.parametrize("bad", [[0.0, 0.0], np.zeros((10, 2)), None, "pursuer"])
def test_step_takes_a_dict(make, bad):
    env = make()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="actions must be a dict mapping each live agent"):
        env.step(bad)


def test_shared_vec_env_takes_exactly_one_row_per_agent():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (6, 2))  # 2 environments × 3 guardians, 2-D actions
    venv = SharedVecEnv(GuardiansConfig(n_guardians=3, **SHORT), 2, seed=0)
    venv.reset()
    for bad in (actions.T.copy(), actions.ravel(), actions[None]):
        with pytest.raises(ValueError, match=re.escape(f"actions have shape {bad.shape}, but "
                                                       "should have shape (6, 2)")):
            venv.step(bad)
    with pytest.raises(ValueError, match="actions must be real numbers"):
        venv.step(actions + 1j)
    obs, *_ = venv.step(actions)
    assert obs.shape == (6, venv.observation_space.shape[0])


# ------------------------------------------------------------------ adaptive intruders, K_T = 0
def test_adaptive_intruders_without_neighbour_slots_fly_straight():
    """With intruder_k_neighbors=0 BreakAway sees no guardian: it flies as "random" does."""
    runs = []
    for intruders in ("adaptive", "random"):
        env = guardians_v1.parallel_env(intruders=intruders, intruder_k_neighbors=0,
                                        n_intruders=2, **SHORT)
        env.reset(seed=3)
        trace = []
        while env.agents:
            env.step({a: np.full(2, 0.3) for a in env.agents})
            trace.append(env.unwrapped._batch.pos[0].copy())
        runs.append(np.array(trace))
    np.testing.assert_array_equal(runs[0], runs[1])
    policy = BreakAway().bind(GuardiansConfig(intruders="agents", intruder_k_neighbors=0))
    np.testing.assert_array_equal(policy(np.ones((4, 3, 6))), np.zeros((4, 3, 2)))


def test_break_away_as_the_opponent_of_learning_guardians_with_no_slots():
    cfg = GuardiansConfig(n_guardians=3, intruders="agents", intruder_k_neighbors=0, **SHORT)
    venv = SharedVecEnv(cfg, 2, opponent=BreakAway(), seed=0)
    venv.reset()
    for _ in range(20):
        venv.step(np.zeros((6, 2)))


# ------------------------------------------------------- who is perceived on a capture step
def _capture_scene(**kwargs):
    """Guardian 0 closes in slowly on the intruder (from ψ = 0, at x = 6 − 3t) along its path
    and captures it; guardian 1 flies beside, 0.4 m off the path, and never recognises it."""
    init = {"positions": [[5.3, 0.0], [5.3, 0.4]], "velocities": [[-2.9, 0.0], [-2.9, 0.0]]}
    return guardians_v1.parallel_env(
        n_guardians=2, guardian_init=init, intruders="schedule", intruder_distance=3.0,
        intruder_schedule={"arrival_times": [2.0], "azimuths": [0.0]}, max_time=4.0, **kwargs)


def _slots(obs):
    return obs[4:].reshape(-1, 7)


@pytest.mark.parametrize("full_observation", [False, True])
def test_the_capturer_and_its_intruder_leave_the_others_observations_at_once(
        full_observation):
    env = _capture_scene(full_observation=full_observation)
    obs, _ = env.reset(seed=0)
    filled = []  # guardian 1's filled slots after each step
    while True:
        before = obs
        obs, _, term, _, _ = env.step({a: np.zeros(2) for a in env.agents})
        if term["guardian_0"]:
            break
        filled.append(_slots(obs["guardian_1"])[:, 6].sum())
    b = env.unwrapped._batch
    assert b.metrics()["capturer"][0, 0] == 0 and b.retired[0].tolist() == [True, False]
    # Up to the step before: guardian 0, and the intruder once it has appeared (with the full
    # observation it is recognised, hence captured, on the step it appears).
    assert filled[-1] == (1 if full_observation else 2) and filled[0] == 1
    assert _slots(before["guardian_0"])[:, 6].sum() >= 1
    # On the capture step guardian 1 perceives neither the capturer nor the captured intruder,
    # and the capturer's own last observation has no slot filled.
    np.testing.assert_array_equal(_slots(obs["guardian_1"]), 0.0)
    np.testing.assert_array_equal(_slots(obs["guardian_0"]), 0.0)


def test_capture_step_observations_agree_between_the_kernel_and_the_reference(monkeypatch):
    def episode():
        env = _capture_scene(k_neighbors=3)
        out = [np.stack(list(env.reset(seed=0)[0].values()))]
        while env.agents:
            obs = env.step({a: np.zeros(2) for a in env.agents})[0]
            out.append(np.stack([obs[a] for a in sorted(obs)]))
        return out

    fast = episode()
    monkeypatch.setattr(kernels, "BACKEND", "numpy")  # every kernel's NumPy reference
    reference = episode()
    assert len(fast) == len(reference)
    for a, b in zip(fast, reference, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_a_captured_intruder_never_appears_unflagged_in_random_swarms():
    """Repro r15: across seeds, no observation on a capture step holds the captured intruder."""
    from mozzie_baselines.guardians import RandomSwarming

    env = guardians_v1.parallel_env(**SHORT)
    cfg = env.config
    policy = RandomSwarming(k_r=0.2).bind(cfg)
    captures = 0
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        policy.reset(seed=seed)
        while env.agents:
            full = np.zeros((1, cfg.n_guardians, env.observation_space("guardian_0").shape[0]))
            for a in env.agents:
                full[0, int(a.split("_")[1])] = obs[a]
            act = policy(full)[0]
            obs, _, term, _, _ = env.step({a: act[int(a.split("_")[1])] for a in env.agents})
            b = env.unwrapped._batch
            if b.metrics()["captured"][0, 0] and any(term.values()):
                captures += 1
                intruder = b.pos[0, cfg.n_guardians]
                for a, o in obs.items():
                    i = int(a.split("_")[1])
                    filled = _slots(o)[_slots(o)[:, 6] > 0]
                    gaps = np.linalg.norm(b.pos[0, i] + filled[:, :2] - intruder, axis=1)
                    assert not np.any(gaps < 1e-6), (seed, a)
                break
    assert captures > 0


# --------------------------------------------------------------------------- fuzzing
_ANY = st.one_of(st.none(), st.booleans(), st.integers(-10**7, 10**7),
                 st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3),
                 st.complex_numbers(max_magnitude=10), st.lists(st.floats(-2, 2), max_size=3))


@settings(max_examples=150, deadline=None)
@given(cls=st.sampled_from(CONFIGS), data=st.data())
def test_fuzzed_fields_either_raise_naming_the_field_or_give_a_finite_episode(cls, data):
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    picked = data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=2, unique=True))
    kwargs = {name: data.draw(_ANY, label=name) for name in picked}
    make = pursuit_v0.parallel_env if cls is PursuitConfig else guardians_v1.parallel_env
    try:
        env = make(**kwargs)
    except ValueError as err:
        assert any(name in str(err) for name in picked), err
        return
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        if not env.agents:
            break
        obs, rewards, *_ = env.step({a: np.ones(env.action_space(a).shape) for a in env.agents})
        assert all(np.isfinite(o).all() for o in obs.values())
        assert all(math.isfinite(r) for r in rewards.values())
