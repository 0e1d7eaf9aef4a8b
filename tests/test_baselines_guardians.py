"""Tests of the Chapter 5 guardian strategies (baselines/guardians.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mozzie_baselines.guardians import (
    GUARDIAN_POLICIES,
    SPEED_MAXIMISING_W,
    Circling,
    DisturbanceObserver,
    Elongated,
    GuardianPolicy,
    Orbiting,
    RandomSwarming,
    Static,
    VelocityAlignment,
    speed_maximising_w,
)
from mozzie_envs import analysis
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig
from mozzie_envs.guardians.layout import pack, unpack

CONFIG = GuardiansConfig()
ALERT_CONFIG = GuardiansConfig(alert=True)
#: Intruder far away for the first ~17 s: the swarming motion can settle undisturbed; the
#: guardians start on the ring of radius ρ_p (Fig. 5.1), where the orbit laws converge in 4 s.
QUIET = GuardiansConfig(warmup=25.0, initial_layout="ring")


def all_policies() -> dict[str, GuardianPolicy]:
    """Every registered strategy with its defaults, plus the observer around two of them."""
    out = {name: cls() for name, cls in GUARDIAN_POLICIES.items()}
    out["DisturbanceObserver(Static)"] = DisturbanceObserver(Static())
    out["DisturbanceObserver(RandomSwarming)"] = DisturbanceObserver(RandomSwarming())
    return out


def config_for(name: str, config: GuardiansConfig = CONFIG) -> GuardiansConfig:
    """``config``, with the alert channel on for the strategy that needs it."""
    return dataclasses.replace(config, alert=True) if name == "VelocityAlignment" else config


def synthetic_obs(rng: np.random.Generator, lead: tuple[int, ...], k: int = 6,
                  flags: np.ndarray | None = None, scale: float = 1.0) -> np.ndarray:
    """Random observations (*lead, 4 + 7k): every slot filled, within ρ_s, unordered."""
    own_pos = scale * rng.uniform(-1.0, 1.0, lead + (2,))
    own_vel = scale * rng.uniform(-2.0, 2.0, lead + (2,))
    rel_pos = rng.uniform(-0.7, 0.7, lead + (k, 2))
    rel_vel = rng.uniform(-3.0, 3.0, lead + (k, 2))
    alert = np.zeros(lead + (k,))
    intruder = np.zeros(lead + (k,)) if flags is None else flags.astype(float)
    mask = np.ones(lead + (k,))
    return pack(own_pos, own_vel, rel_pos, rel_vel, alert, intruder, mask)


def run_batch(policy: GuardianPolicy, config: GuardiansConfig, steps: int | None = None,
              num_envs: int = 4, seed: int = 1):
    """Run a batch to its end (or ``steps``); returns (batch, own states per step (T, B, N, 4))."""
    policy.bind(config).reset(seed=0)
    batch = GuardiansBatch(config, num_envs)
    obs = batch.reset(seed=seed)
    trace = [obs[..., :4].copy()]
    done = np.zeros(num_envs, bool)
    for _ in range(config.max_steps if steps is None else steps):
        actions = policy(obs)
        assert actions.shape == obs.shape[:-1] + (3 if config.alert else 2,)
        assert np.all(np.abs(actions) <= 1.0 + 1e-12)
        assert np.all(np.linalg.norm(actions[..., :2], axis=-1) <= 1.0 + 1e-12)
        res = batch.step(actions)
        obs = res.obs
        trace.append(obs[..., :4].copy())
        done |= res.terminated | res.truncated
        if steps is None and done.all():
            break
    return batch, np.array(trace)


# ------------------------------------------------------------------------- interface basics
def test_registry_and_bind():
    assert set(GUARDIAN_POLICIES) == {"Static", "Orbiting", "Circling", "RandomSwarming",
                                      "Elongated", "VelocityAlignment", "Planner"}
    for name, policy in all_policies().items():
        assert policy.bind(config_for(name)) is policy
        assert policy.c == pytest.approx(CONFIG.certificate_gain)
        assert policy.b**2 > 4 * policy.c  # over-damped (§5.2.2)
    custom = Static(c=1.0, b=3.0).bind(dataclasses.replace(CONFIG, capture_gain=2.0))
    assert (custom.c, custom.b) == (1.0, 3.0)
    assert Static().bind(dataclasses.replace(CONFIG, capture_gain=2.0)).c == 2.0


def test_unbound_policy_raises():
    with pytest.raises(RuntimeError, match="bind"):
        Static()(np.zeros(4 + 7 * 2))


def test_shape_change_needs_reset():
    policy = Circling().bind(CONFIG)
    obs = synthetic_obs(np.random.default_rng(0), (3, 4))
    policy(obs)
    with pytest.raises(ValueError, match="reset"):
        policy(obs[0])
    policy.reset()
    assert policy(obs[0]).shape == (4, 2)


@pytest.mark.parametrize("name", sorted(all_policies()))
def test_actions_bounded_with_alert_entry(name):
    rng = np.random.default_rng(1)
    flags = rng.random((5, 7, 6)) < 0.1
    for config in {config_for(name), ALERT_CONFIG}:
        policy = all_policies()[name].bind(config)
        policy.reset(seed=0)
        for scale in (1.0, 20.0, 1.0):  # far away and fast as well
            obs = synthetic_obs(rng, (5, 7), flags=flags, scale=scale)
            actions = policy(obs)
            assert actions.shape == (5, 7, 3 if config.alert else 2)
            assert np.all(np.isfinite(actions))
            assert np.all(np.linalg.norm(actions[..., :2], axis=-1) <= 1.0 + 1e-12)
            if config.alert:
                assert set(np.unique(actions[..., 2])) <= {-1.0, 1.0}
                # pursuing guardians are alerted (§5.3.5)
                assert np.all(actions[..., 2][flags.any(-1)] == 1.0)


@pytest.mark.parametrize("name", sorted(all_policies()))
def test_leading_shapes(name):
    rng = np.random.default_rng(2)
    obs = synthetic_obs(rng, (3, 4))
    config = config_for(name)
    policy = all_policies()[name].bind(config)
    policy.reset(seed=5)
    batched = policy(obs)
    a = 3 if config.alert else 2
    assert batched.shape == (3, 4, a)
    policy.reset(seed=5)
    assert policy(obs[1]).shape == (4, a)
    policy.reset(seed=5)
    assert policy(obs[1, 2]).shape == (a,)
    if name in ("Static", "Orbiting", "Circling", "DisturbanceObserver(Static)"):  # no RNG
        policy.reset()
        np.testing.assert_allclose(policy(obs[1]), batched[1], atol=1e-12)


# ------------------------------------------------------------------------------ pursuit switch
#: The switching (5.9) is the bio-inspired strategies' own: the Planner (a model-based reference)
#: plans on its first sight of an intruder, recognised or not.
@pytest.mark.parametrize("name", sorted(set(all_policies()) - {"Planner"}))
def test_pursuit_switch_iff_flagged(name):
    rng = np.random.default_rng(3)
    lead, k = (40,), 6
    flags = np.zeros(lead + (k,), bool)
    flags[:20, 2] = True
    flags[10:20, 4] = True  # two flagged slots: the nearer one is pursued
    obs = synthetic_obs(rng, lead, k=k, flags=flags)
    policy = all_policies()[name].bind(config_for(name))
    policy.reset(seed=0)
    actions = policy(obs)[..., :2]
    view = unpack(obs)
    dist = np.linalg.norm(view.rel_pos, axis=-1)
    target = np.where(dist[:, 2] <= np.where(flags[:, 4], dist[:, 4], np.inf), 2, 4)
    rows = np.arange(lead[0])
    force = analysis.pursuit_force(view.rel_pos[rows, target], view.rel_vel[rows, target],
                                   policy.c, policy.b, CONFIG.accel_limit)
    expected = force / CONFIG.accel_limit  # (the observer's first call has d̂ = 0)
    np.testing.assert_allclose(actions[:20], expected[:20], atol=1e-12)
    assert not np.any(np.all(np.isclose(actions[20:], expected[20:], atol=1e-9), axis=-1))


def test_flag_without_mask_is_ignored():
    rng = np.random.default_rng(4)
    obs = synthetic_obs(rng, (8,), k=3)
    view = unpack(obs)
    view.intruder[:, 1] = 1.0
    view.mask[:, 1] = 0.0
    policy = Circling().bind(CONFIG)
    locked, _, _ = policy.target(view)
    assert not locked.any()


def test_pursuit_saturation_and_beta():
    """Far from the target with a large relative speed β < 1 and ‖F‖ = ū_P (5.4)–(5.5)."""
    policy = Static().bind(CONFIG)
    obs = pack(np.zeros(2), np.zeros(2), np.array([[0.4, 0.0]]), np.array([[0.0, 3.0]]),
               np.zeros(1), np.ones(1), np.ones(1))
    action = policy(obs)
    assert np.linalg.norm(action) == pytest.approx(1.0)
    beta = analysis.beta_star(np.array([0.4, 0.0]), np.array([0.0, 3.0]), policy.c, policy.b,
                              CONFIG.accel_limit)
    assert 0 < beta < 1
    np.testing.assert_allclose(action * CONFIG.accel_limit,
                               policy.c * np.array([0.4, 0.0]) + beta * policy.b * np.array([0, 3]))


def test_prop_5_2_certificate_nonincreasing():
    """V = ½‖r‖² + ‖v‖²/(2c) never increases under (5.5) against a constant-velocity target."""
    rng = np.random.default_rng(5)
    m, dt, steps = 300, 1e-3, 2000
    for c_scale in (1.0, 0.5):
        config = GuardiansConfig(dt=dt, capture_gain=c_scale * CONFIG.accel_limit / CONFIG.rho_s)
        policy = Static().bind(config)  # pursuing the whole time
        c, u = policy.c, config.accel_limit
        # relative states within ρ_s whose certificate keeps ‖c r‖ ≤ ū_P (5.3) for all time
        bound = 0.5 * min(config.rho_s, u / c) ** 2
        angle = rng.uniform(0, 2 * np.pi, (m, 2))
        radius = config.rho_s * np.sqrt(rng.random(m))
        r = radius[:, None] * np.stack([np.cos(angle[:, 0]), np.sin(angle[:, 0])], -1)
        room = np.sqrt(np.maximum(2 * c * (bound - 0.5 * radius**2), 0.0)) * rng.random(m)
        v = room[:, None] * np.stack([np.cos(angle[:, 1]), np.sin(angle[:, 1])], -1)
        keep = 0.5 * radius**2 + room**2 / (2 * c) < bound
        r, v = r[keep], v[keep]
        own_vel = rng.uniform(-2, 2, r.shape)
        one = np.ones((len(r), 1))
        values = []
        for _ in range(steps):
            obs = pack(np.zeros_like(r), own_vel, r[:, None], v[:, None], 0 * one, one, one)
            a_p = policy(obs) * u
            values.append(analysis.capture_certificate(r, v, c))
            # exact zero-order hold of the relative motion: r̈ = a_T − a_P = −a_P
            r = r + v * dt - 0.5 * a_p * dt**2
            v = v - a_p * dt
            own_vel = own_vel + a_p * dt
        values = np.array(values)
        assert np.all(np.diff(values, axis=0) <= 1e-6 * dt)
        assert np.all(values[-1] < values[0] + 1e-12)
        assert np.all(values < 0.5 * config.rho_s**2)


# ------------------------------------------------------------------------------- the strategies
def test_static_holds_home_and_returns():
    policy = Static().bind(CONFIG)
    home = np.array([0.5, 0.0])
    empty = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))
    assert np.allclose(policy(pack(home, np.zeros(2), *empty)), 0.0)
    # after a pursuit it is elsewhere and moving: PD back to the recorded home, saturated
    pos, vel = np.array([0.6, 0.1]), np.array([0.2, 0.0])
    expected = (-policy.k_p * (pos - home) - policy.k_d * vel) / CONFIG.accel_limit
    np.testing.assert_allclose(policy(pack(pos, vel, *empty)), expected)
    far = policy(pack(np.array([5.0, 0.0]), np.zeros(2), *empty))
    np.testing.assert_allclose(far, [-1.0, 0.0])


def test_random_swarming_forces():
    policy = RandomSwarming(k_r=0.0, b_s=0.3).bind(CONFIG)
    own_pos, own_vel = np.array([0.2, -0.1]), np.array([0.1, 0.3])
    rel_pos = np.array([[0.3, 0.0], [0.0, 1.5]])  # one within ρ_0 = ρ_s, one beyond
    rel_vel = np.array([[0.0, 0.2], [1.0, 1.0]])
    obs = pack(own_pos, own_vel, rel_pos, rel_vel, np.zeros(2), np.zeros(2), np.ones(2))
    d = 0.3
    spring = -4.0 * (1 - 1.0 / d) * np.array([-d, 0.0])  # (5.16) with r_i/j = −rel_pos
    damping = -0.3 * (-rel_vel[0])
    expected = -1.0 * own_pos - 0.5 * own_vel + spring + damping
    expected *= min(1.0, CONFIG.accel_limit / np.linalg.norm(expected))
    np.testing.assert_allclose(policy(obs) * CONFIG.accel_limit, expected)
    assert spring[0] < 0  # repulsive: away from the neighbour at +x


@pytest.mark.parametrize("cls", [RandomSwarming, VelocityAlignment])
def test_an_unrecognised_intruder_is_not_a_swarm_neighbour(cls):
    """(5.16) ranges over the swarm (docs/model.md): an intruder perceived within ρ_s but not yet
    recognised (flag ½) adds no spacing force, and is not pursued; a guardian in its slot would
    push, and a recognised intruder (flag 1) switches to pursuit (5.9)."""
    config = ALERT_CONFIG if cls is VelocityAlignment else CONFIG
    own_pos, own_vel = np.array([0.2, -0.1]), np.array([0.1, 0.3])
    mate = (np.array([[0.0, 0.6]]), np.array([[0.2, 0.0]]))
    stranger = (np.array([[0.3, 0.0]]), np.array([[-3.0, 0.0]]))

    def act(slots, flags):
        policy = cls(k_r=0.0, b_s=0.3).bind(config).reset(seed=0)
        k = len(flags)
        rel = (np.concatenate(x) for x in zip(*slots, strict=True))
        obs = pack(own_pos, own_vel, *rel, np.zeros(k), np.array(flags), np.ones(k))
        return policy(obs)

    alone = act([mate], [0.0])
    np.testing.assert_array_equal(act([mate, stranger], [0.0, 0.5]), alone)
    assert not np.allclose(act([mate, stranger], [0.0, 0.0]), alone)  # as a guardian: a push
    assert not np.allclose(act([mate, stranger], [0.0, 1.0]), alone)  # recognised: pursuit


def test_random_heading_is_brownian_and_seeded():
    policy = RandomSwarming(k_r=0.5, w=1.3, k_c=0.0, b_c=0.0, k_s=0.0).bind(CONFIG)
    obs = synthetic_obs(np.random.default_rng(0), (2000,), k=0)

    def headings(seed):
        policy.reset(seed=seed)
        return np.array([np.arctan2(*policy(obs).T[::-1]) for _ in range(3)])

    a, b = headings(7), headings(7)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, headings(8))
    step = np.angle(np.exp(1j * (a[1] - a[0])))
    assert np.std(step) == pytest.approx(1.3 * math.sqrt(CONFIG.dt), rel=0.1)  # θ += W√dt N(0,1)


def test_speed_maximising_w_table():
    assert sorted(SPEED_MAXIMISING_W) == pytest.approx([0.1 * i for i in range(1, 10)])
    assert speed_maximising_w(0.35) == pytest.approx(
        (SPEED_MAXIMISING_W[0.3] + SPEED_MAXIMISING_W[0.4]) / 2)  # linear interpolation
    assert RandomSwarming().w == pytest.approx(SPEED_MAXIMISING_W[0.5])
    assert RandomSwarming(w=0.7).w == 0.7
    with pytest.raises(ValueError):
        RandomSwarming(w="fast")


def test_elongated_central_force():
    policy = Elongated(psi_hat=math.pi / 4, sigma=3.0, k_r=0.0, k_s=0.0).bind(CONFIG)
    along = np.array([1.0, 1.0]) / math.sqrt(2)
    across = np.array([-1.0, 1.0]) / math.sqrt(2)
    np.testing.assert_allclose(policy.central(along, np.zeros(2)), -along / 3.0)  # (5.22)
    np.testing.assert_allclose(policy.central(across, np.zeros(2)), -3.0 * across)
    with pytest.raises(ValueError):
        Elongated(sigma=1.0)


def test_velocity_alignment_phase():
    policy = VelocityAlignment(k_s=0.0, b_a=5.0).bind(ALERT_CONFIG)
    own = (np.array([0.1, 0.0]), np.array([0.0, 0.1]))
    rel_pos = np.array([[0.2, 0.0], [0.0, 0.3]])
    rel_vel = np.array([[0.3, 0.0], [0.0, -0.2]])
    quiet = pack(*own, rel_pos, rel_vel, np.zeros(2), np.zeros(2), np.ones(2))
    alerted = pack(*own, rel_pos, rel_vel, np.array([1.0, 0.0]), np.zeros(2), np.ones(2))
    a0, a1 = policy(quiet), policy(alerted)
    assert a0[2] == -1.0 and a1[2] == 1.0  # aligning guardians are alerted (S^(alert))
    base = -own[0] - 0.5 * own[1]
    np.testing.assert_allclose(a0[:2] * ALERT_CONFIG.accel_limit, base)
    np.testing.assert_allclose(a1[:2] * ALERT_CONFIG.accel_limit, base + 5.0 * rel_vel[0])
    # relay_timeout: stops raising the bit after aligning that long, keeps aligning
    timed = VelocityAlignment(k_s=0.0, relay_timeout=0.05).bind(ALERT_CONFIG)
    bits = [timed(alerted)[2] for _ in range(5)]
    assert bits[:3] == [1.0, 1.0, 1.0] and bits[-1] == -1.0


def test_orbit_parameters_and_init():
    policy = Orbiting(eps_orb=1.5, omega_orb=0.5).bind(CONFIG)
    eps, omega = analysis.orbit_parameters(policy.v_max, policy.r_min, CONFIG.gamma, CONFIG.alpha,
                                           CONFIG.accel_limit, CONFIG.intruder_speed)
    assert (eps, omega) == (pytest.approx(1.5), pytest.approx(0.5))
    for kwargs in ({}, {"eps_orb": 1.5, "omega_orb": 0.5}, {"r_min": 0.0, "v_max": 2.0},
                   {"r_min": 0.3, "v_max": 1.5, "direction": -1}):
        orbit = Orbiting(**kwargs).bind(CONFIG)
        init = Orbiting.guardian_init(CONFIG, **kwargs)
        pos, vel = np.array(init.positions), np.array(init.velocities)
        assert pos.shape == (CONFIG.n_guardians, 2)
        np.testing.assert_allclose(orbit.energy(pos, vel), orbit.target_energy, atol=1e-4)
        np.testing.assert_allclose(orbit.momentum(pos, vel), orbit.target_momentum, atol=1e-6)
        assert len({(round(x, 6), round(y, 6)) for x, y in pos}) == len(pos)  # spread
        # on the orbit the law is the pure central force (5.10) (at the mid-step position)
        obs = np.concatenate([pos, vel], axis=-1)  # K = 0 slots
        np.testing.assert_allclose(orbit(obs) * CONFIG.accel_limit,
                                   orbit.central_force(pos, vel), atol=2e-2)
    with pytest.raises(ValueError, match="pericentre"):
        Orbiting(r_min=1.0, v_max=1.0).bind(CONFIG)
    with pytest.raises(ValueError):
        Orbiting(r_min=0.3)
    with pytest.raises(ValueError):
        Orbiting(r_min=0.3, v_max=1.0, eps_orb=1.0, omega_orb=0.5)


def test_circling_parameters_and_init():
    policy = Circling().bind(CONFIG)
    assert policy.radius == CONFIG.rho_p
    assert policy.speed == pytest.approx(
        analysis.circling_speed(CONFIG.gamma, CONFIG.alpha, CONFIG.intruder_speed))
    init = Circling.guardian_init(CONFIG)
    pos, vel = np.array(init.positions), np.array(init.velocities)
    np.testing.assert_allclose(np.linalg.norm(pos, axis=1), CONFIG.rho_p)
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), policy.speed)
    assert np.all(Orbiting.momentum(pos, vel) > 0)  # all counter-clockwise


def test_observer_estimates_constant_disturbance_synthetic():
    """Double integrator a = sat(u′) + d: d̂ → d geometrically, as (1 − k_O dt)^k."""
    config = GuardiansConfig(k_neighbors=0)
    observer = DisturbanceObserver(Static(), k_o=5.0).bind(config)
    observer.reset()
    d = np.array([[0.4, -0.3], [0.0, 0.6]])
    pos, vel = np.array([[0.5, 0.0], [0.0, 0.5]]), np.zeros((2, 2))
    for _ in range(200):
        sent = observer(np.concatenate([pos, vel], -1)) * config.accel_limit
        acc = sent + d
        pos, vel = pos + vel * config.dt + 0.5 * acc * config.dt**2, vel + acc * config.dt
    observer(np.concatenate([pos, vel], -1))
    error = np.abs(observer.disturbance_estimate - d).max()
    assert error < 0.7 * (1 - 5.0 * config.dt) ** 200
    np.testing.assert_allclose(pos, [[0.5, 0.0], [0.0, 0.5]], atol=1e-3)


# --------------------------------------------------------------------------- with the environment
SHORT = GuardiansConfig(warmup=3.0, arrival_spread=0.0, intruder_distance=3.0)


@pytest.mark.parametrize("name", sorted(all_policies()))
def test_runs_to_completion_in_env(name):
    config = SHORT
    if name == "VelocityAlignment":  # with the directional channel of (5.29)–(5.30)
        config = dataclasses.replace(SHORT, alert=True, phi1=150.0, phi2=90.0)
    batch, trace = run_batch(all_policies()[name], config)
    metrics = batch.metrics()
    assert metrics["captured"].shape == (4, 1)
    assert np.all(np.isfinite(trace))
    ended = (batch.steps >= config.max_steps)[:, None]
    assert np.all(metrics["captured"] | metrics["gone"] | ended)


def test_velocity_alignment_refuses_a_config_without_the_alert_channel():
    """Without the one-bit channel (5.23) never holds: it would silently be random swarming."""
    with pytest.raises(ValueError, match=r"VelocityAlignment needs config alert=True \(got "
                                         r"alert=False\)"):
        VelocityAlignment().bind(CONFIG)
    assert VelocityAlignment().bind(ALERT_CONFIG).alert


def test_velocity_alignment_captures_nominal():
    """§5.3.5: with alignment the nominal swarm (Γ = 0.9, K_r = 0) captures."""
    config = dataclasses.replace(SHORT, alert=True)
    batch, _ = run_batch(VelocityAlignment(), config, num_envs=8)
    assert batch.metrics()["captured"].mean() >= 0.75


def test_circling_settles_on_the_circle():
    policy = Circling()
    _, trace = run_batch(policy, QUIET, steps=int(6.0 / QUIET.dt), num_envs=2)
    late = trace[int(4.0 / QUIET.dt):]
    radius = np.linalg.norm(late[..., :2], axis=-1)
    speed = np.linalg.norm(late[..., 2:], axis=-1)
    np.testing.assert_allclose(radius, QUIET.rho_p, atol=5e-3)
    np.testing.assert_allclose(speed, policy.speed, atol=5e-3)
    v_p = analysis.circling_speed(QUIET.gamma, QUIET.alpha, QUIET.intruder_speed)  # (A.7)
    assert policy.speed == pytest.approx(v_p)
    assert np.all(Orbiting.momentum(late[..., :2], late[..., 2:]) > 0)  # one rotation direction


@pytest.mark.parametrize("kwargs", [{}, {"eps_orb": 1.5, "omega_orb": 0.5},
                                    {"eps_orb": 1.0, "omega_orb": 0.0},
                                    {"r_min": 0.3, "v_max": 1.5}])
def test_orbiting_converges_to_its_orbit(kwargs):
    policy = Orbiting(**kwargs)
    _, trace = run_batch(policy, QUIET, steps=int(6.0 / QUIET.dt), num_envs=1)
    late = trace[int(4.0 / QUIET.dt):]
    energy = policy.energy(late[..., :2], late[..., 2:])
    momentum = policy.momentum(late[..., :2], late[..., 2:])
    scale_e, scale_l = policy.v_max**2, policy.v_max**3 / QUIET.accel_limit
    assert np.abs(energy - policy.target_energy).max() < 0.01 * scale_e
    assert np.abs(momentum - policy.target_momentum).max() < 0.01 * scale_l
    # started on the orbit, it stays there
    config = dataclasses.replace(QUIET, guardian_init=Orbiting.guardian_init(QUIET, **kwargs))
    _, trace = run_batch(policy, config, steps=int(3.0 / QUIET.dt), num_envs=1)
    energy = policy.energy(trace[..., :2], trace[..., 2:])
    momentum = policy.momentum(trace[..., :2], trace[..., 2:])
    assert np.abs(energy - policy.target_energy).max() < 0.01 * scale_e
    assert np.abs(momentum - policy.target_momentum).max() < 1e-3 * scale_l


@pytest.mark.parametrize("latency", [0.0, 0.1])
def test_observer_cancels_accel_bias(latency):
    config = dataclasses.replace(QUIET, accel_bias=0.5, latency=latency)
    drift = {}
    for label, policy in (("plain", Static()), ("observer", DisturbanceObserver(Static()))):
        batch, trace = run_batch(policy, config, steps=int(4.0 / config.dt), num_envs=2)
        drift[label] = np.linalg.norm(trace[-1, ..., :2] - trace[0, ..., :2], axis=-1).max()
        if label == "observer":
            np.testing.assert_allclose(policy.disturbance_estimate, batch.bias, atol=1e-6)
    assert drift["plain"] == pytest.approx(0.5 / Static().k_p, rel=0.02)  # PD offset d/k_p
    assert drift["observer"] < 1e-3 < drift["plain"]
