"""The guardians environment: API conformance, equivalence, perception, channel, bad input."""

import dataclasses
import re

import numpy as np
import pettingzoo
import pytest

from mozzie_envs import guardians_v1
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig, layout

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}
CONFIGS = [
    SHORT,
    {**SHORT, "alert": True, "alert_drop": 0.2, "alert_delay": 2, "phi1": 150, "phi2": 90},
    {**SHORT, "capture": "hold", "latency": 0.06, "k_neighbors": 3, "n_intruders": 2},
    {**SHORT, "full_observation": True, "accel_bias": 0.3, "n_guardians": 4},
]


@pytest.mark.parametrize("module", ["guardians", "guardians_vs_intruders"])
def test_stale_v0_raises_deprecated_env(module):
    import importlib

    from pettingzoo.utils.deprecated_module import DeprecatedEnv
    stale = importlib.import_module(f"mozzie_envs.{module}_v0")
    for make in (stale.env, stale.parallel_env, stale.raw_env):
        with pytest.raises(DeprecatedEnv, match=f"{module}_v1"):
            make()
    for kind in ("parallel", "aec"):
        with pytest.raises(DeprecatedEnv, match=f"mozzie/{module}-v1"):
            pettingzoo.make(kind, f"mozzie/{module}-v0")


def test_registry_and_agents():
    env = pettingzoo.make("parallel", "mozzie/guardians-v1", n_guardians=4)
    assert env.possible_agents == [f"guardian_{i}" for i in range(4)]
    assert isinstance(pettingzoo.make("aec", "mozzie/guardians-v1"), pettingzoo.AECEnv)
    assert env.action_space("guardian_0").shape == (2,)
    alert = guardians_v1.parallel_env(alert=True, k_neighbors=5)
    assert alert.action_space("guardian_0").shape == (3,)
    assert alert.observation_space("guardian_0").shape == (4 + 7 * 5,)


def _random_actions(steps, B, NP, A, seed=0):
    return np.random.default_rng(seed).uniform(-1.3, 1.3, size=(steps, B, NP, A))


@pytest.mark.parametrize("kwargs", [CONFIGS[1], CONFIGS[2]])
def test_batch_equals_single_environments(kwargs):
    cfg = GuardiansConfig(**kwargs)
    B, steps = 3, 150
    batch = GuardiansBatch(cfg, B)
    batch.reset(seed=11)
    singles = [GuardiansBatch(cfg, 1) for _ in range(B)]
    for b, env in enumerate(singles):
        env.reset(seed=11 + b)
    actions = _random_actions(steps, B, cfg.n_guardians, batch.act_size)
    for k in range(steps):
        res = batch.step(actions[k])
        for b, env in enumerate(singles):
            one = env.step(actions[k, b:b + 1])
            np.testing.assert_array_equal(res.obs[b], one.obs[0])
            assert res.reward[b] == one.reward[0] and res.terminated[b] == one.terminated[0]
    for name, values in batch.metrics().items():
        np.testing.assert_array_equal(values, np.concatenate([e.metrics()[name] for e in singles]))


def test_config_reports_nondimensional_parameters():
    cfg = GuardiansConfig()
    assert cfg.gamma == pytest.approx(0.9) and cfg.alpha == pytest.approx(0.5)  # Table 5.2
    nd = GuardiansConfig.from_nondimensional(0.5, 0.3, n_guardians=7)
    assert nd.gamma == pytest.approx(0.5) and nd.alpha == pytest.approx(0.3)
    # §5.3.3: Γ through v_T, the guardians of Table 5.1 kept
    assert nd.n_guardians == 7 and nd.rho_s == 1.0 and nd.accel_limit == 2.7
    assert nd.intruder_speed == pytest.approx((2 * 2.7 * 1.3 / 0.5) ** 0.5)
    half = GuardiansConfig.from_nondimensional(0.5, 0.5)
    assert half.intruder_speed == pytest.approx(4.02, abs=0.005)  # √16.2, not ū_P = 1.5
    assert GuardiansConfig.from_nondimensional(0.9, 0.5).intruder_speed == pytest.approx(3.0)
    with pytest.raises(ValueError, match="intruder_speed=2.0 must not be given"):
        GuardiansConfig.from_nondimensional(0.9, 0.5, intruder_speed=2.0)
    lat = GuardiansConfig(latency=0.17, dt=0.01)
    assert lat.gamma_prime == pytest.approx(0.9 - 2 * 2.7 * 0.17 / 3.0)  # (5.28)
    assert lat.effective_latency == pytest.approx(0.17) and lat.delay == 17
    with pytest.raises(ValueError, match=r"latency=0.17 must be a whole number of steps"):
        GuardiansConfig(latency=0.17)  # dt = 0.02: 8.5 steps


