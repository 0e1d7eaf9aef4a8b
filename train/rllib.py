"""Train the learning teams of a benchmark task with RLlib's PPO (new API stack, multi-agent).

Usage (in an environment with ``pip install -e ".[rllib]"``)::

    python -m train.rllib --task guardians-gamma0.9 --iterations 50
    python -m train.rllib --task guardians-vs-intruders --timesteps 200000 --seed 1
    python -m train.rllib --task guardians-gamma0.9 --num-env-runners 2 --envs-per-runner 16
    python -m train.rllib --task guardians-gamma0.9 --iterations 100 --resume   # after a crash
    python -m train.rllib --task pursuit-intercept --ray auto   # on a running Ray cluster
        [--out DIR] [--no-batched] [--checkpoint-every N] [--hiddens 64,64] [--lr 3e-4]
        [--train-batch N] [--minibatch N] [--epochs N] [--gamma G] [--fragment N]

Every agent of a team shares one policy (RLlib module id = the team: ``guardians``,
``intruders``, ``pursuer``, ``target``, ``males``, ``females``; agents map to it by the kind in
their id, :func:`mozzie_envs.rllib.policy_mapping_fn`); in the two-team game both teams learn,
each its own policy, at the same time; a scripted side is inside the environment. Learners
decide every ``task.action_repeat`` steps, as in ``mozzie-train``; a timestep is one such
decision of one environment (RLlib's env step).

Environments: by default each env runner steps one batched core for its
``--envs-per-runner`` environments (:class:`mozzie_envs.rllib.BatchedEnvRunner`);
``--no-batched`` uses RLlib's own runner on Python copies of the PettingZoo face.
``--num-env-runners 0`` (default) samples in this process. ``--ray auto|ADDRESS`` joins an
existing Ray cluster; otherwise a local Ray instance is started (and stopped at the end).

Run directory (default ``runs/<task id>/rllib_ppo_seed<seed>/``)::

    run.json              task (to_dict), seed, settings, argv, library versions, git state,
                          start/end times, one entry per resume
    progress.jsonl        one line per iteration (env steps, episode returns per team, time)
    checkpoint.json       {"path": "checkpoints/iter_000010", "iteration", "env_steps"}
    checkpoints/iter_N/   RLlib's checkpoint (``algo.save_to_path``) and
      mozzie_actors/<team>.pt   each team's deterministic actor, ray-free (see below)

A checkpoint is written into a temporary folder and renamed into place, then
``checkpoint.json`` is replaced atomically, so a crash never leaves a half checkpoint in use;
the last two are kept. ``--resume`` rebuilds the algorithm from ``run.json``'s settings,
restores the latest checkpoint and trains on to ``--iterations``/``--timesteps``; a run
directory holding a checkpoint is refused without ``--resume``.

Exported actors: ``mozzie_actors/<team>.pt`` is a plain ``torch.save`` of tensors, numbers and
strings (no pickled objects: it loads with ``torch.load(weights_only=True)``) holding the
actor's MLP (the RLModule's actor encoder and policy head, their Linear layers and
activations), the action bounds, the task and the action repeat. Its output's first half is the
Gaussian's mean, the deterministic action; :func:`mozzie_eval.benchmark.policies.make_policy` (run
dir,
checkpoint dir or ``.pt``) rebuilds it with torch alone and clips it into the action space, so
``mozzie-evaluate`` and the report play RLlib policies without Ray. Each export is checked
against the RLModule's own deterministic action on random observations before it is written.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import Task
from mozzie_eval.benchmark.policies import RLLIB_ACTOR_ACTIVATIONS
from mozzie_eval.benchmark.policies import RLLIB_ACTOR_FORMAT as ACTOR_FORMAT
from mozzie_eval.benchmark.policies import RLLIB_ACTORS_DIR as ACTORS_DIR
from mozzie_eval.benchmark.policies import RLLIB_CHECKPOINT_JSON as CHECKPOINT_JSON
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import read_json, to_jsonable, write_json_atomic, write_with_atomic
from mozzie_train.provenance import git_state, now, versions

#: The run directory's files (the actors' folder and format: mozzie_eval.benchmark.policies, their
#: reader).
CHECKPOINTS_DIR = "checkpoints"
RUN_JSON = "run.json"
PROGRESS_JSONL = "progress.jsonl"
#: Checkpoints kept (the newest and the one before, in case the newest is damaged).
KEEP_CHECKPOINTS = 2
#: Distributions whose versions are recorded in run.json.
PACKAGES = ("numpy", "torch", "ray", "gymnasium", "pettingzoo", "mozzie_envs")
#: Settings fixed by a run (a resume must not change them).
FIXED_SETTINGS = ("batched", "envs_per_runner", "hiddens", "lr", "gamma", "train_batch",
                  "minibatch", "epochs", "fragment")
#: Default settings (PPO hyperparameters and sampling).
DEFAULTS: dict[str, Any] = {"iterations": 20, "timesteps": None, "num_env_runners": 0,
                            "envs_per_runner": 8, "batched": True, "hiddens": [64, 64],
                            "lr": 3e-4, "gamma": 0.99, "train_batch": 2000, "minibatch": 256,
                            "epochs": 10, "fragment": None, "checkpoint_every": 10}
ENV_NAME = "mozzie_task"


def _require_ray() -> None:
    """RLlib must import (one line naming the extra otherwise, before any work); ray[rllib]
    2.61 pins gymnasium 1.2.2, so it is best installed in an environment of its own."""
    require_extra("ray.rllib", "rllib", "mozzie-train-rllib")


# ---------------------------------------------------------------------------- settings
def _int(name: str, value: Any, minimum: int, optional: bool = False) -> int | None:
    if value is None and optional:
        return None
    ok = (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
          and value >= minimum)
    if not ok:
        raise ValueError(f"{name}={value!r} must be an integer >= {minimum}")
    return int(value)


def _positive(name: str, value: Any) -> float:
    ok = (isinstance(value, (int, float, np.floating)) and not isinstance(value, bool)
          and math.isfinite(value) and value > 0)
    if not ok:
        raise ValueError(f"{name}={value!r} must be a finite number > 0")
    return float(value)


def check_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """Validated settings (:data:`DEFAULTS` filled in); ValueError names the bad one."""
    unknown = sorted(set(settings) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"settings {unknown} are unknown; known: {sorted(DEFAULTS)}")
    s = {**DEFAULTS, **{k: v for k, v in settings.items() if v is not None}}
    if settings.get("timesteps") is not None:
        s["timesteps"] = _int("timesteps", settings["timesteps"], 1)
        if settings.get("iterations") is None:
            s["iterations"] = None
    s["iterations"] = _int("iterations", s["iterations"], 1, optional=True)
    s["num_env_runners"] = _int("num_env_runners", s["num_env_runners"], 0)
    s["envs_per_runner"] = _int("envs_per_runner", s["envs_per_runner"], 1)
    s["train_batch"] = _int("train_batch", s["train_batch"], 1)
    s["minibatch"] = _int("minibatch", s["minibatch"], 1)
    s["epochs"] = _int("epochs", s["epochs"], 1)
    s["fragment"] = _int("fragment", s["fragment"], 1, optional=True)
    s["checkpoint_every"] = _int("checkpoint_every", s["checkpoint_every"], 1)
    s["lr"] = _positive("lr", s["lr"])
    s["gamma"] = _positive("gamma", s["gamma"])
    if s["gamma"] > 1:
        raise ValueError(f"gamma={s['gamma']!r} must not exceed 1")
    hiddens = s["hiddens"]
    if (not isinstance(hiddens, (list, tuple)) or not hiddens
            or not all(isinstance(h, (int, np.integer)) and not isinstance(h, bool) and h >= 1
                       for h in hiddens)):
        raise ValueError(f"hiddens={hiddens!r} must be a non-empty list of integers >= 1")
    s["hiddens"] = [int(h) for h in hiddens]
    if not isinstance(s["batched"], bool):
        raise ValueError(f"batched={s['batched']!r} must be true or false")
    if s["minibatch"] > s["train_batch"]:
        raise ValueError(f"minibatch={s['minibatch']} must not exceed "
                         f"train_batch={s['train_batch']}")
    return s


def build_config(task: Task, settings: dict[str, Any], seed: int) -> Any:
    """The ``PPOConfig`` of a run: one RLModule per learning team, agents mapped by kind."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    from mozzie_envs.rllib import (
        BatchedEnvRunner,
        learning_teams,
        make_plain_env,
        policy_mapping_fn,
    )

    teams = learning_teams(task)
    register_env(ENV_NAME, make_plain_env)
    model_config = {"fcnet_hiddens": list(settings["hiddens"])}
    specs = {team: RLModuleSpec(observation_space=obs, action_space=act,
                                model_config=model_config)
             for team, (obs, act) in teams.items()}
    runners: dict[str, Any] = {"num_env_runners": settings["num_env_runners"],
                               "num_envs_per_env_runner": settings["envs_per_runner"]}
    if settings["fragment"] is not None:
        runners["rollout_fragment_length"] = settings["fragment"]
    if settings["batched"]:
        runners["env_runner_cls"] = BatchedEnvRunner
    return (PPOConfig()
            .environment(ENV_NAME, env_config={"task": task.id}, disable_env_checking=True)
            .multi_agent(policies=set(teams), policy_mapping_fn=policy_mapping_fn,
                         policies_to_train=list(teams))
            .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs=specs))
            .env_runners(**runners)
            .training(train_batch_size_per_learner=settings["train_batch"],
                      minibatch_size=settings["minibatch"], num_epochs=settings["epochs"],
                      lr=settings["lr"], gamma=settings["gamma"])
            .debugging(seed=int(seed)))


