"""The Stable-Baselines3 face: SharedVecEnv's VecEnv contract, in the manner of SB3's
``tests/test_vec_envs.py`` (checked against the batched cores stepped directly)."""

from __future__ import annotations

import re

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common import env_checker  # noqa: E402
from stable_baselines3.common.vec_env import (  # noqa: E402
    VecCheckNan,
    VecEnv,
    VecMonitor,
    VecNormalize,
)

from mozzie_baselines.guardians import RandomSwarming  # noqa: E402
from mozzie_envs import analysis  # noqa: E402
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig, layout  # noqa: E402
from mozzie_envs.pursuit import PursuitBatch, PursuitConfig  # noqa: E402
from mozzie_envs.sb3 import FrozenPolicy, SharedVecEnv  # noqa: E402

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}
SMALL = GuardiansConfig(n_guardians=3, k_neighbors=3, **SHORT)
# Γ = 4.5: pursuing guardians capture, so guardians retire and intruders leave mid-episode.
STRONG = GuardiansConfig.from_nondimensional(4.5, 0.5, n_guardians=3, n_intruders=2,
                                             k_neighbors=4, intruder_k_neighbors=4, **SHORT)
STRONG_AGENTS = GuardiansConfig.from_nondimensional(
    4.5, 0.5, n_guardians=3, n_intruders=2, k_neighbors=4, intruder_k_neighbors=4,
    intruders="agents", **SHORT)
# Closing at full command from 0.3–2 m: some envs intercept, the others reach max_time.
QUICK_PURSUIT = PursuitConfig(initial_range=(0.3, 2.0), max_time=0.5, initial_target_speed=0.0,
                              target="constant_velocity")


def pursue(cfg: GuardiansConfig):
    """Guardians that wait and pursue a recognised intruder with (5.5): (..., D) → (..., 2)."""
    def act(obs: np.ndarray) -> np.ndarray:
        view = layout.unpack(np.asarray(obs, dtype=float))
        flagged = view.recognised
        slot = np.argmax(flagged, axis=-1)[..., None, None]
        r = np.take_along_axis(view.rel_pos, slot, axis=-2)[..., 0, :]
        v = np.take_along_axis(view.rel_vel, slot, axis=-2)[..., 0, :]
        force = analysis.pursuit_force(r, v, cfg.certificate_gain, 8.0, cfg.accel_limit)
        return np.where(flagged.any(-1)[..., None], force / cfg.accel_limit, 0.0)
    return act


def zeros_policy(obs: np.ndarray) -> np.ndarray:
    """A scripted opponent that never accelerates (intruders then fly straight through O)."""
    return np.zeros(obs.shape[:-1] + (2,))


def guardian_actions(venv: SharedVecEnv, obs: np.ndarray) -> np.ndarray:
    """The pursuing guardians' actions for the VecEnv's rows."""
    B, N = venv.num_batch_envs, venv.agents_per_env
    return pursue(venv.config)(obs.reshape(B, N, -1)).reshape(B * N, -1)


# ------------------------------------------------------------------------- shapes and spaces
CASES = {
    "guardians": (SMALL, "guardians", None, 3, 4 + 7 * 3, 2),
    "guardians_alert": (GuardiansConfig(n_guardians=2, k_neighbors=2, alert=True, **SHORT),
                        None, None, 2, 4 + 7 * 2, 3),
    "guardians_vs_agents": (STRONG_AGENTS, "guardians", zeros_policy, 3, 4 + 7 * 4, 2),
    "intruders": (STRONG_AGENTS, "intruders", zeros_policy, 2, 6 + 7 * 4, 2),
    "pursuer": (PursuitConfig(), None, None, 1, 5, 2),
    "target": (PursuitConfig(target="agent"), "target", lambda o: np.zeros((len(o), 2)), 1, 5, 2),
}