def _one_guardian(**kwargs):
    """A single guardian at rest at O, intruder from ψ = 0 through O."""
    base = dict(n_guardians=1, guardian_init={"positions": [[0.0, 0.0]]}, intruder_azimuth=0.0,
                **SHORT)
    base.update(kwargs)
    return GuardiansConfig(**base)


def test_intruder_flies_straight_through_O_at_its_arrival_time():
    cfg = _one_guardian(intruder_offset=0.4, arrival_spread=0.0)
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    NP = cfg.n_guardians
    closest = (np.inf, None)
    while batch.time[0] < cfg.warmup + 0.5:
        batch.step(np.zeros((1, 1, 2)))
        r = np.linalg.norm(batch.pos[0, NP])
        if r < closest[0]:
            closest = (r, batch.time[0])
        np.testing.assert_allclose(np.linalg.norm(batch.vel[0, NP]),
                                   3.0 if batch.present[0, 0] else 0.0)
    assert closest[0] == pytest.approx(0.4, abs=0.03)
    assert closest[1] == pytest.approx(cfg.warmup, abs=cfg.dt)


def test_perception_lock_and_recognition_follow_A2_A3():
    """The intruder is perceived within ρ_s as a non-member of the swarm (flag ½), recognised
    within ρ_p (flag 1), kept while within ρ_s."""
    cfg = _one_guardian(intruder_offset=0.3, arrival_spread=0.0)
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    seen = []
    while not batch.metrics()["gone"][0, 0] and batch.time[0] < 10:
        obs = batch.step(np.zeros((1, 1, 2))).obs
        view = layout.unpack(obs[0, 0])
        d = batch.dist[0, 0, 1]
        seen.append((d, view.mask[0], view.intruder[0], batch.time[0] - cfg.warmup))
        if view.mask[0]:
            np.testing.assert_allclose(view.rel_pos[0], batch.pos[0, 1] - batch.pos[0, 0])
    seen = np.array(seen)
    approaching = seen[:, 3] < 0
    np.testing.assert_array_equal(seen[:, 1], seen[:, 0] <= 1.0)  # perceived within ρ_s
    # Approaching: unrecognised until within ρ_p; leaving: recognised while within ρ_s.
    perceived = approaching & (seen[:, 0] >= 0.5) & (seen[:, 0] <= 1.0)
    assert perceived.any() and np.all(seen[perceived, 2] == layout.PERCEIVED_INTRUDER)
    assert np.all(seen[approaching & (seen[:, 0] < 0.5), 2] == layout.RECOGNISED_INTRUDER)
    leaving = ~approaching & (seen[:, 0] <= 1.0)
    assert np.all(seen[leaving, 2] == 1.0) and not np.any(seen[seen[:, 0] > 1.0, 2])


def test_energy_capture_certificate_and_hold_capture():
    # A guardian moving with the intruder, right beside it: V < ½ρ_s² as soon as it is locked.
    fast = {"positions": [[0.0, 0.2]], "velocities": [[-3.0, 0.0]]}
    for capture in ("energy", "hold"):
        cfg = _one_guardian(guardian_init=fast, arrival_spread=0.0, warmup=1.0,
                            intruder_distance=3.0 - 1e-9, capture=capture, hold_time=0.5)
        # Start the guardian where the intruder will be when it appears, moving with it.
        start = 3.0 - 1e-9
        cfg = dataclasses.replace(cfg, guardian_init={"positions": [[start, 0.2]],
                                                      "velocities": [[-3.0, 0.0]]},
                                  warmup=start / 3.0)
        batch = GuardiansBatch(cfg, 1)
        batch.reset(seed=0)
        rewards = []
        while True:
            res = batch.step(np.zeros((1, 1, 2)))
            rewards.append(res.reward[0])
            if res.terminated[0] or res.truncated[0]:
                break
        m = batch.metrics()
        assert res.terminated[0] and m["captured"][0, 0] and m["capturer"][0, 0] == 0
        # "hold" is confirmed after hold_time but dated at the start of the hold (Def. 5.1).
        assert m["capture_time"][0, 0] == pytest.approx(cfg.dt, abs=cfg.dt + 1e-9)
        confirmed = cfg.dt if capture == "energy" else 0.5
        assert batch.time[0] == pytest.approx(confirmed, abs=cfg.dt + 1e-9)
        assert sum(rewards) == 1.0
        assert m["encounter"][0, 0] and m["aligned"][0, 0]
        assert m["encounter_speed"][0, 0] == pytest.approx(0.0, abs=1e-9)


