"""The intruder payoff game (§6.2.3): bookkeeping, zero-sum rewards, schedules, agents."""

import math
import re

import numpy as np
import pytest

from mozzie_envs import guardians_vs_intruders_v1
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig
from mozzie_envs.guardians.config import PAYOFF_PRESETS
from tests.waiting_pursuers import pursuit_policy

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}


def pursue(cfg):
    """Guardians that wait and, once they recognise an intruder, pursue it with (5.5)."""
    return pursuit_policy(cfg)


def play(cfg, guardian_policy=None, num_envs=1, seed=0, intruder_policy=None):
    """Run to the end; returns (metrics, guardian return, intruder return, per-step rewards)."""
    batch = GuardiansBatch(cfg, num_envs)
    obs = batch.reset(seed=seed)
    guardian_policy = guardian_policy or (lambda o: np.zeros(o.shape[:-1] + (batch.act_size,)))
    totals = np.zeros((2, num_envs))
    steps = []
    done = np.zeros(num_envs, bool)
    for _ in range(cfg.max_steps):
        intr = None if intruder_policy is None else intruder_policy(batch.intruder_observations())
        res = batch.step(guardian_policy(obs), intr)
        obs = res.obs
        live = ~done
        totals += np.stack([res.reward, res.intruder_reward]) * live
        steps.append((res.reward.copy(), res.intruder_reward.copy()))
        done |= res.terminated | res.truncated
        if done.all():
            break
    return batch.metrics(), totals[0], totals[1], steps


def one_pass(guardian_x, **kwargs):
    """One intruder from ψ = 0 (flying −x) reaching O at t = 5 s; one guardian at (x, 0)."""
    base = dict(n_guardians=1, guardian_init={"positions": [[guardian_x, 0.0]]},
                intruder_schedule={"arrival_times": [5.0], "azimuths": [0.0]},
                intruders="schedule", reward="payoff", payoff_tau=10.0, eta=0.5, **SHORT)
    base.update(kwargs)
    return GuardiansConfig.from_nondimensional(4.5, 0.5, accel_limit=13.5, **base)  # v_T = 3


ENTRY = 0.1 / 3.0  # the intruder enters the 0.1 m intrusion disc this long before O


def test_an_intrusion_at_a_known_time_scores_v_int():
    cfg = one_pass(guardian_x=40.0)  # far away: nobody stops it
    m, j_g, j_i, _ = play(cfg)
    v_int = math.exp(-(5.0 - ENTRY - cfg.warmup) / 10.0)  # (6.2), t0 = warmup
    assert m["intruded"][0, 0] and not m["captured"][0, 0] and m["gone"][0, 0]
    assert m["intrusion_time"][0, 0] == pytest.approx(5.0 - ENTRY, abs=1e-9)
    assert m["payoff"][0, 0] == pytest.approx(v_int)
    assert j_i[0] == pytest.approx(v_int) and j_g[0] == pytest.approx(-v_int)


def test_capture_after_intrusion_scores_v_int_minus_eta():
    cfg = one_pass(guardian_x=-0.6)  # just beyond O on the path: meets it after the intrusion
    m, j_g, j_i, _ = play(cfg, pursue(cfg))
    v_int = math.exp(-(2.0 - ENTRY) / 10.0)
    assert m["intruded"][0, 0] and m["captured"][0, 0]
    assert m["captured_after"][0, 0] and not m["captured_before"][0, 0]
    assert m["payoff_intrusion"][0, 0] == pytest.approx(v_int)
    assert m["payoff_capture"][0, 0] == -0.5
    assert j_i[0] == pytest.approx(v_int - 0.5) and j_g[0] == pytest.approx(0.5 - v_int)


def test_capture_before_intrusion_costs_eta_only():
    cfg = one_pass(guardian_x=0.6)
    m, j_g, j_i, _ = play(cfg, pursue(cfg))
    assert m["captured_before"][0, 0] and not m["intruded"][0, 0]
    assert m["capture_time"][0, 0] < 5.0
    assert j_i[0] == pytest.approx(-0.5) and j_g[0] == pytest.approx(0.5)


def test_a_miss_scores_nothing():
    cfg = one_pass(guardian_x=0.0, intruder_offset=2.0)  # path 2 m from O and the guardian
    m, j_g, j_i, _ = play(cfg, pursue(cfg))
    assert not m["intruded"][0, 0] and not m["captured"][0, 0] and m["gone"][0, 0]
    assert not m["encounter"][0, 0] and j_i[0] == 0.0 and j_g[0] == 0.0


@pytest.mark.parametrize("preset, expected_after", [("pure_guarding", 1.0),
                                                     ("intermediate", 0.5),
                                                     ("costly_capture", -1.0)])