@pytest.mark.parametrize("name", CASES)
def test_shapes_spaces_and_step_return(name):
    cfg, team, opponent, n, obs_dim, act_dim = CASES[name]
    venv = SharedVecEnv(cfg, 4, team=team, opponent=opponent, seed=0)
    assert isinstance(venv, VecEnv)
    assert venv.num_envs == 4 * n and venv.agents_per_env == n and venv.num_batch_envs == 4
    assert venv.observation_space.shape == (obs_dim,)
    assert venv.observation_space.dtype == np.float32
    assert venv.action_space.shape == (act_dim,)
    assert np.all(venv.action_space.low == -1) and np.all(venv.action_space.high == 1)
    obs = venv.reset()
    assert obs.shape == (4 * n, obs_dim) and obs.dtype == np.float32
    assert len(venv.reset_infos) == venv.num_envs
    actions = np.stack([venv.action_space.sample() for _ in range(venv.num_envs)])
    obs, rewards, dones, infos = venv.step(actions)
    assert obs.shape == (4 * n, obs_dim) and obs.dtype == np.float32
    assert rewards.shape == (4 * n,) and rewards.dtype == np.float32
    assert dones.shape == (4 * n,) and dones.dtype == bool
    assert isinstance(infos, list) and len(infos) == venv.num_envs
    assert all(info["alive"] is True and info["TimeLimit.truncated"] is False for info in infos)
    # step_async/step_wait is the same as step.
    venv.step_async(actions)
    assert venv.step_wait()[0].shape == obs.shape
    venv.close()


def test_step_contract_errors():
    venv = SharedVecEnv(SMALL, 2)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((6, 2)))
    venv.reset()
    with pytest.raises(RuntimeError, match="step_async"):
        venv.step_wait()
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.zeros((5, 2)))
    bad = np.zeros((6, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="actions"):
        venv.step(bad)
    venv.step(np.full((6, 2), 5.0))  # out of range: clipped by the core, as in the other faces


# ------------------------------------------------------------- equivalence with the cores
def _reference_guardians(cfg, B, seed, actions_seq):
    """Step a GuardiansBatch directly with DummyVecEnv's same-step autoreset."""
    core = GuardiansBatch(cfg, B)
    obs = core.reset(seed=seed)
    out = [obs]
    for actions in actions_seq:
        r = core.step(actions)
        done = r.terminated | r.truncated
        terminal = r.obs.copy()
        obs = core.reset(envs=done) if done.any() else r.obs
        out.append((obs, r.reward, done, r.truncated, terminal))
    return out


def test_stepping_the_vec_env_equals_stepping_the_core():
    cfg = GuardiansConfig(n_guardians=3, k_neighbors=3, max_time=0.3, alert=True, alert_drop=0.3,
                          **SHORT)
    B, N, steps = 3, 3, 40  # 15-step episodes: two autoresets
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(steps, B, N, 3)).astype(np.float32)  # as SB3 sends
    expected = _reference_guardians(cfg, B, 11, actions.astype(np.float64))
    venv = SharedVecEnv(cfg, B)
    venv.seed(11)
    np.testing.assert_array_equal(venv.reset(), expected[0].astype(np.float32).reshape(B * N, -1))
    resets = 0
    for k in range(steps):
        obs, rewards, dones, infos = venv.step(actions[k].reshape(B * N, 3))
        ref_obs, ref_reward, ref_done, ref_trunc, ref_terminal = expected[k + 1]
        np.testing.assert_array_equal(obs, ref_obs.astype(np.float32).reshape(B * N, -1))
        np.testing.assert_array_equal(rewards, np.repeat(ref_reward, N).astype(np.float32))
        np.testing.assert_array_equal(dones, np.repeat(ref_done, N))
        for row in np.flatnonzero(dones):
            b, i = divmod(row, N)
            # The real last observation, and the next one is the reset observation.
            np.testing.assert_array_equal(infos[row]["terminal_observation"],
                                          ref_terminal[b, i].astype(np.float32))
            assert infos[row]["TimeLimit.truncated"] == bool(ref_trunc[b])
            assert "metrics" in infos[row]
            resets += 1
    assert resets == 2 * B * N