def test_missed_intruder_leaves_and_ends_the_episode():
    cfg = _one_guardian(intruder_offset=2.0, arrival_spread=0.0)
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    while True:
        res = batch.step(np.zeros((1, 1, 2)))
        if res.terminated[0] or res.truncated[0]:
            break
    m = batch.metrics()
    assert res.terminated[0] and m["gone"][0, 0] and not m["captured"][0, 0]
    assert not m["encounter"][0, 0] and np.isnan(m["encounter_speed"][0, 0])
    # It leaves the area (3 m from O) √(3² − 2²) m of travel after its closest approach.
    assert batch.time[0] == pytest.approx(cfg.warmup + np.sqrt(5) / 3, abs=2 * cfg.dt)


def _pair(**kwargs):
    """Two guardians 0.8 m apart on the x axis, both moving along +x (so cones can pass)."""
    init = {"positions": [[0.0, 0.0], [0.8, 0.0]], "velocities": [[1.0, 0.0], [1.0, 0.0]]}
    return GuardiansConfig(n_guardians=2, guardian_init=init, alert=True, **SHORT, **kwargs)


def _alert_seen(cfg, steps=1, sender_bit=1.0):
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    seen = []
    for _ in range(steps):
        action = np.zeros((1, 2, 3))
        action[0, 0, 2] = sender_bit
        action[0, 1, 2] = -1.0
        view = layout.unpack(batch.step(action).obs[0, 1])
        seen.append(view.alert[0])
    return np.array(seen)


def test_alert_channel_range_delay_cones_and_drops():
    assert _alert_seen(_pair())[0] == 1.0
    assert _alert_seen(_pair(), sender_bit=-1.0)[0] == 0.0
    assert _alert_seen(_pair(alert_range=0.5))[0] == 0.0
    np.testing.assert_array_equal(_alert_seen(_pair(alert_delay=3), steps=5), [0, 0, 0, 1, 1])
    # Sender 0 moves toward receiver 1 (v̂·r̂ = 1) and both move alike: every cone passes...
    assert _alert_seen(_pair(phi1=30, phi2=30))[0] == 1.0
    # ...but a receiver behind the sender is outside a narrow sender cone (5.29).
    behind = {"positions": [[0.0, 0.0], [0.8, 0.0]], "velocities": [[-1.0, 0.0], [-1.0, 0.0]]}
    assert _alert_seen(dataclasses.replace(_pair(phi1=90), guardian_init=behind))[0] == 0.0
    crossing = {"positions": [[0.0, 0.0], [0.8, 0.0]], "velocities": [[1.0, 0.0], [0.0, 1.0]]}
    assert _alert_seen(dataclasses.replace(_pair(phi2=60), guardian_init=crossing))[0] == 0.0
    assert _alert_seen(dataclasses.replace(_pair(phi2=120), guardian_init=crossing))[0] == 1.0
    drop_rate = 1 - _alert_seen(_pair(alert_drop=0.3), steps=400).mean()
    assert drop_rate == pytest.approx(0.3, abs=0.07)


def test_latency_and_bias_reach_the_dynamics():
    init = {"positions": [[0.0, 0.0]], "velocities": [[0.0, 0.0]]}
    cfg = _one_guardian(guardian_init=init, latency=0.1, accel_bias=[[0.0, 0.5]])
    assert cfg.delay == 5
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    vel = []
    for _ in range(8):
        batch.step(np.array([[[1.0, 0.0]]]))  # full ū_P along x
        vel.append(batch.vel[0, 0].copy())
    vel = np.array(vel)
    np.testing.assert_allclose(vel[:5, 0], 0.0)  # nothing applied before d steps
    np.testing.assert_allclose(vel[5:, 0], 2.7 * cfg.dt * np.arange(1, 4))
    np.testing.assert_allclose(vel[:, 1], 0.5 * cfg.dt * np.arange(1, 9))  # the bias


def test_actions_are_saturated_keeping_direction():
    cfg = _one_guardian(guardian_init={"positions": [[0.0, 0.0]]})
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    batch.step(np.array([[[3.0, 3.0]]]))  # clipped to [1, 1], norm √2·ū_P → saturated (5.19)
    np.testing.assert_allclose(batch.vel[0, 0], 2.7 * cfg.dt * np.array([1, 1]) / np.sqrt(2))


def test_observation_slots_are_sorted_masked_and_full_observation_sees_all():
    cfg = GuardiansConfig(**SHORT, k_neighbors=12)
    batch = GuardiansBatch(cfg, 2)
    obs = batch.reset(seed=0)
    view = layout.unpack(obs)
    d = np.linalg.norm(view.rel_pos, axis=-1)
    assert np.all(np.diff(np.where(view.mask > 0, d, 1e9), axis=-1) >= 0)  # filled slots first
    assert np.all(d[view.mask > 0] <= 1.0) and np.all(view.rel_pos[view.mask == 0] == 0)
    full = GuardiansBatch(dataclasses.replace(cfg, full_observation=True), 2)
    fview = layout.unpack(full.reset(seed=0))
    assert fview.mask.sum(-1).min() == 9  # every other guardian (the intruder not yet present)