# ------------------------------------------------------------------------ actor export
#: What an actor may hold besides Linear layers: the loader's activations, LeakyReLU (its slope
#: recorded) and Identity (left out).
_ACTIVATIONS = RLLIB_ACTOR_ACTIVATIONS + ("LeakyReLU", "Identity")


def _mlp_layers(sequential: Any) -> list[dict[str, Any]]:
    import torch

    layers: list[dict[str, Any]] = []
    for layer in sequential:
        if isinstance(layer, torch.nn.Linear):
            layers.append({"kind": "linear", "weight": layer.weight.detach().cpu().clone(),
                           "bias": (layer.bias.detach().cpu().clone()
                                    if layer.bias is not None
                                    else torch.zeros(layer.out_features))})
        elif type(layer).__name__ in _ACTIVATIONS:
            if type(layer).__name__ == "LeakyReLU":
                layers.append({"kind": "LeakyReLU", "slope": float(layer.negative_slope)})
            elif type(layer).__name__ != "Identity":
                layers.append({"kind": type(layer).__name__})
        else:
            raise ValueError(f"cannot export layer {layer!r}: only Linear layers and the "
                             f"activations {_ACTIVATIONS} are supported")
    return layers


def actor_state(module: Any, team: str, task: Task) -> dict[str, Any]:
    """The deterministic actor of a default PPO RLModule as plain data (see the module doc)."""
    encoder = module.encoder
    actor = getattr(encoder, "actor_encoder", None) or getattr(encoder, "encoder", None)
    try:
        layers = _mlp_layers(actor.net.mlp) + _mlp_layers(module.pi.net.mlp)
    except AttributeError as err:
        raise ValueError(f"module {team!r} ({type(module).__name__}) is not RLlib's default MLP "
                         "actor-critic; only that one can be exported") from err
    space = module.action_space
    return {"format": ACTOR_FORMAT, "version": 1, "team": team, "task": task.id,
            "obs_size": int(module.observation_space.shape[0]),
            "act_size": int(space.shape[0]),
            "low": [float(x) for x in space.low], "high": [float(x) for x in space.high],
            "action_repeat": int(task.action_repeat), "layers": layers}