def test_pursuit_equivalence_terminal_observation_and_reset_obs_per_env():
    B, steps, seed = 6, 70, 3
    venv = SharedVecEnv(QUICK_PURSUIT, B, seed=seed)
    obs = venv.reset()
    # Environment b is seeded seed + b: equal to a single-env core with that seed.
    singles = [PursuitBatch(QUICK_PURSUIT, 1) for _ in range(B)]
    first = np.concatenate([s.reset(seed=seed + b)[:, 0] for b, s in enumerate(singles)])
    np.testing.assert_array_equal(obs, first.astype(np.float32))
    kinds = set()
    for _ in range(steps):
        obs, rewards, dones, infos = venv.step(np.tile([1.0, 0.0], (B, 1)))
        for b, single in enumerate(singles):
            r = single.step(np.array([[1.0, 0.0]]))
            assert rewards[b] == np.float32(r.reward[0, 0])
            assert dones[b] == bool(r.terminated[0] | r.truncated[0])
            if dones[b]:
                np.testing.assert_array_equal(infos[b]["terminal_observation"],
                                              r.obs[0, 0].astype(np.float32))
                assert infos[b]["TimeLimit.truncated"] == bool(r.truncated[0])
                assert infos[b]["metrics"]["captured"] == bool(r.terminated[0])
                kinds.add("truncated" if r.truncated[0] else "terminated")
                np.testing.assert_array_equal(obs[b], single.reset()[0, 0].astype(np.float32))
            else:
                np.testing.assert_array_equal(obs[b], r.obs[0, 0].astype(np.float32))
    assert kinds == {"truncated", "terminated"}


# ---------------------------------------------------------------- truncation vs termination
def _run_to_first_end(venv, policy=None, limit=2000):
    obs = venv.reset()
    for _ in range(limit):
        actions = np.zeros((venv.num_envs, 2)) if policy is None else policy(venv, obs)
        obs, rewards, dones, infos = venv.step(actions)
        if dones.any():
            return obs, rewards, dones, infos
    raise AssertionError("no episode ended")


def test_truncation_sets_timelimit_truncated_and_every_row_is_done_together():
    # The ring start is the same every episode, so the new episode's first observation is known.
    cfg = GuardiansConfig(n_guardians=3, k_neighbors=3, max_time=0.2, initial_layout="ring",
                          **SHORT)
    venv = SharedVecEnv(cfg, 2, seed=0)
    obs, _, dones, infos = _run_to_first_end(venv)
    assert venv.batch.steps.tolist() == [0, 0]  # both reset in the same step
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == (4 + 7 * 3,)
        assert info["metrics"]["J_G"] == pytest.approx(-info["metrics"]["J_I"])
    np.testing.assert_array_equal(obs, GuardiansBatch(cfg, 2).reset(seed=0)
                                  .astype(np.float32).reshape(6, -1))


