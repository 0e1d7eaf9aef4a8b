"""RLlib training (``mozzie_train.rllib``), its batched env (``mozzie_envs.rllib``) and the
ray-free loader of its exported actors (``mozzie_eval.benchmark.policies``).

The tests that need Ray skip without it (the dev environment); the loader and the settings are
tested in both environments. CI runs them in RLlib's environment with ``-k rllib``, so every
test's name says ``rllib``. Budgets are tiny: these tests check the plumbing (spaces, dones,
checkpoints, the exported actor equals the module), not learning.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from mozzie_envs.guardians import GuardiansConfig
from mozzie_envs.tasks import get_task
from mozzie_eval.benchmark.policies import RLlibActorPolicy, is_model_path, make_policy
from mozzie_train import rllib as train_rllib

TINY = {"train_batch": 60, "minibatch": 60, "epochs": 1, "hiddens": [16], "envs_per_runner": 2}
#: A strong swarm (Γ = 4.5) against two learning intruders that arrive early, so that agents
#: leave (captures) and episodes end within a short test.
SHORT_GAME = GuardiansConfig.from_nondimensional(
    4.5, 0.5, n_guardians=6, warmup=2.5, arrival_spread=1.0, intruder_distance=3.0,
    intruders="agents", n_intruders=2, reward="payoff", max_time=6.0)


def _tiny_actor(obs_size: int, act_size: int, team: str = "guardians") -> dict:
    import torch

    torch.manual_seed(0)
    hidden = torch.nn.Linear(obs_size, 8)
    head = torch.nn.Linear(8, 2 * act_size)
    return {"format": "mozzie-rllib-actor", "version": 1, "team": team,
            "task": "guardians-gamma0.9-v1", "obs_size": obs_size, "act_size": act_size,
            "low": [-1.0] * act_size, "high": [1.0] * act_size, "action_repeat": 5,
            "layers": [{"kind": "linear", "weight": hidden.weight.detach() * 5,
                        "bias": hidden.bias.detach()},
                       {"kind": "Tanh"},
                       {"kind": "linear", "weight": head.weight.detach() * 5,
                        "bias": head.bias.detach()}]}


# ----------------------------------------------------------------- no Ray needed
def test_rllib_exported_actor_loads_without_ray(tmp_path):
    torch = pytest.importorskip("torch")
    task = get_task("guardians-gamma0.9")
    obs_size = 4 + 7 * task.config.k_neighbors
    state = _tiny_actor(obs_size, 3)
    path = tmp_path / "mozzie_actors" / "guardians.pt"
    path.parent.mkdir()
    torch.save(state, path)
    assert is_model_path(tmp_path) and is_model_path(path)
    for spec in (path, tmp_path, str(tmp_path)):  # the actor file or its checkpoint folder
        policy = make_policy(spec, "guardians", task.config, action_repeat=2)
        assert isinstance(policy, RLlibActorPolicy)
        obs = np.random.default_rng(0).normal(0, 3, (4, 10, obs_size)).astype(np.float32)
        actions = policy(obs)
        assert actions.shape == (4, 10, 3)
        assert np.all(np.abs(actions) <= 1.0) and np.any(np.abs(actions) == 1.0)  # clipped
        with torch.no_grad():
            net = torch.nn.Sequential(torch.nn.Linear(obs_size, 8), torch.nn.Tanh(),
                                      torch.nn.Linear(8, 6))
            for module, layer in zip((net[0], net[2]), (state["layers"][0], state["layers"][2]),
                                     strict=True):
                module.weight.copy_(layer["weight"])
                module.bias.copy_(layer["bias"])
            mean = net(torch.from_numpy(obs)).numpy()[..., :3]
        np.testing.assert_allclose(actions, np.clip(mean, -1, 1), rtol=1e-6, atol=1e-6)
        held = policy(obs + 1.0)  # action_repeat=2: the second call holds the first action
        np.testing.assert_array_equal(held, actions)
    with pytest.raises(ValueError, match="no actor for team 'intruders'"):
        make_policy(tmp_path, "intruders")
    with pytest.raises(ValueError, match="trained for another task"):
        make_policy(path, "guardians", get_task("guardians-vs-intruders").with_config(
            k_neighbors=3).config)


def test_rllib_settings_bad_values_raise():
    assert train_rllib.check_settings({})["batched"] is True
    for key, value in (("iterations", 0), ("envs_per_runner", 0), ("lr", -1.0),
                       ("hiddens", []), ("gamma", 2.0), ("num_env_runners", -1),
                       ("batched", "yes")):
        with pytest.raises(ValueError, match=key):
            train_rllib.check_settings({key: value})
    with pytest.raises(ValueError, match="minibatch"):
        train_rllib.check_settings({"train_batch": 10, "minibatch": 20})
    with pytest.raises(ValueError, match="unknown"):
        train_rllib.check_settings({"learning_rate": 1e-3})


# ------------------------------------------------------------------------ with Ray
def _module_actions(checkpoint, team, obs):
    """The RLModule's deterministic action, restored from RLlib's own checkpoint files."""
    from ray.rllib.core.rl_module.rl_module import RLModule

    module = RLModule.from_checkpoint(
        checkpoint / "learner_group" / "learner" / "rl_module" / team)
    return train_rllib.deterministic_actions(module, obs.reshape(-1, obs.shape[-1]))


def test_rllib_train_guardians_batched_checkpoint_loads(ray_session, tmp_path):
    task = get_task("guardians-gamma0.9")
    out = tmp_path / "run"
    result = train_rllib.train(task.name, iterations=1, seed=0, out=out, **TINY)
    meta = json.loads((out / "run.json").read_text())
    assert meta["task"]["id"] == task.id and meta["settings"]["batched"] is True
    assert meta["versions"]["ray"] and result["env_steps"] >= TINY["train_batch"]
    checkpoint = result["checkpoint"]
    assert (checkpoint / "mozzie_actors" / "guardians.pt").is_file()
    policy = make_policy(out, "guardians", task.config, action_repeat=1)
    obs = np.random.default_rng(1).normal(0, 2, (3, 10, 4 + 7 * 10)).astype(np.float32)
    actions = policy(obs)
    assert actions.shape == (3, 10, 3) and np.all(np.abs(actions) <= 1.0)
    expected = np.clip(_module_actions(checkpoint, "guardians", obs), -1, 1).reshape(3, 10, 3)
    np.testing.assert_allclose(actions, expected, rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="already holds a checkpoint"):
        train_rllib.train(task.name, iterations=1, out=out, **TINY)


def test_rllib_train_game_plain_path_and_resume(ray_session, tmp_path):
    from mozzie_envs.rllib import learning_teams

    out = tmp_path / "game"
    teams = list(learning_teams("guardians-vs-intruders"))
    assert teams == ["guardians", "intruders"]
    first = train_rllib.train("guardians-vs-intruders", iterations=1, seed=3, out=out,
                              batched=False, **TINY)
    with pytest.raises(ValueError, match="cannot change"):
        train_rllib.train("guardians-vs-intruders", iterations=2, seed=3, out=out, resume=True,
                          hiddens=[32])
    second = train_rllib.train("guardians-vs-intruders", iterations=2, seed=3, out=out,
                               resume=True)
    assert second["iteration"] == 2 and second["env_steps"] > first["env_steps"]
    assert json.loads((out / "checkpoint.json").read_text())["iteration"] == 2
    lines = (out / "progress.jsonl").read_text().splitlines()
    assert [json.loads(line)["iteration"] for line in lines] == [1, 2]
    meta = json.loads((out / "run.json").read_text())
    assert len(meta["resumes"]) == 1 and meta["settings"]["batched"] is False
    task = get_task("guardians-vs-intruders")
    for team, (obs_space, act_space) in learning_teams(task).items():
        policy = make_policy(out, team, task.config)
        obs = np.zeros((2, 3) + obs_space.shape, np.float32)
        assert policy(obs).shape == (2, 3) + act_space.shape
    # The resumed run started from the first checkpoint's weights: restoring it into a fresh
    # algorithm gives the first export's actions.
    algo = train_rllib.build_config(task, train_rllib.check_settings(
        {**TINY, "batched": False}), 3).build_algo()
    try:
        algo.restore_from_path(str(first["checkpoint"].resolve()))
        obs = np.random.default_rng(2).normal(0, 2, (5,) + obs_space.shape).astype(np.float32)
        restored = train_rllib.deterministic_actions(algo.get_module("intruders"), obs)
    finally:
        algo.stop()
    exported = make_policy(first["checkpoint"], "intruders").actions(obs)
    np.testing.assert_allclose(exported, np.clip(restored, -1, 1), rtol=1e-5, atol=1e-5)


def test_rllib_batched_vector_env_equals_plain_envs(ray_session):
    """Same seed, same actions: the batched core gives the plain path's observations,
    rewards and dones exactly, through captures (agents leaving) and autoresets."""
    from ray.rllib.env.vector.sync_vector_multi_agent_env import SyncVectorMultiAgentEnv

    from mozzie_envs.rllib import BatchedTaskVectorEnv, make_plain_env

    task = dataclasses.replace(get_task("guardians-vs-intruders"), config=SHORT_GAME)
    B = 3
    plain = SyncVectorMultiAgentEnv([lambda: make_plain_env({"task": task})] * B)
    batched = BatchedTaskVectorEnv(task, B)
    obs, _ = plain.reset(seed=3)
    mine, _ = batched.reset(seed=3)
    for x, y in zip(obs, mine, strict=True):
        assert x.keys() == y.keys() and all(np.array_equal(x[a], y[a]) for a in x)
    rng = np.random.default_rng(0)
    left = ends = 0
    for _ in range(int(1.5 * SHORT_GAME.max_time / (task.action_repeat * SHORT_GAME.dt))):
        actions = [{a: rng.uniform(-1, 1, plain.single_action_spaces[a].shape) for a in o}
                   for o in obs]
        theirs, ours = plain.step(actions), batched.step(actions)
        for x_env, y_env in zip(theirs[:4], ours[:4], strict=True):
            for x, y in zip(x_env, y_env, strict=True):
                assert x.keys() == y.keys()
                assert all(np.array_equal(x[a], y[a]) for a in x)
        left += sum(v for d in theirs[2] for k, v in d.items() if k != "__all__" and v
                    and not d["__all__"])
        ends += sum(d["__all__"] for d in theirs[2]) + sum(d["__all__"] for d in theirs[3])
        obs = theirs[0]
    assert left > 0 and ends > 0  # the comparison covered agents leaving and autoresets


def test_rllib_batched_runner_samples_one_core(ray_session):
    from ray.rllib.algorithms.ppo import PPOConfig

    from mozzie_envs.rllib import BatchedEnvRunner, BatchedTaskVectorEnv, policy_mapping_fn

    config = (PPOConfig()
              .environment("mozzie_task", env_config={"task": "pursuit-intercept"},
                           disable_env_checking=True)
              .multi_agent(policies={"pursuer"}, policy_mapping_fn=policy_mapping_fn)
              .env_runners(num_env_runners=0, num_envs_per_env_runner=4)
              .rl_module(model_config={"fcnet_hiddens": [16]}))
    runner = BatchedEnvRunner(config=config)
    try:
        assert isinstance(runner.env, BatchedTaskVectorEnv) and runner.env.num_envs == 4
        episodes = runner.sample(num_timesteps=40, random_actions=False)
        assert sum(e.env_steps() for e in episodes) >= 40
    finally:
        runner.stop()
    with pytest.raises(ValueError, match="agent_id"):
        policy_mapping_fn("drone_0")


def test_rllib_run_directories_are_found_by_the_report(tmp_path):
    """The report lists a train.rllib run once per team and evaluates its latest actor."""
    torch = pytest.importorskip("torch")
    from mozzie_eval.benchmark.report_runs import find_runs, reproduce_command

    task = get_task("guardians-gamma0.9")
    run = tmp_path / "runs" / task.id / "rllib_ppo_seed3"
    actors = run / "checkpoints" / "iter_000002" / "mozzie_actors"
    actors.mkdir(parents=True)
    torch.save(_tiny_actor(4 + 7 * task.config.k_neighbors, 3), actors / "guardians.pt")
    (run / "checkpoint.json").write_text(json.dumps({"path": "checkpoints/iter_000002",
                                                     "iteration": 2, "env_steps": 120}))
    (run / "run.json").write_text(json.dumps({
        "task": task.to_dict(), "algo": "ppo", "library": "rllib", "seed": 3,
        "teams": ["guardians"], "env_steps": 120,
        "argv": ["train/rllib.py", "--task", "guardians-gamma0.9", "--iterations", "2"]}))
    (found,) = find_runs([tmp_path / "runs"])
    assert (found.task, found.team, found.algo, found.seed) == (task.id, "guardians",
                                                               "rllib-ppo", 3)
    assert found.label == "RLLIB-PPO seed3 (rllib_ppo_seed3)" and found.timesteps == 120
    assert reproduce_command(found) == ("mozzie-train-rllib --task guardians-gamma0.9 "
                                        "--iterations 2")
    policy = make_policy(str(found.model), found.team, task.config, task.action_repeat)
    assert policy(np.zeros((2, 10, 74), np.float32)).shape == (2, 10, 3)


def test_rllib_batched_env_bad_actions_name_the_agent(ray_session):
    from mozzie_envs.rllib import BatchedTaskVectorEnv

    env = BatchedTaskVectorEnv("guardians-gamma0.9", 2)
    obs, _ = env.reset(seed=0)
    actions = [{agent: np.zeros(3) for agent in o} for o in obs]
    actions[1]["guardian_3"] = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"agent \(1, 'guardian_3'\) contains NaN"):
        env.step(actions)
    actions[1]["guardian_3"] = np.zeros(2)
    with pytest.raises(ValueError, match=r"agent \(1, 'guardian_3'\) has shape \(2,\)"):
        env.step(actions)