def deterministic_actions(module: Any, obs: np.ndarray) -> np.ndarray:
    """The RLModule's deterministic action (its inference distribution's mode), unclipped."""
    import torch
    from ray.rllib.core.columns import Columns

    with torch.no_grad():
        out = module.forward_inference({Columns.OBS: torch.as_tensor(obs, dtype=torch.float32)})
        dist = module.get_inference_action_dist_cls().from_logits(
            out[Columns.ACTION_DIST_INPUTS])
        return dist.to_deterministic().sample().cpu().numpy()


def export_actor(module: Any, team: str, task: Task, path: Path) -> Path:
    """Write ``team``'s actor to ``path`` atomically, after checking that the rebuilt network
    gives the module's deterministic actions on random observations."""
    import torch

    from mozzie_eval.benchmark.policies import actor_network

    state = actor_state(module, team, task)
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 3.0, (64, state["obs_size"])).astype(np.float32)
    with torch.no_grad():
        rebuilt = actor_network(state)(torch.as_tensor(obs)).numpy()[:, :state["act_size"]]
    expected = deterministic_actions(module, obs)
    if not np.allclose(rebuilt, expected, rtol=1e-5, atol=1e-5):
        raise RuntimeError(f"exporting {team!r}: the rebuilt actor differs from the RLModule "
                           f"(max |diff| {np.abs(rebuilt - expected).max():.3g}); RLlib's "
                           "module layout has changed")
    return write_with_atomic(path, lambda f: torch.save(state, f))


