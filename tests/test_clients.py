"""Conformance: every environment driven through third-party clients, unmodified.

PettingZoo's and Gymnasium's own checkers, Stable-Baselines3, SuperSuit, TorchRL, Tianshou and
RLlib each run every face they support: ``pursuit_v0`` with a learning and with a scripted
target, ``guardians_v1``, ``guardians_vs_intruders_v1`` and Gymnasium's ``mozzie/Pursuit-v0``.
The clients come with the ``clients`` extra (part of ``dev``); a client that is not installed
skips its tests, naming it. Every training run is a few hundred steps: these tests check that the
client accepts the environment (spaces, dones, infos, agents leaving), not that it learns.
"""

from __future__ import annotations

import importlib
import os
import types

import gymnasium
import numpy as np
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    performance_benchmark,
    render_test,
    seed_test,
    state_test,
)

import mozzie_envs  # noqa: F401  (registers the ids)
from mozzie_envs import guardians_v1, guardians_vs_intruders_v1, pursuit_v0
from mozzie_envs.guardians import GuardiansConfig
from mozzie_envs.pursuit.gym_env import PursuitEnv

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # render_test opens a "human" window

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}
#: A strong swarm (Γ = 4.5), so that captures, and hence agents leaving, happen.
STRONG = GuardiansConfig.from_nondimensional(4.5, 0.5, n_guardians=6, **SHORT)
#: Two learning intruders: intruder_0 leaves the area at t ≈ 2 s while the game goes on.
LEAVER = {**SHORT, "n_guardians": 3, "n_intruders": 2,
          "intruder_schedule": {"arrival_times": [1.0, 4.0], "azimuths": [0.0, np.pi]}}

#: The PettingZoo faces and the configurations they are checked in: (module, keywords).
PETTINGZOO = {
    "pursuit": (pursuit_v0, {}),
    "pursuit_noisy_latency": (pursuit_v0, {"noise": "hovercraft", "latency": 0.05,
                                           "accel_limit": 1.0}),
    "pursuit_scripted_random": (pursuit_v0, {"target": "random", "mode": "tracking",
                                             "max_time": 3.0}),
    "pursuit_scripted_evasive": (pursuit_v0, {"target": "evasive", "saturation": "component",
                                              "accel_limit": 2.0}),
    "guardians": (guardians_v1, SHORT),
    "guardians_alert": (guardians_v1, {**SHORT, "alert": True, "alert_drop": 0.2,
                                       "alert_delay": 2, "phi1": 150, "phi2": 90}),
    "guardians_hold": (guardians_v1, {**SHORT, "capture": "hold", "latency": 0.06,
                                      "k_neighbors": 3, "n_intruders": 2}),
    "guardians_full_observation": (guardians_v1, {**SHORT, "full_observation": True,
                                                  "accel_bias": 0.3, "n_guardians": 4}),
    "guardians_strong": (guardians_v1, {"config": STRONG}),
    "game": (guardians_vs_intruders_v1, SHORT),
    "game_alert": (guardians_vs_intruders_v1, {**SHORT, "n_intruders": 2, "alert": True,
                                               "eta": 2.0, "payoff_tau": 5.0}),
    "game_strong": (guardians_vs_intruders_v1, {"config": GuardiansConfig.from_nondimensional(
        4.5, 0.5, n_guardians=6, **{**guardians_vs_intruders_v1.DEFAULTS, **SHORT})}),
    "game_strong_alert": (guardians_vs_intruders_v1, {"config": GuardiansConfig.from_nondimensional(
        4.5, 0.5, n_guardians=6, **{**guardians_vs_intruders_v1.DEFAULTS, **SHORT,
                                    "n_intruders": 2, "alert": True, "eta": 2.0,
                                    "payoff_tau": 5.0})}),
    "game_leaver": (guardians_vs_intruders_v1, LEAVER),
}
#: One configuration per face, for the heavier clients.
FACES = {name: PETTINGZOO[name] for name in
         ("pursuit", "pursuit_scripted_random", "guardians_strong", "game_leaver")}


def _keywords(name: str, extra: dict) -> tuple:
    mod, kwargs = PETTINGZOO[name]
    if "max_cycles" in extra:  # the shorter horizon replaces the configuration's
        kwargs = {k: v for k, v in kwargs.items() if k != "max_time"}
    return mod, {**kwargs, **extra}


