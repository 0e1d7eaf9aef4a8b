"""mozzie_train.sb3: smoke training of PPO/SAC/TD3 on every task family, the run directory, resume,
reproducibility and bad input. Tiny networks, budgets of a few hundred timesteps and shortened
episodes keep the whole file to seconds."""

from __future__ import annotations

import csv
import json
import math

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

import torch  # noqa: E402
import yaml  # noqa: E402

from mozzie_envs.guardians.intruders import Straight  # noqa: E402
from mozzie_envs.tasks import TASKS, get_task  # noqa: E402
from mozzie_eval.benchmark.evaluate import evaluate  # noqa: E402
from mozzie_train import runs  # noqa: E402
from mozzie_train.sb3 import (  # noqa: E402
    ALGORITHMS,
    VALIDATION_OFFSET,
    check_hyperparams,
    default_run_dir,
    load_hyperparams,
    main,
    parse_yaml,
    set_dotted,
    train,
)

torch.set_num_threads(1)  # more threads are much slower on a shared machine

_NET = {"policy_kwargs": {"net_arch": [16]}, "n_envs": 2, "eval_episodes": 2}
TINY = {
    # warm_start None: the tasks' warm-started recipes (ppo.yml) clone for minutes.
    "ppo": {**_NET, "n_steps": 32, "batch_size": 32, "n_epochs": 1, "warm_start": None},
    "sac": {**_NET, "batch_size": 32, "buffer_size": 2000, "learning_starts": 64},
    "td3": {**_NET, "batch_size": 32, "buffer_size": 2000, "learning_starts": 64},
}
# Guardian episodes of ~475 instead of ~1270 steps; pursuit episodes of <= 200 steps.
SHORT_GUARDIANS = {"warmup": 2.0, "arrival_spread": 0.5, "intruder_distance": 3.0}


def short(name: str):
    """The task with short episodes (a copy: only the protocol's length changes)."""
    task = get_task(name)
    if task.family in ("pursuit", "mating"):
        return task.with_config(max_time=2.0)
    return task.with_config(**SHORT_GUARDIANS)


def quick(task, algo="ppo", run_dir=None, timesteps=256, **kwargs):
    """A tiny training run (no TensorBoard unless asked)."""
    kwargs.setdefault("tensorboard", False)
    return train(task, algo, timesteps=timesteps, run_dir=run_dir,
                 hyperparams={**TINY[algo], **kwargs.pop("hyperparams", {})}, **kwargs)


# ------------------------------------------------------------------------- hyperparameters
def test_hyperparams_merge_task_entry_over_default():
    pursuit = load_hyperparams("ppo", "pursuit-intercept")
    guardians = load_hyperparams("ppo", "guardians-gamma0.5-v2")  # a versioned id works too
    assert pursuit["n_timesteps"] == 300_000 and pursuit["gamma"] == 0.999
    assert pursuit["gae_lambda"] == 0.99 and pursuit["policy_kwargs"] == {
        "net_arch": [64, 64], "activation_fn": "tanh", "log_std_init": -2.0}  # merged key by key
    assert load_hyperparams("ppo", "pursuit-noisy")["gamma"] == 0.995
    assert guardians["n_timesteps"] == 20_000_000 and guardians["gamma"] == 0.99
    assert guardians["policy_kwargs"] == {"net_arch": [64, 64], "activation_fn": "tanh",
                                          "log_std_init": -1.0}
    assert guardians["normalize_reward"] is True
    assert load_hyperparams("ppo", "guardians-vs-intruders")["eval_episodes"] == 30
    warm = load_hyperparams("ppo", "guardians-gamma0.9")  # the warm-started recipe
    assert warm["warm_start"]["teacher"] == "VelocityAlignment" and warm["gamma"] == 0.99
    assert warm["policy_kwargs"]["features_extractor_class"] == "SlotSet"
    assert warm["policy_kwargs"]["net_arch"] == [64, 64]  # merged key by key over the default
    assert "noise_std" in load_hyperparams("td3", "pursuit-noisy")


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_every_task_has_valid_hyperparams(algo):
    for name in TASKS:
        hp = check_hyperparams(load_hyperparams(algo, name), algo)
        rate = hp["learning_rate"]  # not the string "3e-4" of YAML 1.1; or a schedule
        assert isinstance(rate, float) or (rate.startswith("lin_") and float(rate[4:]) > 0)