# --------------------------------------------------------------------------- run files
def latest_checkpoint(run_dir: Path) -> dict[str, Any] | None:
    """``checkpoint.json`` of a run directory (None if there is none)."""
    path = Path(run_dir) / CHECKPOINT_JSON
    if not path.exists():
        return None
    info = read_json(path)
    if not (Path(run_dir) / info["path"]).is_dir():
        raise ValueError(f"{path} names {info['path']}, which is missing")
    return info


def _remove_stale(run_dir: Path) -> None:
    """Temporary checkpoint folders of a killed save."""
    folder = run_dir / CHECKPOINTS_DIR
    if folder.is_dir():
        for stale in folder.glob(".*.tmp*"):
            shutil.rmtree(stale, ignore_errors=True)


def save_checkpoint(algo: Any, run_dir: Path, task: Task, teams: Sequence[str], iteration: int,
                    env_steps: int) -> Path:
    """RLlib's checkpoint plus the exported actors into ``checkpoints/iter_<N>`` (a temporary
    folder renamed into place), then ``checkpoint.json``; keeps :data:`KEEP_CHECKPOINTS`."""
    folder = run_dir / CHECKPOINTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    name = f"iter_{iteration:06d}"
    tmp = folder / f".{name}.tmp{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    algo.save_to_path(str(tmp.resolve()))
    for team in teams:
        export_actor(algo.get_module(team), team, task, tmp / ACTORS_DIR / f"{team}.pt")
    write_json_atomic(tmp / "mozzie_state.json", {"iteration": iteration,
                                                  "env_steps": env_steps})
    final = folder / name
    if final.exists():  # the same iteration saved again (e.g. the final save after a periodic)
        shutil.rmtree(final)
    os.replace(tmp, final)
    write_json_atomic(run_dir / CHECKPOINT_JSON, {"path": f"{CHECKPOINTS_DIR}/{name}",
                                                  "iteration": iteration,
                                                  "env_steps": env_steps})
    kept = sorted(p for p in folder.glob("iter_*") if p.is_dir())
    for old in kept[:-KEEP_CHECKPOINTS]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def _truncate_progress(path: Path, iteration: int) -> None:
    """Drop the lines logged after the checkpoint (and a partial last line)."""
    if not path.exists():
        return
    kept = []
    for line in path.read_text(encoding="utf-8").splitlines(keepends=True):
        with contextlib.suppress(ValueError):
            if line.endswith("\n") and json.loads(line)["iteration"] <= iteration:
                kept.append(line)
    write_with_atomic(path, lambda f: f.write("".join(kept).encode()))


def _summary(result: dict[str, Any], iteration: int, seconds: float) -> dict[str, Any]:
    runners = result.get("env_runners", {})
    returns = runners.get("module_episode_returns_mean", {})
    return to_jsonable({"iteration": iteration,
                        "env_steps": int(runners.get("num_env_steps_sampled_lifetime", 0)),
                        "episode_return_mean": runners.get("episode_return_mean"),
                        "module_episode_returns_mean": dict(returns),
                        "episode_len_mean": runners.get("episode_len_mean"),
                        "seconds": seconds})


# ----------------------------------------------------------------------------- training
def default_run_dir(task: Task, seed: int) -> Path:
    """``runs/<task id>/rllib_ppo_seed<seed>``."""
    return Path("runs") / task.id / f"rllib_ppo_seed{seed}"