def test_docstring_documents_every_parameter():
    doc = guardians_v1.__doc__
    for name in GuardiansConfig.field_names():
        assert re.search(rf"^\s+{name}\s", doc, re.MULTILINE), name


def test_rgb_rendering_and_final_info():
    env = guardians_v1.parallel_env(render_mode="rgb_array", **SHORT)
    env.reset(seed=0)
    frames = 0
    while env.agents:
        *_, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        if env.agents and env._batch.steps[0] % 50 == 0:
            frame = env.render()
            assert frame.shape == (560, 560, 3) and frame.dtype == np.uint8 and frame.std() > 0
            frames += 1
    assert frames > 0
    final = infos["guardian_0"]
    assert set(final) >= {"captured", "capture_time", "capturer", "encounter",
                          "encounter_speed", "aligned", "v0", "J_I", "J_G"}
    assert final["captured"].shape == (1,)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, name", [
    ({"rho_p": 1.5}, "rho_p"), ({"n_guardians": 0}, "n_guardians"),
    ({"k_neighbors": -1}, "k_neighbors"), ({"dt": 0}, "dt"), ({"latency": -1}, "latency"),
    ({"capture": "touch"}, "capture"), ({"alert_drop": 1.5}, "alert_drop"),
    ({"phi1": 0}, "phi1"), ({"accel_bias": [[1, 2]]}, "accel_bias"),
    ({"guardian_init": {"positions": [[0, 0]]}}, "guardian_init"),
    ({"warmup": 1.0}, "warmup"), ({"intruder_speed": float("inf")}, "intruder_speed"),
    ({"n_guardians": 2.5}, "n_guardians"), ({"speed": 3}, "speed"),
])
def test_invalid_configuration_raises_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        guardians_v1.parallel_env(**kwargs)


def test_rho_p_error_names_both_ranges():
    with pytest.raises(ValueError, match=r"rho_p=0.7 must not exceed rho_s=0.5"):
        GuardiansConfig(rho_s=0.5, rho_p=0.7)
    with pytest.raises(ValueError, match="alpha"):
        GuardiansConfig.from_nondimensional(0.9, 1.5)


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.zeros(3), "up"])
def test_bad_actions_raise_naming_the_agent(bad):
    env = guardians_v1.parallel_env(**SHORT)
    env.reset(seed=0)
    actions = {a: np.zeros(2) for a in env.agents}
    actions["guardian_3"] = bad
    with pytest.raises(ValueError, match="'guardian_3'"):
        env.step(actions)


def test_step_before_reset_and_missing_actions():
    env = guardians_v1.parallel_env(**SHORT)
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="guardian_0"):
        env.step({})
    with pytest.raises(RuntimeError, match="reset"):
        GuardiansBatch(GuardiansConfig(), 1).step(np.zeros((1, 10, 2)))


def test_p_align_counts_any_guardians_own_close_encounter():
    """§5.3.1: a later guardian meeting the intruder with ‖v_T/i‖ ≤ v0 makes it aligned."""
    # The intruder (from ψ = 0, at x = 9 − 3t) first meets guardian 0, at rest on its path;
    # then it catches up with guardian 1, flying the same way at 2.5 m/s (‖v_T/i‖ = 0.5 ≤ v0).
    init = {"positions": [[2.0, 0.0], [7.3, 0.3]], "velocities": [[0.0, 0.0], [-2.5, 0.0]]}
    cfg = GuardiansConfig(n_guardians=2, guardian_init=init, intruder_azimuth=0.0,
                          capture="hold", hold_time=100.0, **{**SHORT, "arrival_spread": 0.0})
    batch = GuardiansBatch(cfg, 1)
    batch.reset(seed=0)
    while batch.time[0] < 2.4:
        batch.step(np.zeros((1, 2, 2)))
    m = batch.metrics()
    assert m["encounter"][0, 0] and m["encounter_speed"][0, 0] == pytest.approx(3.0)
    assert m["encounters"][0, 0] == 1 and not m["aligned"][0, 0]
    while batch.time[0] < 3.0:
        batch.step(np.zeros((1, 2, 2)))
    m = batch.metrics()
    assert m["encounters"][0, 0] == 2 and m["aligned"][0, 0]
    assert m["encounter_speed"][0, 0] == pytest.approx(3.0)  # still the first encounter's
