"""Version 2 of the guardian tasks: the commands in flight in the observation (a Markov latency
task), the reward terms' potential-based shaping, the decision interval, and v1 kept loadable."""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest

from mozzie_baselines.guardians import (
    Circling,
    DisturbanceObserver,
    Orbiting,
    RandomSwarming,
    Static,
    VelocityAlignment,
)
from mozzie_envs.core import kernels
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig, layout
from mozzie_envs.guardians.batch import REWARD_TERMS
from mozzie_envs.tasks import (
    GUARDIAN_REWARD,
    GUARDIAN_REWARD_V1,
    STALE_REASONS,
    SUPERSEDED,
    TASKS,
    get_task,
    same_dynamics,
    tuned_baselines,
    tuned_entries,
)
from mozzie_eval.benchmark.decision_interval import HeldPolicy, largest_free_hold

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}
#: A small latency task: 3 steps of delay (0.06 s at dt = 0.02 s).
LATENT = dict(n_guardians=6, k_neighbors=4, alert=True, latency=0.06, **SHORT)
MARKOV = GuardiansConfig(**LATENT, observe_in_flight=True)
PLAIN = GuardiansConfig(**LATENT)


# ------------------------------------------------------------------------------- layout
def test_layout_round_trip_with_and_without_commands_in_flight():
    rng = np.random.default_rng(0)
    for d in (0, 1, 17):
        obs = rng.normal(size=(3, 5, layout.observation_size(4, d))).astype(np.float32)
        view = layout.unpack(obs, d)
        assert view.in_flight.shape == (3, 5, d, 2) and view.rel_pos.shape == (3, 5, 4, 2)
        assert np.shares_memory(view.in_flight, obs) or d == 0
        np.testing.assert_array_equal(layout.pack(*view), obs)
        assert layout.num_slots(obs, d) == 4
    assert layout.unpack(np.zeros(layout.observation_size(2))).in_flight.shape == (0, 2)
    with pytest.raises(ValueError, match="in_flight=D=1"):
        layout.unpack(np.zeros(layout.observation_size(2, 3)), 1)
    with pytest.raises(ValueError, match="in_flight=-1"):
        layout.num_slots(np.zeros(11), -1)


def test_the_markov_observation_is_the_plain_one_followed_by_the_commands_in_flight():
    assert MARKOV.in_flight_steps == 3 and PLAIN.in_flight_steps == 0
    assert GuardiansConfig(observe_in_flight=True).in_flight_steps == 0  # no latency: none
    batch = GuardiansBatch(MARKOV, 2)
    assert batch.obs_size == layout.observation_size(4, 3) == 4 + 7 * 4 + 6


def _episode(config, policy, steps=260, seed=4, num_envs=4):
    """Observations, actions and accelerations of ``steps`` steps of ``policy``."""
    batch = GuardiansBatch(config, num_envs)
    obs = batch.reset(seed=seed)
    policy.bind(config).reset(seed=seed)
    trace = []
    for _ in range(steps):
        action = policy(obs)
        vel = batch.vel[:, :config.n_guardians].copy()
        trace.append((obs, action, batch.in_flight().copy(), vel))
        obs = batch.step(action).obs
    return trace, batch


@pytest.mark.parametrize("make", [
    lambda: RandomSwarming(k_r=0.3), lambda: VelocityAlignment(), lambda: Static(),
    lambda: Orbiting(), lambda: Circling(), lambda: DisturbanceObserver(VelocityAlignment()),
])
@pytest.mark.parametrize("control", ["full", "strategy"])
def test_scripted_strategies_act_the_same_on_either_layout(make, control):
    """Every scripted law reads the entries before the commands in flight: the same actions, so
    the same episodes, with or without them (under either control)."""
    plain = dataclasses.replace(PLAIN, control=control)
    markov = dataclasses.replace(MARKOV, control=control)
    (a, _), (b, _) = _episode(plain, make()), _episode(markov, make())
    end = layout.slots_end(4)
    for (obs_a, act_a, *_), (obs_b, act_b, *_) in zip(a, b, strict=True):
        np.testing.assert_array_equal(obs_b[..., :end], obs_a)
        np.testing.assert_array_equal(act_b, act_a)
    assert any(layout.unpack(obs).recognised.any() for obs, *_ in a)  # and was pursued