def make_parallel(name: str, **extra):
    mod, kwargs = _keywords(name, extra)
    return mod.parallel_env(**kwargs)


def make_aec(name: str, **extra):
    mod, kwargs = _keywords(name, extra)
    return mod.env(**kwargs)


# ------------------------------------------------------------------------------ PettingZoo
@pytest.mark.parametrize("name", PETTINGZOO)
def test_pettingzoo_api_tests(name):
    parallel_api_test(make_parallel(name), num_cycles=300)
    api_test(make_aec(name), num_cycles=200)


@pytest.mark.parametrize("name", PETTINGZOO)
def test_pettingzoo_seed_tests(name):
    # PettingZoo >= 1.28 compares the infos too, through to the end of an episode.
    parallel_seed_test(lambda: make_parallel(name), num_cycles=300)
    seed_test(lambda: make_aec(name), num_cycles=50)


@pytest.mark.parametrize("mod", [pursuit_v0, guardians_v1, guardians_vs_intruders_v1],
                         ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_pettingzoo_max_cycles_test(mod):
    max_cycles_test(mod)


@pytest.mark.parametrize("name", FACES)
def test_pettingzoo_render_test(name):
    pytest.importorskip("pygame", reason="rendering needs the render extra (pygame-ce)")
    render_test(lambda render_mode: make_aec(name, render_mode=render_mode))


@pytest.mark.parametrize("name", FACES)
def test_pettingzoo_state_test(name):
    state_test(make_aec(name), make_parallel(name), num_cycles=20)


@pytest.mark.parametrize("name", FACES)
def test_pettingzoo_performance_benchmark(name, monkeypatch, capsys):
    # The benchmark runs for 5 s of wall time; a clock that advances 0.05 s a reading makes
    # that about 100 cycles, through several episodes of 20 steps (so resets too).
    bench = importlib.import_module("pettingzoo.test.performance_benchmark")
    ticks = iter(np.arange(0.0, 1e6, 0.05))
    monkeypatch.setattr(bench, "time", types.SimpleNamespace(time=lambda: float(next(ticks))))
    performance_benchmark(make_aec(name, max_cycles=20))
    assert "turns per second" in capsys.readouterr().out


# ------------------------------------------------------------------------------- Gymnasium
GYM_KWARGS = [{}, {"noise": "hovercraft", "latency": 0.05, "accel_limit": 1.0},
              {"target": "random", "mode": "tracking", "max_time": 3.0}]


@pytest.mark.parametrize("kwargs", GYM_KWARGS)
def test_gymnasium_check_env(kwargs):
    from gymnasium.utils.env_checker import check_env

    check_env(PursuitEnv(**kwargs), skip_render_check=True)
    check_env(gymnasium.make("mozzie/Pursuit-v0", **kwargs).unwrapped, skip_render_check=True)
    check_env(gymnasium.make("mozzie/Pursuit-v0", render_mode="rgb_array", **kwargs).unwrapped)


MODES = ["vector_entry_point", "sync", "async"]


@pytest.mark.parametrize("seed", [7, [7, 8, 9]], ids=["int", "list"])
@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_make_vec_in_every_mode(mode, seed):
    kwargs = {"target": "random", "max_cycles": 5}
    vec = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=3, vectorization_mode=mode, **kwargs)
    try:
        obs, infos = vec.reset(seed=seed)
        # Both seed forms mean sub-environment b is seeded 7 + b, as a single env would be.
        expected = np.stack([PursuitEnv(**kwargs).reset(seed=7 + b)[0] for b in range(3)])
        assert np.array_equal(obs, expected)
        assert vec.observation_space.contains(obs) and obs.shape == (3, 5)
        rng = np.random.default_rng(0)
        ended = np.zeros(3, bool)
        for _ in range(12):  # past the end of the 5-step episodes: autoreset in every mode
            obs, reward, terminated, truncated, infos = vec.step(
                rng.uniform(-1, 1, (3, 2)).astype(np.float32))
            assert obs.shape == (3, 5) and reward.shape == (3,) and np.isfinite(reward).all()
            ended |= terminated | truncated
        assert ended.all()
    finally:
        vec.close()