def test_yaml_values_and_dotted_assignments():
    assert parse_yaml("3e-4") == 3e-4 and parse_yaml("[1, episode]") == [1, "episode"]
    hp = set_dotted({"policy_kwargs": {"activation_fn": "tanh"}}, "policy_kwargs.net_arch=[8]")
    assert hp == {"policy_kwargs": {"activation_fn": "tanh", "net_arch": [8]}}
    with pytest.raises(ValueError, match="key=value"):
        set_dotted({}, "gamma")


def test_default_run_dir():
    task = get_task("guardians-gamma0.9")
    path = default_run_dir(task, "sac", 3, "guardians")
    assert path == default_run_dir("guardians-gamma0.9", "sac", 3, "guardians")
    assert path.as_posix() == f"runs/{task.id}/sac_guardians_seed3"
    assert task.id == "guardians-gamma0.9-v2"


# --------------------------------------------------------------------------------- training
SMOKE = [(algo, name, None) for algo in ALGORITHMS
         for name in ("pursuit-intercept", "guardians-gamma0.9", "guardians-vs-intruders")]
SMOKE.append(("ppo", "guardians-vs-intruders", "intruders"))
SMOKE.append(("ppo", "mating-swarm", None))


@pytest.mark.parametrize("algo,name,team", SMOKE)
def test_smoke_train_and_evaluate(tmp_path, algo, name, team):
    task = short(name)
    timesteps = 256 if task.family == "pursuit" else 512
    result = quick(task, algo, tmp_path / "run", timesteps=timesteps, team=team)
    assert result.num_timesteps >= timesteps  # a rollout of 20 guardian rows may overshoot
    assert result.model_path == tmp_path / "run" / "model.zip" and result.model_path.is_file()
    assert [e["timesteps"] for e in result.evaluations] == [result.num_timesteps]
    assert (tmp_path / "run" / "replay_buffer.pkl").is_file() == (algo != "ppo")
    side = task.side(team)
    if task.family == "game":
        expected = side.opponent
        assert json.loads((tmp_path / "run" / "run.json").read_text())["opponent"] == expected
    policy = str(result.model_path)
    scored = evaluate(task, policy, team=team, episodes=2)
    assert scored["metric"] == side.metric and math.isfinite(scored["score"]["estimate"])


def test_ppo_model_path_evaluates(tmp_path):
    task = short("pursuit-intercept")
    result = quick(task, "ppo", tmp_path / "run", timesteps=64)
    assert math.isfinite(evaluate(task, str(result.model_path), episodes=2)["score"]["estimate"])


def test_opponent_object_plays_the_other_team(tmp_path):
    task = short("guardians-vs-intruders")
    opponent = Straight()
    result = quick(task, "ppo", tmp_path / "run", timesteps=64, opponent=opponent)
    meta = json.loads((result.run_dir / "run.json").read_text())
    assert meta["opponent"] == repr(opponent) and result.evaluations