def test_the_commands_in_flight_are_the_latency_buffers_and_applied_in_order():
    """Entry 0 is the acceleration of the next step (v′ − v = a·dt, no bias here), entry m the
    one m steps later; they equal the latency buffer's contents, oldest first."""
    trace, batch = _episode(MARKOV, RandomSwarming(k_r=0.5), steps=40)
    limit, dt, d = MARKOV.accel_limit, MARKOV.dt, MARKOV.delay
    for k in range(len(trace) - d):
        obs, _, flight, vel = trace[k]
        view = layout.unpack(obs, d)
        np.testing.assert_array_equal(view.in_flight, flight.astype(np.float32))
        moved = (trace[k + 1][3] - vel) / dt / limit
        np.testing.assert_allclose(flight[:, :, 0], moved, atol=1e-9)
        for m in range(1, d):  # entry m is entry m − 1 one step later
            np.testing.assert_array_equal(trace[k + 1][2][:, :, m - 1], flight[:, :, m])
    assert np.abs(trace[-1][2]).max() > 0.1  # not vacuous: commands were sent
    buffer = LatencyBuffer(3, (1, 2))
    for value in range(5):
        buffer.push(np.full((1, 2), float(value)))
    np.testing.assert_array_equal(buffer.in_flight()[0, :, 0], [2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="out shaped"):
        buffer.in_flight(np.zeros((2, 2)))


def test_the_commands_in_flight_are_zero_after_a_reset():
    batch = GuardiansBatch(MARKOV, 3)
    batch.reset(seed=0)
    for _ in range(5):
        batch.step(np.ones((3, 6, 3)))
    obs = batch.reset(seed=1, envs=np.array([True, False, True]))
    flight = layout.unpack(obs, 3).in_flight
    assert not flight[[0, 2]].any() and flight[1].any()


def test_the_markov_observations_are_the_same_on_both_backends(monkeypatch):
    """The slot kernel writes a view of the buffer that stops before the commands in flight."""
    if kernels.numba is None:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(kernels, "BACKEND", "numba")
    trace, _ = _episode(MARKOV, VelocityAlignment(), steps=200, num_envs=3)
    monkeypatch.setattr(kernels, "BACKEND", "numpy")
    reference, _ = _episode(MARKOV, VelocityAlignment(), steps=200, num_envs=3)
    for (obs, *_), (ref, *_) in zip(trace, reference, strict=True):
        np.testing.assert_array_equal(obs, ref)


def test_the_faces_declare_the_markov_observation_size():
    pytest.importorskip("stable_baselines3")
    from mozzie_envs import guardians_v1
    from mozzie_envs.sb3 import SharedVecEnv

    size = layout.observation_size(4, 3)
    env = guardians_v1.parallel_env(**LATENT, observe_in_flight=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space("guardian_0").shape == (size,)
    assert obs["guardian_0"].shape == (size,)
    venv = SharedVecEnv(MARKOV, 2, seed=0)
    assert venv.observation_space.shape == (size,) and venv.reset().shape == (12, size)


# ------------------------------------------------------------------------------- rewards
def _formation(batch):
    """Φ_f = −mean_i (‖r_i‖/ρ_s)² over the guardians in the swarm, from the state."""
    pos = batch.pos[:, :batch.n_guardians]
    r2 = (pos**2).sum(-1) / batch.config.rho_s**2 * ~batch.retired
    return -r2.sum(1) / np.maximum((~batch.retired).sum(1), 1)


def _returns(config, policy, num_envs=24, seed=0):
    """Per episode: every reward term's undiscounted and γ-discounted sum, the rewards', the
    steps, Φ_f at the start and at the end, and the batch."""
    batch = GuardiansBatch(config, num_envs)
    obs = batch.reset(seed=seed)
    formation = {"start": _formation(batch), "end": np.zeros(num_envs)}
    policy.bind(config).reset(seed=seed)
    gamma = config.shaping_gamma
    sums = {t: np.zeros(num_envs) for t in REWARD_TERMS}
    discounted = {t: np.zeros(num_envs) for t in REWARD_TERMS}
    reward, done, weight = np.zeros(num_envs), np.zeros(num_envs, bool), 1.0
    steps = np.zeros(num_envs, int)
    while not done.all():
        result = batch.step(policy(obs))
        obs = result.obs
        terms = batch.reward_terms
        np.testing.assert_allclose(sum(terms.values()), result.reward, atol=1e-12)
        for name, values in terms.items():
            sums[name] += np.where(done, 0.0, values)
            discounted[name] += np.where(done, 0.0, weight * values)
        reward += np.where(done, 0.0, result.reward)
        steps += ~done
        weight *= gamma
        ended = (result.terminated | result.truncated) & ~done
        formation["end"] = np.where(ended, _formation(batch), formation["end"])
        done |= ended
    return sums, discounted, reward, steps, formation, batch


V2_FORM = dict(shaping_gamma=0.97, shaping_potential="absorbing")
ALL_TERMS = dict(capture_reward=1.0, encounter_reward=0.5, station_cost=0.3,
                 certificate_shaping=1.0, formation_shaping=2.0)


def test_v2_shaping_telescopes_to_minus_the_start_potential_whatever_happens():
    """Σ_t γ^t (γΦ_{t+1} − Φ_t) = γ^T Φ_T − Φ_0 with Φ_T = 0 at the end: the certificate term's
    discounted sum is −Φ_0 = 0 (no intruder in the game at the start), the formation term's
    −Φ_f(s_0), in captured and missed episodes alike."""
    config = GuardiansConfig.from_nondimensional(0.9, 0.5, 10, **SHORT, **ALL_TERMS, **V2_FORM)
    sums, discounted, _, steps, formation, batch = _returns(config, RandomSwarming(k_r=0.2))
    captured = batch.metrics()["captured"][:, 0]
    assert captured.any() and not captured.all() and steps.max() < config.max_steps
    np.testing.assert_allclose(discounted["certificate"], 0.0, atol=1e-9)
    np.testing.assert_allclose(discounted["formation"], -2.0 * formation["start"], atol=1e-9)
    assert (formation["start"] < 0).all() and (sums["certificate"] != 0).any()


def test_v1_shaping_telescopes_to_the_potentials_difference():
    """Version 1's form (γ = 1, "escape"): the certificate term sums to 10 per capture, the
    formation term to Φ_f(s_T) − Φ_f(s_0); the event terms count the events."""
    config = GuardiansConfig.from_nondimensional(0.9, 0.5, 10, **SHORT, **ALL_TERMS)
    sums, _, reward, _, formation, batch = _returns(config, RandomSwarming(k_r=0.2))
    records = batch.metrics()
    captured = records["captured"][:, 0]
    assert captured.any() and not captured.all()
    np.testing.assert_allclose(sums["certificate"], 10.0 * captured, atol=1e-9)
    np.testing.assert_allclose(sums["formation"], 2.0 * (formation["end"] - formation["start"]),
                               atol=1e-9)
    np.testing.assert_array_equal(sums["capture"], captured * 1.0)
    np.testing.assert_array_equal(sums["encounter"], 0.5 * records["encounter"][:, 0])
    assert (sums["station"] < 0).all()
    np.testing.assert_allclose(sum(sums.values()), reward, atol=1e-9)


def test_v1_reward_is_unchanged_by_the_new_terms_being_off():
    """The v1 task's rewards equal the sum of its three terms of old, step by step."""
    with pytest.warns(DeprecationWarning):
        config = get_task("guardians-gamma0.9-v1").with_config(**SHORT).config
    sums, _, reward, *_ = _returns(config, VelocityAlignment(), num_envs=8)
    assert not sums["formation"].any()
    np.testing.assert_allclose(sums["capture"] + sums["encounter"] + sums["station"]
                               + sums["certificate"], reward, atol=1e-9)


def test_shaping_fields_are_validated_naming_them():
    for bad in (0.0, 1.5, -0.1):
        with pytest.raises(ValueError, match=rf"shaping_gamma={bad!r} must be in \(0, 1\]"):
            GuardiansConfig(shaping_gamma=bad)
    with pytest.raises(ValueError, match="shaping_potential='zero' must be one of"):
        GuardiansConfig(shaping_potential="zero")
    with pytest.raises(ValueError, match="formation_shaping"):
        GuardiansConfig(formation_shaping=-1.0)
    with pytest.raises(ValueError, match="observe_in_flight"):
        GuardiansConfig(observe_in_flight=1)


# ------------------------------------------------------------------------------- tasks
GUARDIAN_TASKS = [name for name, task in TASKS.items() if task.family in ("guardians", "game")]


def test_the_guardian_tasks_and_the_game_are_version_2_with_the_v2_terms():
    assert len(GUARDIAN_TASKS) == 7
    for name in GUARDIAN_TASKS:
        task = TASKS[name]
        assert task.version == 2 and task.action_repeat == 1
        for key, value in GUARDIAN_REWARD.items():
            assert getattr(task.config, key) == value, (name, key)
        assert task.config.observe_in_flight == ("latency" in name)
        assert task.config.in_flight_steps == (17 if "latency" in name else 0)
        data = json.loads(json.dumps(task.to_dict(), default=str))
        assert data["id"] == f"{name}-v2" and data["action_repeat"] == 1
        assert data["config"]["shaping_potential"] == "absorbing"


def test_v1_ids_load_the_superseded_tasks_with_a_deprecation_warning():
    for name in GUARDIAN_TASKS:
        with pytest.warns(DeprecationWarning, match=rf"superseded by {name}-v2.*not comparable"):
            old = get_task(f"{name}-v1")
        assert old is SUPERSEDED[f"{name}-v1"] and old.version == 1
        assert old.action_repeat == (10 if "latency" in name else 5)
        for key, value in GUARDIAN_REWARD_V1.items():
            assert getattr(old.config, key) == value
        assert not old.config.observe_in_flight and old.config.shaping_potential == "escape"
        assert old.to_dict()["id"] == f"{name}-v1"
        with pytest.raises(ValueError, match=rf"stale version.*{name}-v2.*perceived.*v2 put"):
            get_task(f"{name}-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert get_task("guardians-gamma0.9-v2") is TASKS["guardians-gamma0.9"]
    assert 2 in STALE_REASONS


def test_the_v2_tasks_read_the_tuned_specs_of_v1_whose_dynamics_they_share():
    for name in GUARDIAN_TASKS:
        v1, v2 = SUPERSEDED[f"{name}-v1"], TASKS[name]
        assert same_dynamics(v1, v2)
        assert tuned_entries(v2.id) and tuned_entries(v2.id) == tuned_entries(v1.id)
        assert v2.side().baselines == v1.side().baselines
    # Another dynamics is another problem: no migration.
    other = dataclasses.replace(TASKS["guardians-gamma0.9"],
                                config=dataclasses.replace(TASKS["guardians-gamma0.9"].config,
                                                           rho_p=0.4))
    assert not same_dynamics(SUPERSEDED["guardians-gamma0.9-v1"], other)
    assert not same_dynamics(TASKS["guardians-gamma0.9"], TASKS["guardians-gamma0.5"])
    assert tuned_baselines("guardians-gamma0.9-v7") == ()


def test_a_tuned_file_written_for_v2_serves_v1_too(tmp_path):
    path = tmp_path / "tuned.json"
    entry = {"spec": "Orbiting:r_min=0.1", "strategy": "Orbiting", "team": "guardians"}
    path.write_text(json.dumps({"tasks": {"guardians-latency": {
        "id": "guardians-latency-v2", "baselines": [entry]}}}))
    assert tuned_baselines("guardians-latency-v2", path) == ("Orbiting:r_min=0.1",)
    assert tuned_baselines("guardians-latency-v1", path) == ("Orbiting:r_min=0.1",)
    assert tuned_baselines("guardians-gamma0.9-v2", path) == ()


# ------------------------------------------------------------------------------- holding
class Counter:
    """Acts with the number of calls so far (and counts them)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, obs):
        self.calls += 1
        return np.full(obs.shape[:-1] + (2,), float(self.calls))


def test_held_policy_samples_every_n_calls_and_runs_the_law_every_step():
    inner = Counter()
    held = HeldPolicy(inner, 3).reset(seed=0)
    seen = [held(np.zeros((2, 4, 5)))[0, 0, 0] for _ in range(7)]
    assert seen == [1, 1, 1, 4, 4, 4, 7] and inner.calls == 7
    held.reset()
    assert held(np.zeros((2, 4, 5)))[0, 0, 0] == 8  # a new episode decides at once
    noisy = [HeldPolicy(Counter(), 2, noise=0.5).reset(seed=3) for _ in range(2)]
    a, b = ([p(np.zeros((1, 5))) for _ in range(4)] for p in noisy)
    np.testing.assert_array_equal(a, b)  # seeded noise
    np.testing.assert_array_equal(a[0], a[1])  # held with its noise
    with pytest.raises(ValueError, match="hold"):
        HeldPolicy(inner, 0)


def test_largest_free_hold_stops_at_the_first_costly_hold():
    def row(hold, p, spec="A"):
        return {"task": "t", "policy": spec, "noise": 0.0, "hold": hold,
                "score": {"estimate": p}}

    rows = [row(1, 1.0), row(2, 0.995), row(3, 0.98), row(5, 0.999),
            row(1, 0.5, "B"), row(2, 0.5, "B"), row(3, 0.5, "B"), row(5, 0.5, "B")]
    assert largest_free_hold(rows) == 2
    assert largest_free_hold([r for r in rows if r["policy"] == "B"]) == 5


# ------------------------------------------------------------------------------- ranking
def test_the_terms_returns_add_up_to_each_versions_own_return():
    """reward_ranking sums each term at unit weight; weighted by a version's reward they give
    the return that version's own environment pays, episode for episode (on average here)."""
    from mozzie_eval.benchmark.reward_ranking import term_returns, version_return
    from mozzie_eval.common.sweep import chunk_policy_seed, prepare_policy

    task = TASKS["guardians-gamma0.9"].with_config(**SHORT)
    row = term_returns(task, "VelocityAlignment", episodes=8)
    for weights in (GUARDIAN_REWARD_V1, GUARDIAN_REWARD):
        config = dataclasses.replace(task.config, **weights)
        batch = GuardiansBatch(config, 8)
        obs = batch.reset(seed=task.seed)
        policy = prepare_policy(VelocityAlignment(), config, chunk_policy_seed(task.seed, 0))
        total, done = np.zeros(8), np.zeros(8, bool)
        while not done.all():
            result = batch.step(policy(obs))
            obs = result.obs
            total += np.where(done, 0.0, result.reward)
            done |= result.terminated | result.truncated
        assert version_return(row, weights) == pytest.approx(total.mean(), abs=1e-9)
    assert row["p_cap"] > 0
    assert row["means"]["v1/certificate"] == pytest.approx(10 * row["p_cap"])
    assert row["means"]["v2/certificate/discounted"] == pytest.approx(0.0, abs=1e-12)