def test_gymnasium_vector_modes_agree_step_by_step():
    kwargs = {"target": "random", "max_cycles": 5, "noise": "hovercraft"}
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (12, 2, 2)).astype(np.float32)
    runs = {}
    for mode in MODES:
        vec = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=2, vectorization_mode=mode,
                                 **kwargs)
        out = [vec.reset(seed=[3, 4])[0]]
        out += [vec.step(a)[0] for a in actions]
        vec.close()
        runs[mode] = np.stack(out)
    np.testing.assert_allclose(runs["sync"], runs["vector_entry_point"], rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(runs["sync"], runs["async"])


# ------------------------------------------------------------------------- Stable-Baselines3
def test_sb3_check_env_and_a_short_ppo():
    sb3 = pytest.importorskip("stable_baselines3", reason="the train extra is not installed")
    from stable_baselines3.common.env_checker import check_env

    check_env(PursuitEnv(), warn=True)
    check_env(gymnasium.make("mozzie/Pursuit-v0", target="random", noise="hovercraft"))
    env = gymnasium.make("mozzie/Pursuit-v0", max_cycles=50)
    model = sb3.PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0,
                    device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)


# ---------------------------------------------------------------------------------- SuperSuit
@pytest.mark.parametrize("name", ["pursuit", "pursuit_scripted_random", "guardians"])
def test_supersuit_vec_env(name):
    # SuperSuit's vector env needs every agent to stay to the end of the episode, and its
    # black_death_v3 (3.11) never ends an episode (it ANDs terminations and truncations): the
    # guardians run a horizon (30 steps) that ends before any intruder arrives.
    ss = pytest.importorskip("supersuit", reason="the bench extra is not installed")
    env = make_parallel(name, max_cycles=30)
    n = len(env.possible_agents)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0,
                                base_class="stable_baselines3")
    obs = vec.reset()
    assert obs.shape == (2 * n, 5 if name.startswith("pursuit") else env.observation_space(
        env.possible_agents[0]).shape[0])
    dones = np.zeros(2 * n, bool)
    for _ in range(40):
        obs, rewards, done, infos = vec.step(np.zeros((2 * n, 2), np.float32))
        assert np.isfinite(obs).all() and np.isfinite(rewards).all() and len(infos) == 2 * n
        dones |= done.astype(bool)
    assert dones.all()
    vec.close()


# ------------------------------------------------------------------------------------ TorchRL
@pytest.mark.parametrize("name", FACES)
def test_torchrl_pettingzoo_wrapper_rollout(name):
    pz = pytest.importorskip("torchrl.envs.libs.pettingzoo",
                             reason="TorchRL is not installed (clients extra)")
    env = pz.PettingZooWrapper(make_parallel(name, max_cycles=60), use_mask=True, seed=0)
    td = env.rollout(150, break_when_any_done=False)
    assert td["next", "done"].any()
    for group, agents in env.group_map.items():
        reward = td["next", group, "reward"]
        assert reward.shape[-2:] == (len(agents), 1) and reward.isfinite().all()
        assert td[group, "observation"].isfinite().all()