def test_eta_regimes_and_infinite_tau(preset, expected_after):
    """τ = ∞ gives V_int ≡ 1 (6.2); the η presets give Fig. 6.1's V_int − η after intrusion."""
    cfg = one_pass(guardian_x=-0.6, payoff_tau=math.inf, **PAYOFF_PRESETS[preset])
    m, _, j_i, _ = play(cfg, pursue(cfg))
    assert m["payoff_intrusion"][0, 0] == 1.0
    assert j_i[0] == pytest.approx(expected_after)
    before = one_pass(guardian_x=0.6, payoff_tau=math.inf, **PAYOFF_PRESETS[preset])
    assert play(before, pursue(before))[2][0] == pytest.approx(-PAYOFF_PRESETS[preset]["eta"])


def test_rewards_are_zero_sum_every_step_and_returns_equal_the_payoff():
    cfg = GuardiansConfig.from_nondimensional(1.1, 0.5, n_intruders=3, reward="payoff",
                                              intruders="random", payoff_tau=4.0, eta=0.7,
                                              **SHORT)
    m, j_g, j_i, steps = play(cfg, pursue(cfg), num_envs=16, seed=5)
    for guardian, intruder in steps:
        np.testing.assert_array_equal(guardian, -intruder)
    np.testing.assert_allclose(j_i, m["payoff"].sum(axis=1))
    assert np.any(m["captured"]) and np.any(m["intruded"])  # the episodes exercise both


def _own_credit_game(credit):
    return GuardiansConfig.from_nondimensional(1.1, 0.5, n_intruders=3, reward="payoff",
                                               intruders="random", payoff_tau=4.0, eta=0.7,
                                               intruder_credit=credit, **SHORT)


def _paid(cfg, seed=5, num_envs=16):
    """Each intruder's return (B, N_T) up to its own resolution, the guardians' per step, and
    the metrics."""
    batch = GuardiansBatch(cfg, num_envs)
    obs = batch.reset(seed=seed)
    policy = pursue(cfg)
    paid = np.zeros((num_envs, cfg.n_intruders))
    guardian, live = [], np.ones((num_envs, cfg.n_intruders), bool)
    for _ in range(cfg.max_steps):
        res = batch.step(policy(obs))
        obs = res.obs
        paid += np.where(live, res.intruder_rewards, 0.0)
        guardian.append(res.reward.copy())
        np.testing.assert_allclose(res.intruder_rewards.sum(axis=1) if cfg.intruder_credit
                                   == "own" else res.intruder_rewards[:, 0],
                                   res.intruder_reward)
        live &= ~batch.resolved
        if (res.terminated | res.truncated).all():
            break
    return paid, np.array(guardian), batch.metrics()


def test_own_credit_pays_each_intruder_its_own_payoff_and_changes_nothing_else():
    """intruder_credit="own": an intruder's return up to its resolution is its J_i (6.1); the
    team's (shared) credit pays it its teammates' events too. The guardians' rewards and the
    metrics are the same under both."""
    own, guardian_own, m_own = _paid(_own_credit_game("own"))
    team, guardian_team, m_team = _paid(_own_credit_game("team"))
    np.testing.assert_allclose(own, m_own["payoff"])
    np.testing.assert_array_equal(guardian_own, guardian_team)
    for name in m_own:
        np.testing.assert_array_equal(m_own[name], m_team[name])
    assert not np.allclose(team, m_team["payoff"])  # shared credit: teammates' events too


def test_own_credit_in_the_pettingzoo_game():
    """The parallel env pays each intruder its own events under intruder_credit="own"."""
    def returns(credit):
        env = guardians_vs_intruders_v1.parallel_env(intruder_credit=credit, **SHORT)
        env.reset(seed=3)
        totals = {}
        while env.agents:
            actions = {a: env.action_space(a).sample() * 0 for a in env.agents}
            _, rewards, *_ = env.step(actions)
            for a, r in rewards.items():
                totals[a] = totals.get(a, 0.0) + r
        metrics = env.unwrapped._batch.metrics()
        return totals, metrics

    totals, metrics = returns("own")
    intruders = sorted(a for a in totals if a.startswith("intruder"))
    np.testing.assert_allclose([totals[a] for a in intruders], metrics["payoff"][0])
    shared, _ = returns("team")  # unguarded, all three intrude and each is paid for all three
    np.testing.assert_allclose([shared[a] for a in intruders], 3.0)