@contextlib.contextmanager
def ray_context(address: str | None, num_cpus: int | None = None):
    """Ray for the run: joins ``address`` ("auto" or host:port), keeps an instance already
    running in this process, or starts a local one (stopped on exit)."""
    import ray

    if ray.is_initialized():
        yield
        return
    if address is not None:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    try:
        yield
    finally:
        ray.shutdown()


def train(task: Task | str, *, iterations: int | None = None, timesteps: int | None = None,
          seed: int = 0, out: str | Path | None = None, resume: bool = False,
          ray_address: str | None = None, verbose: bool = False,
          **settings: Any) -> dict[str, Any]:
    """Train ``task``'s learning teams into ``out`` (see the module docstring); returns
    ``{"run_dir", "checkpoint", "iteration", "env_steps", "teams", "seconds"}``.

    ``settings``: the keys of :data:`DEFAULTS` (``num_env_runners``, ``envs_per_runner``,
    ``batched``, ``hiddens``, ``lr``, …). Stops after ``iterations`` training iterations, or
    once ``timesteps`` env steps have been sampled (the first given of the two). Raises
    ValueError for an unknown task, a bad setting or seed, a run directory holding a checkpoint
    without ``resume``, or ``resume`` of another run.
    """
    _require_ray()
    from mozzie_envs.rllib import learning_teams, resolve_task

    start = time.perf_counter()
    task = resolve_task(task)
    seed = _int("seed", seed, 0)
    run_dir = Path(out) if out is not None else default_run_dir(task, seed)
    checkpoint = latest_checkpoint(run_dir) if run_dir.exists() else None
    if checkpoint is not None and not resume:
        raise ValueError(f"out={str(run_dir)!r} already holds a checkpoint ({checkpoint['path']}):"
                         " pass --resume to continue it, or pick another --out")
    if resume and checkpoint is None:
        raise ValueError(f"resume: {run_dir} has no {CHECKPOINT_JSON} to resume from")
    budget = {"iterations": iterations, "timesteps": timesteps}
    if resume:
        meta = read_json(run_dir / RUN_JSON)
        if meta.get("task", {}).get("id") != task.id or meta.get("seed") != seed:
            raise ValueError(f"resume: {run_dir} holds task {meta.get('task', {}).get('id')!r} "
                             f"seed {meta.get('seed')!r}, not {task.id!r} seed {seed}")
        recorded = dict(meta["settings"])
        changed = sorted(k for k in FIXED_SETTINGS
                         if k in settings and settings[k] is not None
                         and to_jsonable(settings[k]) != recorded.get(k))
        if changed:
            raise ValueError(f"resume: cannot change {changed} (fixed by the checkpoint)")
        base = {k: v for k, v in recorded.items() if k not in ("iterations", "timesteps")}
        merged = {**base, **{k: v for k, v in settings.items() if v is not None}, **budget}
        settings = check_settings(merged)
        meta["resumes"].append({"time": now(), "from": checkpoint, "argv": list(sys.argv),
                                "settings": to_jsonable(settings)})
    else:
        settings = check_settings({**settings, **budget})
        meta = {"task": task.to_dict(), "algo": "ppo", "library": "rllib", "seed": seed,
                "teams": list(learning_teams(task)), "settings": to_jsonable(settings),
                "argv": list(sys.argv), "versions": versions(PACKAGES), "git": git_state(),
                "platform": platform.platform(), "start_time": now(), "resumes": []}
    run_dir.mkdir(parents=True, exist_ok=True)
    _remove_stale(run_dir)
    write_json_atomic(run_dir / RUN_JSON, meta)
    teams = list(learning_teams(task))
    progress = run_dir / PROGRESS_JSONL
    iteration, env_steps = 0, 0
    with ray_context(ray_address, num_cpus=max(1, settings["num_env_runners"] + 1)):
        algo = build_config(task, settings, seed).build_algo()
        try:
            if checkpoint is not None:
                algo.restore_from_path(str((run_dir / checkpoint["path"]).resolve()))
                iteration, env_steps = int(checkpoint["iteration"]), int(checkpoint["env_steps"])
                _truncate_progress(progress, iteration)
            last_saved = iteration
            while not _done(settings, iteration, env_steps):
                t0 = time.perf_counter()
                result = algo.train()
                iteration += 1
                # The runners' lifetime count restarts with a resumed algorithm: add it up here.
                sampled = int(result.get("env_runners", {}).get("num_env_steps_sampled", 0))
                env_steps += sampled
                line = _summary(result, iteration, time.perf_counter() - t0)
                line["env_steps"] = env_steps
                with open(progress, "a", encoding="utf-8") as handle:
                    handle.write(json.dumps(line) + "\n")
                if verbose:
                    print(json.dumps(line), flush=True)
                if iteration % settings["checkpoint_every"] == 0:
                    save_checkpoint(algo, run_dir, task, teams, iteration, env_steps)
                    last_saved = iteration
            saved = latest_checkpoint(run_dir)
            if saved is None or last_saved != iteration:
                final = save_checkpoint(algo, run_dir, task, teams, iteration, env_steps)
            else:
                final = run_dir / saved["path"]
        finally:
            algo.stop()
    meta["end_time"] = now()
    meta["iterations_done"], meta["env_steps"] = iteration, env_steps
    write_json_atomic(run_dir / RUN_JSON, meta)
    return {"run_dir": run_dir, "checkpoint": final, "iteration": iteration,
            "env_steps": env_steps, "teams": teams, "seconds": time.perf_counter() - start}


