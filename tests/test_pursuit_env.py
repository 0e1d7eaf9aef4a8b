"""The pursuit environment: API conformance, equivalence, physics and bad input."""

import dataclasses
import re

import gymnasium
import numpy as np
import pettingzoo
import pytest

import mozzie_envs
from mozzie_envs import pursuit_v0
from mozzie_envs.core import HOVERCRAFT, GaussianNoise, inertial_to_los
from mozzie_envs.pursuit import FIG_4_6_INITIAL_STATE, PursuitBatch, PursuitConfig
from mozzie_envs.pursuit.gym_env import PursuitEnv, PursuitVectorEnv

CONFIGS = [
    {},
    {"noise": "hovercraft", "latency": 0.05, "accel_limit": 1.0},
    {"target": "random", "mode": "tracking", "max_time": 3.0},
    {"target": "evasive", "saturation": "component", "accel_limit": 2.0},
]


def test_agents_follow_the_target_setting():
    assert pursuit_v0.parallel_env().possible_agents == ["pursuer", "target"]
    assert pursuit_v0.parallel_env(target="sinusoid").possible_agents == ["pursuer"]
    assert pursuit_v0.raw_env().possible_agents == ["pursuer", "target"]


def test_registries():
    assert isinstance(pettingzoo.make("parallel", "mozzie/pursuit-v0"), pettingzoo.ParallelEnv)
    assert isinstance(pettingzoo.make("aec", "mozzie/pursuit-v0"), pettingzoo.AECEnv)
    env = gymnasium.make("mozzie/Pursuit-v0", dt=0.02, noise="hovercraft")
    assert isinstance(env.unwrapped, PursuitEnv) and env.unwrapped.config.dt == 0.02
    vec = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=8, target="random")
    assert isinstance(vec, PursuitVectorEnv) and vec.num_envs == 8
    assert mozzie_envs.__version__


def _random_actions(steps, num_envs, seed=0, agents=1):
    return np.random.default_rng(seed).uniform(-1.2, 1.2, size=(steps, num_envs, agents, 2))


@pytest.mark.parametrize("kwargs", [CONFIGS[1], {**CONFIGS[2], "noise": "hovercraft"}])
def test_batch_equals_single_environments(kwargs):
    """B batched environments equal B single ones seeded seed, seed+1, … step for step."""
    cfg = PursuitConfig(**kwargs)
    B, steps = 4, 250
    actions = _random_actions(steps, B)
    batch = PursuitBatch(cfg, B)
    batch.reset(seed=7)
    singles = [PursuitBatch(cfg, 1) for _ in range(B)]
    for b, env in enumerate(singles):
        env.reset(seed=7 + b)
    for k in range(steps):
        res = batch.step(actions[k, :, 0])
        for b, env in enumerate(singles):
            one = env.step(actions[k, b : b + 1, 0])
            np.testing.assert_array_equal(res.obs[b], one.obs[0])
            np.testing.assert_array_equal(res.reward[b], one.reward[0])
            assert res.terminated[b] == one.terminated[0]
    for name, values in batch.metrics.items():
        np.testing.assert_array_equal(values, [env.metrics[name][0] for env in singles])


def test_vector_env_equals_sync_vector_env_with_autoreset():
    kwargs = {"noise": "hovercraft", "target": "random", "max_time": 0.5, "latency": 0.03}
    B, steps = 3, 160  # several episodes each, so autoreset is exercised
    ours = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=B, **kwargs)
    sync = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=B, vectorization_mode="sync",
                              **kwargs)
    assert ours.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"]
    o1, _ = ours.reset(seed=3)
    o2, _ = sync.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    actions = _random_actions(steps, B, seed=1)[:, :, 0].astype(np.float32)
    ends = 0
    for k in range(steps):
        r1, r2 = ours.step(actions[k]), sync.step(actions[k])
        for a, b in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6)
        ends += int(np.sum(r1[3]))
    assert ends >= B * 2


def test_latency_delays_the_response_by_exactly_d_steps():
    cfg = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, target="constant_velocity")
    delayed = dataclasses.replace(cfg, latency=0.05)
    assert delayed.delay == 5 and delayed.effective_latency == pytest.approx(0.05)
    a, b = PursuitBatch(cfg, 1), PursuitBatch(delayed, 1)
    a.reset(seed=0)
    b.reset(seed=0)
    # Constant inertial command +x: with no feedback the LOS rotates, so command inertially by
    # projecting onto the current LOS each step.
    pa, pb = [], []
    for _ in range(60):
        for env, trace in ((a, pa), (b, pb)):
            trace.append(env.pos[0, 0].copy())
            env.step(inertial_to_los(np.array([[0.5, 0.0]]), env.e_r) / cfg.command_limit)
    pa, pb = np.array(pa), np.array(pb)
    assert np.all(pb[:6] == pb[0])  # at rest: coasting until the first command arrives
    np.testing.assert_allclose(pb[5:], pa[:-5], atol=1e-12)