def test_termination_is_not_a_truncation():
    # The default horizon outlasts the pass: the episode ends when the intruder is gone.
    venv = SharedVecEnv(SMALL, 2, seed=0)
    _, _, dones, infos = _run_to_first_end(venv)
    ended = np.flatnonzero(dones)
    assert ended.size % 3 == 0
    for b in set(ended // 3):
        assert dones[3 * b:3 * b + 3].all()  # every row of that environment, together
    for row in ended:
        assert infos[row]["TimeLimit.truncated"] is False
        assert infos[row]["metrics"]["gone"].tolist() == [True]


# -------------------------------------------------------------------------------- seeding
def _trajectory(venv, steps=30):
    rng = np.random.default_rng(0)
    out = [venv.reset()]
    for _ in range(steps):
        out.append(venv.step(rng.uniform(-1, 1, (venv.num_envs, 2)))[0])
    return np.stack(out)


def test_seed_is_applied_at_the_next_reset_only():
    venv = SharedVecEnv(STRONG_AGENTS, 3, team="intruders", opponent=pursue(STRONG_AGENTS))
    assert venv.seed(7) == [7, 7, 8, 8, 9, 9]  # rows b·N + i get seed + b
    with pytest.raises(RuntimeError, match="reset"):  # seeding does not reset
        venv.step(np.zeros((6, 2)))
    first = _trajectory(venv)
    core = GuardiansBatch(STRONG_AGENTS, 3)
    core.reset(seed=7)
    np.testing.assert_array_equal(venv.get_attr("arrival_time")[0], core.arrival_time)
    assert venv._seeds == [None] * 6  # used once
    again = _trajectory(venv)  # no seed: each env continues its own stream
    assert not np.array_equal(first, again)
    venv.seed(7)
    np.testing.assert_array_equal(_trajectory(venv), first)
    venv.seed(8)
    assert not np.array_equal(_trajectory(venv), first)
    same = SharedVecEnv(STRONG_AGENTS, 3, team="intruders", opponent=pursue(STRONG_AGENTS),
                        seed=7)
    np.testing.assert_array_equal(_trajectory(same), first)


def test_noisy_pursuit_trajectories_follow_the_seed():
    cfg = PursuitConfig(noise="hovercraft", target="random", max_time=0.1)
    a, b = SharedVecEnv(cfg, 4), SharedVecEnv(cfg, 4)
    a.seed(3)
    b.seed(3)
    np.testing.assert_array_equal(_trajectory(a), _trajectory(b))
    a.seed(3)
    b.seed(4)
    assert not np.array_equal(_trajectory(a), _trajectory(b))


def test_scripted_guardian_opponent_is_bound_and_reset_with_the_seed():
    policy = RandomSwarming(k_r=0.3)  # unbound: the VecEnv binds it to the config
    venv = SharedVecEnv(STRONG_AGENTS, 2, team="intruders", opponent=policy, seed=5)
    assert policy.config is STRONG_AGENTS
    first = _trajectory(venv, 20)
    venv.seed(5)
    np.testing.assert_array_equal(_trajectory(venv, 20), first)


# ------------------------------------------------------------------------ leaving agents
def _check_leaving_rule(venv, policy, steps):
    """Run ``steps`` and check the documented rule for agents that leave mid-episode."""
    B, N = venv.num_batch_envs, venv.agents_per_env
    obs = venv.reset()
    absent = np.zeros(B * N, bool)
    seen_absent = seen_return = 0
    for _ in range(steps):
        was_absent = absent.copy()
        obs, rewards, dones, infos = venv.step(policy(venv, obs))
        env_ended = np.array([any("metrics" in infos[b * N + i] for i in range(N))
                              for b in range(B)])
        for row in range(B * N):
            b, i = divmod(row, N)
            info = infos[row]
            assert info["alive"] is (not was_absent[row])
            if was_absent[row]:  # absent: zero reward, never done again, zeros until reset
                seen_absent += 1
                assert rewards[row] == 0 and not dones[row] and "left" not in info
                if env_ended[b]:
                    assert np.any(obs[row] != 0)  # the first observation of the new episode
                    absent[row] = False
                    seen_return += 1
                else:
                    assert not np.any(obs[row])
            elif info.get("left"):  # leaves now: done, with its real last observation
                assert dones[row] and info["TimeLimit.truncated"] is False
                assert np.any(info["terminal_observation"] != 0)
                if not env_ended[b]:
                    assert not np.any(obs[row]) and "metrics" not in info
                    absent[row] = True
            else:
                assert dones[row] == env_ended[b]  # the rows in the game end together
    return seen_absent, seen_return


def test_retired_guardians_are_done_then_absent_until_their_env_resets():
    venv = SharedVecEnv(STRONG, 6, seed=0)
    seen_absent, seen_return = _check_leaving_rule(venv, guardian_actions, 400)
    assert seen_absent > 0 and seen_return > 0


def test_retired_guardian_terminal_observation_is_its_last_real_observation():
    venv = SharedVecEnv(STRONG, 6, seed=0)
    obs = venv.reset()
    for _ in range(400):
        obs, _, dones, infos = venv.step(guardian_actions(venv, obs))
        rows = [r for r in np.flatnonzero(dones) if "metrics" not in infos[r]]
        if rows:
            b, i = divmod(rows[0], 3)
            assert venv.get_attr("retired")[0][b, i]
            np.testing.assert_array_equal(infos[rows[0]]["terminal_observation"],
                                          venv.batch.observations()[b, i].astype(np.float32))
            return
    raise AssertionError("no guardian retired mid-episode")


def test_resolved_learning_intruders_leave_by_the_same_rule():
    venv = SharedVecEnv(STRONG_AGENTS, 6, team="intruders", opponent=pursue(STRONG_AGENTS),
                        seed=0)
    seen_absent, seen_return = _check_leaving_rule(
        venv, lambda v, o: np.zeros((v.num_envs, 2)), 400)
    assert seen_absent > 0 and seen_return > 0


# ----------------------------------------------------------- get_attr / set_attr / methods
def test_get_attr_set_attr_env_method_and_friends():
    venv = SharedVecEnv(SMALL, 2)
    venv.reset()
    assert venv.get_attr("config") == [SMALL] * 6
    assert venv.get_attr("config", indices=[0, 4]) == [SMALL] * 2
    assert venv.get_attr("n_guardians", indices=np.int64(5)) == [3]
    assert venv.get_attr("team") == ["guardians"] * 6
    assert venv.get_attr("render_mode") == [None] * 6
    assert venv.has_attr("retired") and not venv.has_attr("no_such_attribute")
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    with pytest.raises(ValueError, match="indices"):
        venv.get_attr("config", indices=[6])
    venv.set_attr("note", 3)
    assert venv.batch.note == 3 and venv.get_attr("note", 1) == [3]
    with pytest.raises(ValueError, match="indices"):
        venv.set_attr("note", 4, indices=[0])
    metrics = venv.env_method("metrics", indices=[1, 2])
    assert len(metrics) == 2 and metrics[0] is metrics[1]
    assert set(metrics[0]) >= {"captured", "gone", "payoff"}
    assert venv.env_method("observations")[0].shape == (2, 3, 4 + 7 * 3)
    with pytest.raises(ValueError, match="reset"):
        venv.env_method("reset")
    assert venv.env_is_wrapped(VecMonitor) == [False] * 6
    assert venv.render() is None and venv.get_images() == [None] * 6
    venv.set_options({})
    venv.reset()  # empty options are fine
    venv.set_options({"anything": 1})
    with pytest.raises(ValueError, match="options"):
        venv.reset()
    venv.reset()  # options were consumed


# ------------------------------------------------------------------- SB3 wrappers on top
def test_vec_monitor_records_every_row_episode():
    venv = VecMonitor(SharedVecEnv(QUICK_PURSUIT, 4, seed=1))
    venv.reset()
    returns, lengths, episodes = np.zeros(4), np.zeros(4, int), []
    for _ in range(120):
        _, rewards, dones, infos = venv.step(np.tile([1.0, 0.0], (4, 1)))
        returns += rewards
        lengths += 1
        for row in np.flatnonzero(dones):
            ep = infos[row]["episode"]
            assert ep["r"] == pytest.approx(returns[row], rel=1e-5)
            assert ep["l"] == lengths[row] <= 50
            episodes.append(ep)
            returns[row], lengths[row] = 0.0, 0
    assert len(episodes) >= 8 and venv.episode_count == len(episodes)


def test_vec_monitor_on_guardian_rows():
    cfg = GuardiansConfig(n_guardians=3, k_neighbors=3, max_time=0.2, **SHORT)
    venv = VecMonitor(SharedVecEnv(cfg, 2, seed=0))
    venv.reset()
    for _ in range(cfg.max_steps):
        _, _, dones, infos = venv.step(np.zeros((6, 2)))
    assert dones.all() and all(info["episode"]["l"] == cfg.max_steps for info in infos)


def test_sb3_checks_and_wrappers():
    # SB3 2.x ships check_env for gym.Env only (no VecEnv checker); run one if it appears.
    checker = getattr(env_checker, "check_vec_env", None)
    venv = SharedVecEnv(STRONG_AGENTS, 2, opponent=zeros_policy, seed=0)
    if checker is not None:
        checker(venv)
    wrapped = VecNormalize(VecCheckNan(venv, raise_exception=True))
    wrapped.reset()
    for _ in range(200):
        wrapped.step(np.random.default_rng(0).uniform(-1, 1, (6, 2)))


# --------------------------------------------------------------------------- PPO smoke
PPO_CASES = {
    "guardians": lambda: SharedVecEnv(GuardiansConfig(n_guardians=3, k_neighbors=3,
                                                      max_time=0.5, **SHORT), 2, seed=0),
    "intruders_vs_scripted": lambda: SharedVecEnv(
        STRONG_AGENTS, 2, team="intruders", opponent=pursue(STRONG_AGENTS), seed=0),
    "pursuer": lambda: SharedVecEnv(QUICK_PURSUIT, 4, seed=0),
}


@pytest.mark.parametrize("name", PPO_CASES)
def test_ppo_smoke(name):
    venv = VecMonitor(PPO_CASES[name]())
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256


def test_frozen_sb3_model_as_opponent():
    guardians = SharedVecEnv(STRONG_AGENTS, 2, opponent=zeros_policy)
    model = PPO("MlpPolicy", guardians, n_steps=32, batch_size=64, n_epochs=1, device="cpu")
    for opponent in (FrozenPolicy(model), model):  # a model is wrapped automatically
        venv = SharedVecEnv(STRONG_AGENTS, 3, team="intruders", opponent=opponent, seed=0)
        assert isinstance(venv.opponent, FrozenPolicy)
        venv.reset()
        for _ in range(5):
            venv.step(np.zeros((6, 2)))
    actions = FrozenPolicy(model)(np.zeros((4, 3, guardians.observation_space.shape[0])))
    assert actions.shape == (4, 3, 2)


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs, name", [
    ({"config": SMALL, "team": "swarm"}, "team"),
    ({"config": SMALL, "team": "intruders"}, "team"),  # scripted intruders cannot learn
    ({"config": SMALL, "opponent": zeros_policy}, "opponent"),  # nobody to play
    ({"config": STRONG_AGENTS}, "opponent"),  # learning intruders need a policy
    ({"config": STRONG_AGENTS, "team": "intruders"}, "opponent"),
    ({"config": STRONG_AGENTS, "opponent": 3}, "opponent"),
    ({"config": PursuitConfig(), "team": "target"}, "team"),
    ({"config": PursuitConfig(), "team": "guardians"}, "team"),
    ({"config": PursuitConfig(), "opponent": zeros_policy}, "opponent"),
    ({"config": PursuitConfig(target="agent")}, "opponent"),
    ({"config": SMALL, "num_envs": 0}, "num_envs"),
    ({"config": SMALL, "num_envs": -2}, "num_envs"),
    ({"config": SMALL, "num_envs": 1.5}, "num_envs"),
    ({"config": SMALL, "num_envs": True}, "num_envs"),
    ({"config": {"n_guardians": 3}}, "config"),
])
def test_bad_input_raises_naming_the_parameter(kwargs, name):
    kwargs = {"num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=re.escape(name)):
        SharedVecEnv(**kwargs)


def test_bad_opponent_output_raises():
    venv = SharedVecEnv(STRONG_AGENTS, 2, opponent=lambda o: np.zeros((2, 2)))
    venv.reset()
    with pytest.raises(ValueError, match="opponent"):
        venv.step(np.zeros((6, 2)))