def test_run_directory_contents(tmp_path):
    task = short("pursuit-intercept")
    run_dir = tmp_path / "run"
    result = quick(task, "ppo", run_dir, timesteps=256, tensorboard=True, eval_freq=128,
                   checkpoint_freq=128)
    for name in ("run.json", "hyperparams.yml", "model.zip", "best_model.zip", "checkpoint.zip",
                 "checkpoint.json", "evaluations.json", "evaluations.csv", "progress.csv",
                 "vecnormalize.pkl"):
        assert (run_dir / name).is_file(), name
    assert any((run_dir / "tb").iterdir())
    assert not list(run_dir.glob(".*.tmp"))  # atomic writes leave no temporary files behind

    meta = json.loads((run_dir / "run.json").read_text())
    assert meta["task"]["id"] == task.id and meta["task"]["config"]["max_time"] == 2.0
    assert (meta["algo"], meta["team"], meta["seed"], meta["timesteps"]) == ("ppo", "pursuer", 0,
                                                                              256)
    assert meta["opponent"] is None and meta["num_timesteps"] == 256
    assert set(meta["versions"]) == {"python", *runs.PACKAGES}
    assert meta["versions"]["stable_baselines3"] and meta["versions"]["torch"]
    assert set(meta["git"]) == {"revision", "dirty"}
    assert meta["argv"] and meta["platform"]["system"] and meta["start_time"]
    hp = yaml.safe_load((run_dir / "hyperparams.yml").read_text())
    assert hp == meta["hyperparams"] and hp["n_steps"] == 32 and hp["n_timesteps"] == 256
    assert hp["policy_kwargs"] == {"net_arch": [16], "activation_fn": "tanh", "log_std_init": -2.0}
    assert json.loads((run_dir / "checkpoint.json").read_text())["num_timesteps"] == 256

    curve = json.loads((run_dir / "evaluations.json").read_text())
    assert curve["metric"] == "return" and curve["higher_is_better"] is True
    assert curve["seed"] == task.seed + VALIDATION_OFFSET  # validation, not test, episodes
    assert [e["timesteps"] for e in curve["evaluations"]] == [128, 256]
    assert curve["evaluations"] == result.evaluations
    record = result.evaluations[-1]
    assert record["ci_low"] <= record["score"] == record["return"] <= record["ci_high"]
    assert curve["best"]["score"] == max(e["score"] for e in result.evaluations)
    with open(run_dir / "evaluations.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows] == [128, 256] and "p_cap" in rows[0]
    with open(run_dir / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert "eval/return" in rows[0]
    # PhaseTimer: cumulative seconds of rollouts and of updates, growing, both spent.
    for key in ("time/rollout_s", "time/update_s"):
        logged = [float(r[key]) for r in rows if r.get(key)]
        assert logged == sorted(logged) and logged[-1] > 0, key
    assert meta["torch_threads"] == 1


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_resume_continues_to_the_new_budget(tmp_path, algo):
    task = short("pursuit-intercept")
    run_dir = tmp_path / "run"
    first = quick(task, algo, run_dir, timesteps=256, eval_freq=128)
    progress_rows = len((run_dir / "progress.csv").read_text().splitlines())
    second = quick(task, algo, run_dir, timesteps=512, eval_freq=128, resume=True)
    assert first.num_timesteps == 256 and second.num_timesteps == 512
    assert second.evaluations[:2] == first.evaluations
    assert [e["timesteps"] for e in second.evaluations] == [128, 256, 384, 512]
    assert json.loads((run_dir / "checkpoint.json").read_text())["num_timesteps"] == 512
    assert ALGORITHMS[algo].load(second.model_path).num_timesteps == 512
    meta = json.loads((run_dir / "run.json").read_text())
    assert meta["timesteps"] == 512 and meta["resumes"][0]["from_timesteps"] == 256
    assert len((run_dir / "progress.csv").read_text().splitlines()) > progress_rows  # kept
    # Resuming a finished run trains no further.
    assert quick(task, algo, run_dir, timesteps=512, resume=True).num_timesteps == 512
    with pytest.raises(ValueError, match="seed"):
        quick(task, algo, run_dir, timesteps=768, resume=True, seed=1)
    with pytest.raises(ValueError, match="cannot change.*gamma"):
        quick(task, algo, run_dir, timesteps=768, resume=True, hyperparams={"gamma": 0.9})


@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_same_seed_same_parameters(tmp_path, algo):
    task = short("pursuit-intercept")

    def parameters(seed: int, folder: str) -> dict:
        result = quick(task, algo, tmp_path / folder, timesteps=256, seed=seed)
        return ALGORITHMS[algo].load(result.model_path).policy.state_dict()

    a, b, c = parameters(0, "a"), parameters(0, "b"), parameters(1, "c")
    assert a.keys() == b.keys()
    assert all(torch.equal(a[key], b[key]) for key in a)
    assert not all(torch.equal(a[key], c[key]) for key in a)


def test_bad_input(tmp_path):
    task = short("pursuit-intercept")
    with pytest.raises(ValueError, match="algo='dqn' must be one of"):
        train(task, "dqn", timesteps=64, run_dir=tmp_path / "x")
    with pytest.raises(ValueError, match="task='nope' must be one of"):
        train("nope", timesteps=64, run_dir=tmp_path / "x")
    with pytest.raises(ValueError, match="team='target' must be one of"):
        train(task, team="target", timesteps=64, run_dir=tmp_path / "x")
    with pytest.raises(ValueError, match="timesteps"):
        quick(task, "ppo", tmp_path / "x", timesteps=0)
    with pytest.raises(ValueError, match="n_stepz"):
        quick(task, "ppo", tmp_path / "x", hyperparams={"n_stepz": 8})
    with pytest.raises(ValueError, match="noise_std"):
        quick(task, "ppo", tmp_path / "x", hyperparams={"noise_std": 0.1})
    with pytest.raises(ValueError, match="must be None"):
        quick(task, "ppo", tmp_path / "x", opponent="BioInspired")
    for threads in (0, 1.5, True):
        with pytest.raises(ValueError, match="torch_threads=.* must be an integer >= 1"):
            quick(task, "ppo", tmp_path / "x", torch_threads=threads)
    assert not (tmp_path / "x").exists()
    with pytest.raises(ValueError, match="no checkpoint.zip"):
        quick(task, "ppo", tmp_path / "fresh", resume=True)
    quick(task, "ppo", tmp_path / "done", timesteps=64)
    with pytest.raises(ValueError, match="--resume"):
        quick(task, "ppo", tmp_path / "done", timesteps=64)


def test_cli(tmp_path, capsys):
    run_dir = tmp_path / "cli"
    result = main(["--task", "pursuit-tracking", "--algo", "td3", "--timesteps", "64",
                   "--run-dir", str(run_dir), "--set", "n_envs=2", "--set", "batch_size=16",
                   "--set", "learning_starts=32", "--set", "buffer_size=500",
                   "--set", "policy_kwargs.net_arch=[8]", "--eval-episodes", "1",
                   "--no-progress", "--no-tensorboard"])
    out = capsys.readouterr().out
    assert f"run dir: {run_dir}" in out and "final validation J = " in out
    assert result.num_timesteps == 64 and not (run_dir / "tb").exists()
    hp = json.loads((run_dir / "run.json").read_text())["hyperparams"]
    assert hp["policy_kwargs"] == {"net_arch": [8], "activation_fn": "relu"}
    assert hp["buffer_size"] == 500 and hp["eval_episodes"] == 1


# --------------------------------------------------------------------- after a crash (kill -9)
@pytest.fixture
def killed_run(tmp_path):
    """A run checkpointed at 128 timesteps whose process then died while logging and saving:
    rows past the checkpoint and a cut-off line in progress.csv, a model save's temp file."""
    task = short("pursuit-intercept")
    run_dir = tmp_path / "run"
    quick(task, "ppo", run_dir, timesteps=128, eval_freq=0)
    with open(run_dir / "progress.csv", newline="") as f:
        rows = list(csv.reader(f))
    column = rows[0].index(runs.TIMESTEPS_COLUMN)
    ghost = ["0"] * len(rows[0])
    ghost[column] = "150"  # (not on the grid of 64-timestep rollouts)
    with open(run_dir / "progress.csv", "a") as f:
        f.write(",".join(ghost) + "\n" + ",".join(ghost)[:7])  # no newline: killed mid-write
    (run_dir / ".model.zip.x81k2.tmp").write_bytes(b"PK\x03\x04 half a model")
    return task, run_dir


def test_resume_after_a_kill_continues_one_clean_curve(killed_run):
    task, run_dir = killed_run
    quick(task, "ppo", run_dir, timesteps=256, eval_freq=0, resume=True)
    with open(run_dir / "progress.csv", newline="") as f:
        header, *rows = list(csv.reader(f))
    assert all(len(row) == len(header) for row in rows)
    steps = [int(float(row[header.index(runs.TIMESTEPS_COLUMN)])) for row in rows]
    assert steps == sorted(steps) and steps[-1] == 256 and 150 not in steps  # one curve
    assert not list(run_dir.glob(".*.tmp"))


def test_resume_with_damaged_or_missing_files(killed_run):
    import shutil

    task, run_dir = killed_run
    for name in ("checkpoint.zip", "vecnormalize.pkl"):
        copy = run_dir.with_name(f"cut_{name}")
        shutil.copytree(run_dir, copy)
        data = (copy / name).read_bytes()
        (copy / name).write_bytes(data[: len(data) // 2])
        with pytest.raises(ValueError, match="cannot load .*truncated, damaged") as err:
            quick(task, "ppo", copy, timesteps=256, resume=True)
        assert str(copy / name) in str(err.value)
    (run_dir / "vecnormalize.pkl").unlink()
    with pytest.warns(UserWarning, match="vecnormalize.pkl is missing.*fresh reward"):
        quick(task, "ppo", run_dir, timesteps=256, eval_freq=0, resume=True)


def test_train_config_changes_only_the_training_environments(tmp_path, monkeypatch):
    from mozzie_train import sb3 as sb3_mod

    made = []
    real = sb3_mod.SharedVecEnv

    def spy(config, *args, **kwargs):
        made.append(config)
        return real(config, *args, **kwargs)

    monkeypatch.setattr(sb3_mod, "SharedVecEnv", spy)
    task = short("guardians-gamma0.5")
    result = quick(task, run_dir=tmp_path / "run",
                   hyperparams={"train_config": {"certificate_shaping": 0.0}})
    assert made[0].certificate_shaping == 0.0 and task.config.certificate_shaping == 1.0
    meta = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    assert meta["task"]["config"]["certificate_shaping"] == 1.0  # the task, as validated
    with pytest.raises(ValueError, match="shaping_weight"):
        quick(task, run_dir=tmp_path / "bad", hyperparams={"train_config": {"shaping_weight": 1}})
    with pytest.raises(ValueError, match="train_config=3"):
        quick(task, run_dir=tmp_path / "bad2", hyperparams={"train_config": 3})