def test_saturation_limits_the_applied_acceleration_and_keeps_direction():
    cfg = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, accel_limit=1.0)
    batch = PursuitBatch(cfg, 1)
    batch.reset(seed=0)
    batch.step(np.array([[0.6, 0.8]]))  # command [6, 8] m/s², norm 10
    np.testing.assert_allclose(batch.command, [[6.0, 8.0]])
    np.testing.assert_allclose(batch.applied, [[0.6, 0.8]], atol=1e-12)
    m = batch.metrics
    assert m["U_max"][0] == pytest.approx(10.0) and m["U_max_applied"][0] == pytest.approx(1.0)


def test_out_of_range_actions_are_clipped_to_the_unit_box():
    cfg = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE)
    a, b = PursuitBatch(cfg, 1), PursuitBatch(cfg, 1)
    a.reset(seed=0)
    b.reset(seed=0)
    ra, rb = a.step(np.array([[7.0, -3.0]])), b.step(np.array([[1.0, -1.0]]))
    np.testing.assert_array_equal(ra.obs, rb.obs)
    np.testing.assert_allclose(a.command, [[10.0, -10.0]])


def test_intercept_ends_at_first_close_encounter_and_tracking_continues():
    head_on = {"positions": ((0.0, 0.0), (1.0, 0.0)), "velocities": ((0.0, 0.0), (-1.0, 0.0))}
    for mode in ("intercept", "tracking"):
        env = pursuit_v0.parallel_env(target="constant_velocity", initial_state=head_on,
                                      mode=mode, max_time=2.0, capture_radius=0.105)
        env.reset(seed=0)
        rewards, steps = [], 0
        while env.agents:
            *_, rew, term, trunc, info = (None, *env.step({"pursuer": np.zeros(2)}))
            rewards.append(rew["pursuer"])
            steps += 1
        metrics = info["pursuer"]
        assert metrics["captured"] and metrics["T_cap"] == pytest.approx(0.90)
        if mode == "intercept":
            assert term["pursuer"] and steps == 90
            assert rewards[-1] > 9.0  # the capture reward
        else:
            assert trunc["pursuer"] and not term["pursuer"] and steps == 200
            assert max(rewards) < 0


def test_rewards_are_zero_sum_and_follow_the_weights():
    env = pursuit_v0.parallel_env(initial_state=FIG_4_6_INITIAL_STATE, energy_weight=0.5,
                                  range_weight=0.25)
    env.reset(seed=0)
    obs, rew, *_ = env.step({"pursuer": np.array([0.1, 0.2]), "target": np.array([0.0, 0.0])})
    assert rew["pursuer"] == pytest.approx(-rew["target"])
    expected = -0.5 * (1.0**2 + 2.0**2) * 0.01 - 0.25 * 2.0**2 * 0.01
    assert rew["pursuer"] == pytest.approx(expected)


def test_scripted_targets_follow_their_equations():
    cfg = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, target="sinusoid")
    batch = PursuitBatch(cfg, 1)
    batch.reset(seed=0)
    for _ in range(30):
        t = batch.time[0]
        batch.step(np.zeros((1, 2)))
        expected = 0.5 * np.array([np.sin(0.4 * np.pi * t + 0.3 * np.pi),
                                   np.sin(np.pi * t + 0.4 * np.pi)])
        np.testing.assert_allclose(batch.target_accel[0], expected)
    evasive = PursuitBatch(dataclasses.replace(cfg, target="evasive"), 1)
    evasive.reset(seed=0)
    for _ in range(30):
        x3, e_r = evasive.state[0, 2], evasive.e_r.copy()
        evasive.step(np.zeros((1, 2)))
        np.testing.assert_allclose(inertial_to_los(evasive.target_accel, e_r)[0],
                                   [0.5, 0.5 * np.sign(x3)])  # (4.32)
    rand = PursuitBatch(dataclasses.replace(cfg, target="random"), 16)
    rand.reset(seed=0)
    norms = []
    for _ in range(300):
        rand.step(np.zeros((16, 2)))
        norms.append(np.linalg.norm(rand.target_accel, axis=-1))
    assert np.max(norms) <= 0.5 + 1e-12 and np.std(norms) > 0.05


def test_agent_target_acceleration_is_bounded_by_u_T():
    cfg = PursuitConfig(initial_state=FIG_4_6_INITIAL_STATE, target="agent",
                        target_accel_limit=0.3)
    batch = PursuitBatch(cfg, 1)
    batch.reset(seed=0)
    e_r = batch.e_r.copy()
    batch.step(np.zeros((1, 2)), np.array([[5.0, 5.0]]))
    assert np.linalg.norm(batch.target_accel) == pytest.approx(0.3)
    # Pushing "radially" in its own frame moves the target away from the pursuer.
    e_theta = np.array([-e_r[0, 1], e_r[0, 0]])
    np.testing.assert_allclose(batch.target_accel[0] / 0.3, -(e_r[0] + e_theta) / np.sqrt(2))