def test_torchrl_mappo_iterations():
    torch = pytest.importorskip("torch")
    pz = pytest.importorskip("torchrl.envs.libs.pettingzoo",
                             reason="TorchRL is not installed (clients extra)")
    from tensordict.nn import NormalParamExtractor, TensorDictModule
    from torchrl.collectors import Collector
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    torch.manual_seed(0)
    env = pz.PettingZooWrapper(make_parallel("guardians_strong", max_cycles=40), use_mask=True,
                               seed=0)
    group = "guardian"
    n_agents = len(env.group_map[group])
    obs_dim = env.observation_spec[group, "observation"].shape[-1]
    act_spec = env.full_action_spec[group, "action"]
    mlp = {"n_agents": n_agents, "share_params": True, "depth": 1, "num_cells": 16}
    actor = TensorDictModule(
        torch.nn.Sequential(MultiAgentMLP(obs_dim, 2 * act_spec.shape[-1], centralised=False,
                                          **mlp), NormalParamExtractor()),
        in_keys=[(group, "observation")], out_keys=[(group, "loc"), (group, "scale")])
    policy = ProbabilisticActor(
        actor, spec=act_spec, in_keys=[(group, "loc"), (group, "scale")],
        out_keys=[(group, "action")], distribution_class=TanhNormal,
        distribution_kwargs={"low": act_spec.space.low, "high": act_spec.space.high},
        return_log_prob=True)
    critic = TensorDictModule(MultiAgentMLP(obs_dim, 1, centralised=True, **mlp),
                              in_keys=[(group, "observation")], out_keys=[(group, "state_value")])
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, entropy_coeff=0.0)
    loss.set_keys(reward=(group, "reward"), action=(group, "action"),
                  value=(group, "state_value"), done=(group, "done"),
                  terminated=(group, "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.9)
    optim = torch.optim.Adam(loss.parameters(), 1e-3)
    collector = Collector(env, policy, frames_per_batch=60, total_frames=180)
    iterations = 0
    for batch in collector:
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)
        out = loss(batch.reshape(-1))
        total = out["loss_objective"] + out["loss_critic"]
        assert total.isfinite()
        optim.zero_grad()
        total.backward()
        optim.step()
        iterations += 1
    collector.shutdown()
    assert iterations == 3


# ---------------------------------------------------------------------------------- Tianshou
@pytest.mark.parametrize("name", ["pursuit", "pursuit_scripted_random", "guardians_strong"])
def test_tianshou_pettingzoo_env_ppo(name):
    # Tianshou's PettingZooEnv needs every agent to share one pair of spaces, which the
    # two-team game (guardians and intruders observe differently) does not.
    pytest.importorskip("tianshou", reason="Tianshou is not installed (clients extra)")
    import torch
    from tianshou.algorithm import PPO
    from tianshou.algorithm.modelfree.reinforce import ProbabilisticActorPolicy
    from tianshou.algorithm.multiagent.marl import MultiAgentOnPolicyAlgorithm
    from tianshou.algorithm.optim import AdamOptimizerFactory
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv, PettingZooEnv
    from tianshou.trainer import OnPolicyTrainerParams
    from tianshou.utils.net.common import Net
    from tianshou.utils.net.continuous import ContinuousActorProbabilistic, ContinuousCritic

    torch.manual_seed(0)

    def make():
        return PettingZooEnv(make_aec(name, max_cycles=30))

    env = make()
    obs_space, act_space = env.observation_space, env.action_space

    def ppo():
        net = Net(state_shape=obs_space.shape, hidden_sizes=(16,))
        actor = ContinuousActorProbabilistic(preprocess_net=net, action_shape=act_space.shape,
                                             unbounded=True)
        critic = ContinuousCritic(preprocess_net=Net(state_shape=obs_space.shape,
                                                     hidden_sizes=(16,)))
        policy = ProbabilisticActorPolicy(
            actor=actor, dist_fn=lambda loc_scale: torch.distributions.Independent(
                torch.distributions.Normal(*loc_scale), 1),
            action_space=act_space, observation_space=obs_space)
        return PPO(policy=policy, critic=critic, optim=AdamOptimizerFactory(lr=1e-3))

    algorithm = MultiAgentOnPolicyAlgorithm(algorithms=[ppo() for _ in env.agents], env=env)
    train_envs = DummyVectorEnv([make, make])
    collector = Collector(algorithm, train_envs, VectorReplayBuffer(400, 2),
                          raise_on_nan_in_buffer=True)
    result = algorithm.run_training(OnPolicyTrainerParams(
        training_collector=collector, max_epochs=1, epoch_num_steps=200,
        collection_step_num_env_steps=100, batch_size=50, update_step_num_repetitions=1,
        test_in_training=False, verbose=False, show_progress=False))
    assert result.best_reward is not None
    assert collector.collect_step >= 200 // len(env.agents)


# ------------------------------------------------------------------------------------- RLlib
@pytest.mark.parametrize("name", ["pursuit", "pursuit_scripted_random", "guardians_strong",
                                  "game_leaver"])
def test_rllib_one_training_iteration(name, ray_session):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    env_name = f"mozzie_{name}"
    register_env(env_name, lambda _: ParallelPettingZooEnv(make_parallel(name, max_cycles=40)))
    agents = make_parallel(name).possible_agents
    # One policy per kind of agent: the teams observe differently.
    kinds = sorted({a.split("_")[0] for a in agents})
    config = (PPOConfig()
              .environment(env_name)
              .multi_agent(policies=set(kinds),
                           policy_mapping_fn=lambda agent_id, *_, **__: agent_id.split("_")[0])
              .env_runners(num_env_runners=0, rollout_fragment_length=50)
              .training(train_batch_size_per_learner=100, minibatch_size=50, num_epochs=1)
              .rl_module(model_config={"fcnet_hiddens": [16]})
              .debugging(seed=0))
    algo = config.build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 100