def _done(settings: dict[str, Any], iteration: int, env_steps: int) -> bool:
    if settings["iterations"] is not None and iteration >= settings["iterations"]:
        return True
    return settings["timesteps"] is not None and env_steps >= settings["timesteps"]


# ---------------------------------------------------------------------------------- CLI
def _hiddens(text: str) -> list[int]:
    try:
        return [int(h) for h in text.split(",") if h.strip()]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"--hiddens {text!r}: write sizes like 64,64") from err


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(prog="mozzie-train-rllib", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", required=True, help="task name or id (mozzie_envs.tasks)")
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--iterations", type=int, default=None,
                        help=f"training iterations (default {DEFAULTS['iterations']})")
    budget.add_argument("--timesteps", type=int, default=None, help="env steps to sample")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="run directory")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--num-env-runners", type=int, default=None, help="remote env runners (0)")
    p.add_argument("--envs-per-runner", type=int, default=None,
                   help=f"environments per runner ({DEFAULTS['envs_per_runner']})")
    p.add_argument("--batched", action=argparse.BooleanOptionalAction, default=None,
                   help="one batched core per env runner (default) or RLlib's copies")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS",
                   help="join a running Ray cluster (default: start a local one)")
    p.add_argument("--checkpoint-every", type=int, default=None,
                   help=f"iterations between checkpoints ({DEFAULTS['checkpoint_every']})")
    p.add_argument("--hiddens", type=_hiddens, default=None, help="MLP sizes, e.g. 64,64")
    p.add_argument("--lr", type=float, default=None)
    p.add_argument("--gamma", type=float, default=None)
    p.add_argument("--train-batch", type=int, default=None, help="env steps per update")
    p.add_argument("--minibatch", type=int, default=None)
    p.add_argument("--epochs", type=int, default=None)
    p.add_argument("--fragment", type=int, default=None, help="rollout fragment length")
    p.add_argument("--verbose", action="store_true", help="print each iteration's summary")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: train, then print the run directory and the checkpoint."""
    args = parse_args(argv)
    result = train(args.task, iterations=args.iterations, timesteps=args.timesteps,
                   seed=args.seed, out=args.out, resume=args.resume, ray_address=args.ray,
                   verbose=args.verbose, num_env_runners=args.num_env_runners,
                   envs_per_runner=args.envs_per_runner, batched=args.batched,
                   checkpoint_every=args.checkpoint_every, hiddens=args.hiddens, lr=args.lr,
                   gamma=args.gamma, train_batch=args.train_batch, minibatch=args.minibatch,
                   epochs=args.epochs, fragment=args.fragment)
    print(f"run dir: {result['run_dir']}")
    print(f"checkpoint: {result['checkpoint']} (iteration {result['iteration']}, "
          f"{result['env_steps']} env steps, {result['seconds']:.0f} s)")
    return result


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