def test_hovercraft_noise_has_the_table_4_1_statistics():
    cfg = PursuitConfig(noise="hovercraft", target="constant_velocity")
    batch = PursuitBatch(cfg, 64)
    batch.reset(seed=0)
    errors = []
    for _ in range(200):
        batch.step(np.zeros((64, 2)))
        errors.append(batch.measured - batch.state)
    errors = np.concatenate(errors)
    np.testing.assert_allclose(errors.mean(0), HOVERCRAFT.mean, atol=0.01)
    np.testing.assert_allclose(errors.std(0), HOVERCRAFT.std, rtol=0.03)
    obs = batch.observations()
    np.testing.assert_array_equal(obs[:, 0, :3], batch.measured)
    np.testing.assert_array_equal(obs[:, 1, :3], batch.state)
    np.testing.assert_array_equal(PursuitConfig(noise=GaussianNoise((0, 0, 0), (0, 0, 1))).noise,
                                  GaussianNoise((0, 0, 0), (0, 0, 1)))


def test_seeding_is_deterministic_and_seeds_differ():
    def run(seed):
        env = PursuitEnv(noise="hovercraft", target="random")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(50):
            out.append(env.step(np.array([0.2, -0.1]))[0])
        return np.array(out)

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_info_carries_true_and_measured_state_and_final_metrics():
    env = PursuitEnv(noise="hovercraft", max_time=0.05)
    _, info = env.reset(seed=0)
    assert set(info) >= {"state", "measured", "time"}
    assert not np.array_equal(info["state"], info["measured"])
    for _ in range(5):
        *_, truncated, info = env.step(np.zeros(2))
    assert truncated and set(info) >= {"T_cap", "mu_max", "U_max", "E_mu", "E_tot",
                                       "J", "captured", "E_tot_applied"}


def test_rgb_array_rendering_is_headless():
    env = pursuit_v0.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(20):
        env.step({a: env.action_space(a).sample() for a in env.agents})
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8 and frame.std() > 0
    gym_env = gymnasium.make("mozzie/Pursuit-v0", render_mode="rgb_array")
    gym_env.reset(seed=0)
    assert gym_env.render().shape == (480, 480, 3)
    env.close()


def test_docstring_documents_every_parameter_and_observation_index():
    doc = pursuit_v0.__doc__
    for name in PursuitConfig.field_names():
        assert re.search(rf"^\s+{name}\s", doc, re.MULTILINE), name
    obs_rows = re.findall(r"^\s+(\d)\s{2,}", doc.split("Observation space")[1].split("Action")[0],
                          re.MULTILINE)
    assert [int(i) for i in obs_rows] == list(range(PursuitEnv().observation_space.shape[0]))


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, name", [
    ({"dt": 0}, "dt"), ({"dt": -0.1}, "dt"), ({"capture_radius": -1}, "capture_radius"),
    ({"latency": -0.1}, "latency"), ({"noise": "loud"}, "noise"), ({"mode": "chase"}, "mode"),
    ({"target": "bird"}, "target"), ({"accel_limit": 0}, "accel_limit"),
    ({"max_time": float("nan")}, "max_time"), ({"command_limit": -2}, "command_limit"),
    ({"initial_range": (3, 1)}, "initial_range"), ({"saturation": "soft"}, "saturation"),
    ({"initial_state": {"positions": [[0, 0]], "velocities": [[0, 0], [0, 0]]}},
     "initial_state.positions"),
    ({"wind": 3}, "wind"),
])
def test_invalid_configuration_raises_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        pursuit_v0.parallel_env(**kwargs)
    with pytest.raises(ValueError, match=re.escape(name)):
        gymnasium.make("mozzie/Pursuit-v0", **kwargs)


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]),
                                 np.zeros(3), "fast"])
def test_bad_actions_raise_naming_the_agent(bad):
    env = pursuit_v0.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="'target'"):
        env.step({"pursuer": np.zeros(2), "target": bad})
    with pytest.raises(ValueError, match="'pursuer'"):
        _step_gym(bad)


def _step_gym(action):
    env = PursuitEnv()
    env.reset(seed=0)
    env.step(action)


def test_missing_action_and_step_before_reset():
    env = pursuit_v0.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"pursuer": np.zeros(2), "target": np.zeros(2)})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="'target'"):
        env.step({"pursuer": np.zeros(2)})
    with pytest.raises(RuntimeError, match="reset"):
        PursuitBatch(PursuitConfig(), 2).step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="pursuer"):
        PursuitVectorEnv(num_envs=2).step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="target='agent'"):
        gymnasium.make("mozzie/Pursuit-v0", target="agent")
    with pytest.raises(ValueError, match="num_envs"):
        PursuitBatch(PursuitConfig(), 0)