@pytest.mark.parametrize("cruise", [False, True])
def test_a_cruising_break_away_is_not_braked_by_a_correction(cruise):
    """BreakAway(cruise=True) pushes forward, until it breaks away, by what brings its
    speed back to v_T, so a correction against its velocity (a learner's residual) slows it by
    one step's worth at most; without cruise the same correction brakes it for good."""
    from mozzie_envs.guardians.intruders import BreakAway

    cfg = GuardiansConfig(intruders="agents", reward="payoff", n_intruders=3, **SHORT)
    batch = GuardiansBatch(cfg, 4)
    obs = batch.reset(seed=0)
    base = BreakAway(cruise=cruise).bind(cfg)
    zero = np.zeros(obs.shape[:-1] + (batch.act_size,))
    speeds = []
    for _ in range(int(4.0 / cfg.dt)):
        view = batch.intruder_observations()
        heading = view[..., 2:4] / np.maximum(np.linalg.norm(view[..., 2:4], axis=-1,
                                                              keepdims=True), 1e-9)
        batch.step(zero, np.clip(base(view) - 0.3 * heading, -1.0, 1.0))
        moving = batch.present & ~batch.intruded
        speeds.append(np.linalg.norm(batch.vel[:, cfg.n_guardians:], axis=-1)[moving])
    speeds = np.concatenate(speeds)
    if cruise:  # the deficit a constant correction c leaves: c·ū_T·dt
        assert speeds.min() >= cfg.intruder_speed - 0.3 * cfg.intruder_accel_limit * cfg.dt - 1e-6
    else:
        assert speeds.min() < 0.9 * cfg.intruder_speed


def test_a_cruising_break_away_alone_flies_as_break_away():
    """Without a correction the cruise adds nothing: the same game as BreakAway's."""
    from mozzie_envs.guardians.intruders import BreakAway

    cfg = GuardiansConfig(intruders="agents", reward="payoff", n_intruders=3, **SHORT)
    runs = []
    for policy in (BreakAway(), BreakAway(cruise=True)):
        policy.bind(cfg)
        _, j_g, _, _ = play(cfg, pursue(cfg), num_envs=8, seed=2, intruder_policy=policy)
        runs.append(j_g)
    np.testing.assert_array_equal(runs[0], runs[1])


def test_explicit_schedule_is_followed_exactly():
    times, psi = [4.0, 4.5, 6.25], [0.3, 2.0, 4.0]
    cfg = GuardiansConfig(n_guardians=1, guardian_init={"positions": [[40.0, 40.0]]},
                          n_intruders=3, intruders="schedule", reward="payoff",
                          intruder_schedule={"arrival_times": times, "azimuths": psi}, **SHORT)
    batch = GuardiansBatch(cfg, 2)
    batch.reset(seed=0)
    np.testing.assert_array_equal(batch.arrival_time, [times, times])
    np.testing.assert_array_equal(batch.azimuth, [psi, psi])
    start_angle = np.arctan2(batch.intruder_start[..., 1], batch.intruder_start[..., 0])
    np.testing.assert_allclose(np.mod(start_angle, 2 * np.pi), [psi, psi])
    m, *_ = play(cfg, num_envs=2)
    np.testing.assert_allclose(m["intrusion_time"], np.array([times, times]) - ENTRY, atol=1e-9)


def test_grouped_intruders_arrive_together_random_ones_do_not():
    grouped = GuardiansBatch(GuardiansConfig(n_intruders=4, intruders="grouped"), 8)
    grouped.reset(seed=0)
    assert np.all(np.ptp(grouped.arrival_time, axis=1) == 0)
    assert np.ptp(grouped.arrival_time[:, 0]) > 0  # but the group's time is random
    spread = GuardiansBatch(GuardiansConfig(n_intruders=4), 8)
    spread.reset(seed=0)
    assert np.all(np.ptp(spread.arrival_time, axis=1) > 0)


def test_break_away_intruders_escape_velocity_matching_guardians_after_intruding():
    """The adaptive strategy exploits that velocity-aligning guardians make many captures after
    the intrusion, by matching velocities: a constant-speed turn away after intruding undoes
    the match, so the intruders' payoff J_I rises. Both under "hold", the criterion valid for
    both (the default differs between them). (Since a perceived, unrecognised intruder no longer
    pushes the swarm along its path, velocity alignment makes fewer captures after intrusion,
    and breaking away removes few of them.)"""
    from mozzie_baselines.guardians import VelocityAlignment

    outcomes = {}
    for strategy in ("random", "adaptive"):
        cfg = GuardiansConfig(n_intruders=3, intruders=strategy, reward="payoff", alert=True,
                              capture="hold")
        outcomes[strategy] = play(cfg, VelocityAlignment().bind(cfg).reset(seed=0),
                                  num_envs=48, seed=4)
    straight, adaptive = outcomes["random"][0], outcomes["adaptive"][0]
    assert adaptive["captured_after"].mean() <= straight["captured_after"].mean()
    assert outcomes["adaptive"][2].mean() > outcomes["random"][2].mean()


def test_learning_intruders_obey_their_speed_and_acceleration_bounds():
    cfg = GuardiansConfig(n_intruders=2, intruders="agents", reward="payoff",
                          intruder_accel_limit=1.5, **SHORT)
    batch = GuardiansBatch(cfg, 4)
    batch.reset(seed=1)
    rng = np.random.default_rng(0)
    NP = cfg.n_guardians
    for _ in range(250):
        before = batch.vel[:, NP:].copy()
        moving = batch.present.copy()
        batch.step(np.zeros((4, NP, 2)), rng.uniform(-3, 3, size=(4, 2, 2)))
        speed = np.linalg.norm(batch.vel[:, NP:], axis=-1)
        assert np.all(speed <= cfg.intruder_speed + 1e-9)
        dv = np.linalg.norm(batch.vel[:, NP:] - before, axis=-1)
        assert np.all(dv[moving] <= 1.5 * cfg.dt + 1e-9)
    assert batch.present.any() or batch.resolved.any()


def test_capturer_and_captured_intruder_leave_the_pettingzoo_game():
    env = guardians_vs_intruders_v1.parallel_env(
        config=GuardiansConfig.from_nondimensional(4.5, 0.5, n_guardians=3, n_intruders=2,
                                                   intruders="agents", reward="payoff",
                                                   **SHORT))
    obs, _ = env.reset(seed=2)
    policy = pursue(env.config)
    removed = set()
    while env.agents:
        actions = {a: (policy(obs[a][None])[0] if a.startswith("guardian") else np.zeros(2))
                   for a in env.agents}
        obs, rew, term, trunc, infos = env.step(actions)
        for agent, done in term.items():
            if done and env.agents:
                assert agent not in env.agents
                removed.add(agent)
        assert rew["guardian_0"] == -rew["intruder_0"] if "intruder_0" in rew else True
    final = infos[next(iter(infos))]
    captured = int(final["captured"].sum())
    assert captured >= 1 and final["J_G"] == pytest.approx(-final["J_I"])
    assert any(a.startswith("guardian") for a in removed) or captured == 0


def test_game_is_deterministic_under_a_seed():
    cfg = GuardiansConfig(n_intruders=3, intruders="adaptive", reward="payoff", alert=True,
                          alert_drop=0.2, **SHORT)
    first, second = play(cfg, pursue(cfg), 4, seed=9)[0], play(cfg, pursue(cfg), 4, seed=9)[0]
    for name in first:
        np.testing.assert_array_equal(first[name], second[name])


@pytest.mark.parametrize("kwargs, name", [
    ({"eta": -0.1}, "eta"), ({"payoff_tau": 0.0}, "payoff_tau"), ({"payoff_tau": -1}, "payoff_tau"),
    ({"n_intruders": 2, "intruder_schedule": {"arrival_times": [5.0], "azimuths": [0.0]}},
     "intruder_schedule"),
    ({"intruder_schedule": {"arrival_times": [5.0, 6.0], "azimuths": [0.0]}}, "intruder_schedule"),
    ({"intruders": "schedule"}, "intruders"), ({"intruders": "swarm"}, "intruders"),
    ({"reward": "points"}, "reward"), ({"intruder_credit": "shared"}, "intruder_credit"),
    ({"intruder_accel_limit": -1}, "intruder_accel_limit"),
    ({"intrusion_radius": 0}, "intrusion_radius"),
])
def test_bad_game_configuration_raises(kwargs, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        GuardiansConfig(**kwargs)


def test_bad_intruder_action_names_the_agent():
    env = guardians_vs_intruders_v1.parallel_env(**SHORT)
    env.reset(seed=0)
    actions = {a: np.zeros(env.action_space(a).shape) for a in env.agents}
    actions["intruder_1"] = np.array([np.nan, 0.0])
    with pytest.raises(ValueError, match="'intruder_1'"):
        env.step(actions)


def test_scripted_intruders_are_policies_a_learner_could_replace():
    """The "adaptive" strategy is its BreakAway flight policy: driving agent intruders with that
    policy through the intruder observations reproduces the scripted episodes exactly."""
    from mozzie_envs.guardians.intruders import BreakAway

    common = dict(n_intruders=3, reward="payoff", intruder_distance=6.0, warmup=3.0)
    scripted = GuardiansConfig(intruders="adaptive", **common)
    learned = GuardiansConfig(intruders="agents", **common)
    policy = BreakAway().bind(learned)
    first = play(scripted, pursue(scripted), num_envs=4, seed=3)
    second = play(learned, pursue(learned), num_envs=4, seed=3, intruder_policy=policy)
    for name in first[0]:
        np.testing.assert_array_equal(first[0][name], second[0][name])
    np.testing.assert_array_equal(first[2], second[2])
