"""Train a Stable-Baselines3 agent (PPO, SAC or TD3) on a benchmark task of mozzie_envs.tasks.

Usage::

    mozzie-train --task guardians-gamma0.9 --algo ppo
    mozzie-train --task pursuit-noisy --algo sac --timesteps 200000 --seed 1
    mozzie-train --task guardians-vs-intruders --team intruders --opponent Static
    mozzie-train --task pursuit-intercept --set n_envs=32 --set policy_kwargs.net_arch=[128]
    mozzie-train --task guardians-gamma0.9 --algo ppo --timesteps 2000000 --resume
        [--run-dir D] [--hyperparams FILE.yml] [--eval-freq N] [--eval-episodes N]
        [--checkpoint-freq N] [--no-progress] [--no-tensorboard] [--verbose] [--device cpu]

One policy is shared by every agent of the learning team (``--team``, default the task's first
side): the environment is :class:`~mozzie_envs.sb3.SharedVecEnv`, one batched core whose
``n_envs`` environments × N agents are SB3's rows, under ``VecMonitor``. Timesteps count rows
(a step of 8 guardian environments is 80 timesteps). In a two-team game the other team is
played by ``--opponent`` (a scripted spec such as ``VelocityAlignment``, or a saved model's
``.zip``; default: the side's ``opponent`` of the task); elsewhere it is scripted inside the
environment and ``--opponent`` must be left out. The learner decides every
``task.action_repeat`` steps (the guardian tasks: 5 steps, 0.1 s; its action is held in between,
see :class:`~mozzie_envs.sb3.SharedVecEnv`), so one timestep is that many environment steps;
with ``normalize_reward: true`` the rewards are scaled by VecNormalize (observations untouched).

Hyperparameters are data: ``train/hyperparams/<algo>.yml`` (its task entry merged over its
``default``; the keys are documented in ``ppo.yml``), then ``--hyperparams FILE.yml`` (a flat
mapping, e.g. a run's ``hyperparams.yml``), then ``--set key=value`` (YAML values; dotted keys
reach into mappings), then the explicit flags (``--timesteps`` etc.). Mappings merge key by key.

Warm starts and residuals: ``warm_start`` clones a scripted teacher into the policy before PPO
(:mod:`mozzie_train.warm_start`); ``residual`` instead makes PPO learn a bounded correction on
top of a scripted base that acts at every step (:mod:`mozzie_train.residual`; the saved model
carries its base, so evaluation plays the composed policy). The two do not combine.

Run directory (default ``runs/<task id>/<algo>_<team>_seed<seed>/``)::

    run.json            task (to_dict), algo, team, seed, timesteps target, effective
                        hyperparameters, opponent, argv, versions, platform, git revision and
                        dirty flag, start/end times, one entry per resume
    hyperparams.yml     the effective hyperparameters (reusable with --hyperparams)
    progress.csv, tb/   SB3's logs (CSV; TensorBoard unless --no-tensorboard), incl. eval/*
    checkpoint.zip      the model every checkpoint_freq timesteps and at the end, with
    checkpoint.json     {"num_timesteps", "time", "replay_buffer"}, and for SAC/TD3
    replay_buffer.pkl   the replay buffer (vecnormalize.pkl: the reward normaliser's statistics)
    evaluations.json    the learning curve: protocol, best record, one record per evaluation
    evaluations.csv     the same records as a table
    best_model.zip      the model with the best validation score so far
    model.zip           the final model (``mozzie-evaluate --policy .../model.zip``)

Every file is written atomically (temporary file in the same folder, then ``os.replace``).

Validation: every ``eval_freq`` timesteps and at the end, the model (deterministic actions) plays
``eval_episodes`` episodes of the task's protocol seeded ``task.seed + 1_000_000 + t``. The test
episodes of ``mozzie-evaluate`` are ``task.seed + t`` for t below the task's
``episodes`` (≤ 1000), so model selection (``best_model.zip``) never sees a test episode; the
training environments are seeded ``seed + b`` and stay clear of both for seeds below 10⁶.

Reproducibility: SB3 is seeded with ``--seed`` (Python, NumPy, PyTorch, the action space and
the environments) and PyTorch runs on ``--torch-threads`` threads (default 1: the result then
does not depend on the machine's core count, and small MLPs gain nothing from more), so the same
seed, code, machine and thread count give bit-identical parameters. Two threads speed up the
slot encoder's PPO updates on an otherwise idle 2-core machine (``python -m eval.train_speed``
measures it); beside another job they make it slower.

Resume: ``--resume`` loads ``checkpoint.zip`` (and the replay buffer) from the run directory,
checks that ``run.json`` has the same task, configuration, algorithm, team and seed, and trains
on to ``--timesteps`` (``num_timesteps`` continues from the checkpoint). Only the budget and the
evaluation/checkpoint settings may change at a resume. The environments restart their episodes
and every random generator is reseeded with ``seed + checkpoint timesteps``, so a resumed run is
reproducible but not bit-identical to an uninterrupted one; nothing saved is lost: earlier
evaluations are kept (except those made after the checkpoint, whose model is gone), and
``progress.csv`` and ``tb/`` continue as one learning curve: the rows a killed process logged
after the checkpoint are cut from ``progress.csv`` (with a partial last line) and hidden from
TensorBoard by the new event file's purge step (see :func:`mozzie_train.runs.make_logger`). A
missing ``replay_buffer.pkl`` or ``vecnormalize.pkl`` is warned about (training goes on with an
empty buffer / fresh reward statistics); a damaged one, or a damaged ``checkpoint.zip``, is an
error naming the file. Temporary files left by a killed save (``.model.zip.*.tmp``) are removed
when a run starts or resumes. Without ``--resume`` a run directory that holds a checkpoint is
refused. Ctrl-C saves a checkpoint before stopping.

Off-policy algorithms (SAC, TD3) learn only after ``learning_starts`` timesteps: a budget that
does not exceed it is refused.

Loading runs code: ``checkpoint.zip``, ``replay_buffer.pkl``, ``vecnormalize.pkl`` and an
``--opponent`` model are pickles, and a crafted file executes code when it is loaded. Resume
only run directories, and play only models, that you trust (each file loaded is named in an
``UntrustedModelWarning``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from mozzie_envs.core.validation import require
from mozzie_envs.sb3 import SharedVecEnv
from mozzie_envs.tasks import VALIDATION_OFFSET, Task, get_task
from mozzie_eval.benchmark.policies import make_policy, policy_label, task_policy, warn_untrusted
from mozzie_eval.ceiling import planner_teacher
from mozzie_eval.common.io import check_output_dir, remove_stale_temps, write_text_atomic
from mozzie_eval.common.sweep import prepare_policy
from mozzie_train import extractors, residual, warm_start
from mozzie_train.callbacks import (
    CheckpointCallback,
    PhaseTimer,
    ValidationCallback,
    read_evaluations,
    save_checkpoint,
    save_model_atomic,
)
from mozzie_train.hyperparameters import (
    ALGORITHMS,
    SCHEDULES,
    TRAIN_KEYS,
    _activation,
    _algorithm,
    _effective_hyperparams,
    _schedule,
    load_yaml,
    set_dotted,
)
from mozzie_train.hyperparameters import HYPERPARAMS_DIR as HYPERPARAMS_DIR
from mozzie_train.hyperparameters import check_hyperparams as check_hyperparams
from mozzie_train.hyperparameters import effective_hyperparams as effective_hyperparams
from mozzie_train.hyperparameters import load_hyperparams as load_hyperparams
from mozzie_train.hyperparameters import parse_yaml as parse_yaml
from mozzie_train.runs import (
    CHECKPOINT_ZIP,
    HYPERPARAMS_YML,
    MODEL_ZIP,
    REPLAY_BUFFER,
    TENSORBOARD_DIR,
    VECNORMALIZE_PKL,
    check_same_run,
    make_logger,
    now,
    read_run_json,
    run_metadata,
    write_run_json,
)


@dataclass
class TrainResult:
    """What :func:`train` returns: where the run lives and how it ended.

    ``evaluations``: every validation record of the run (a resumed run's earlier ones first);
    ``seconds``: the wall time of this call.
    """

    run_dir: Path
    model_path: Path
    num_timesteps: int
    evaluations: list[dict]
    seconds: float


# -------------------------------------------------------------------------------- the model
def _make_model(cls: type[BaseAlgorithm], hp: dict[str, Any], venv: Any, seed: int, device: str,
                verbose: int, tensorboard_log: str | None) -> BaseAlgorithm:
    kwargs = {key: _schedule(value) if key in SCHEDULES else value
              for key, value in hp.items() if key not in TRAIN_KEYS}
    policy_kwargs = dict(hp["policy_kwargs"])
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = _activation(policy_kwargs["activation_fn"])
    if "features_extractor_class" in policy_kwargs:
        policy_kwargs["features_extractor_class"] = extractors.features_extractor(
            policy_kwargs["features_extractor_class"])
    if hp.get("noise_std") is not None:
        dim = venv.action_space.shape[-1]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(dim), float(hp["noise_std"])
                                                   * np.ones(dim))
    try:
        return cls(hp["policy"], venv, policy_kwargs=policy_kwargs, seed=seed, device=device,
                   verbose=verbose, tensorboard_log=tensorboard_log, **kwargs)
    except (AssertionError, TypeError, ValueError) as err:  # SB3 asserts on its arguments
        raise ValueError(f"{cls.__name__} refuses the hyperparameters: {err}") from err


def _unpickling(path: Path, load: Any) -> Any:
    """``load()`` of the pickle-holding file ``path``, after an :class:`UntrustedModelWarning`;
    a file that does not load (whatever unpickling raises) becomes a ValueError naming it."""
    warn_untrusted(path, stacklevel=3)
    try:
        return load()
    except Exception as err:  # unpickling a truncated file can raise almost anything
        raise ValueError(f"cannot resume: cannot load {path}, truncated, damaged or not this "
                         f"run's ({type(err).__name__}: {err})") from err


def _load_checkpoint(cls: type[BaseAlgorithm], run_dir: Path, venv: Any, seed: int, device: str,
                     verbose: int, tensorboard_log: str | None) -> BaseAlgorithm:
    path = run_dir / CHECKPOINT_ZIP
    model = _unpickling(path, lambda: cls.load(path, env=venv, device=device, verbose=verbose,
                                               tensorboard_log=tensorboard_log))
    if hasattr(model, "replay_buffer"):
        buffer = run_dir / REPLAY_BUFFER
        if buffer.exists():
            _unpickling(buffer, lambda: model.load_replay_buffer(buffer))
        else:
            warnings.warn(f"{buffer} is missing: training resumes with an empty replay buffer",
                          stacklevel=3)
    # load() reseeds with the run's seed, which would replay the first episodes and noise.
    model.set_random_seed(seed + model.num_timesteps)
    return model


def normalized_rewards(venv: Any, gamma: float, saved: Path | None) -> VecNormalize:
    """Rewards scaled by the running SD of the discounted return (observations untouched, so
    the trained policy needs no statistics to act); ``saved`` restores a checkpoint's (a missing
    file is warned about and the statistics start afresh)."""
    if saved is not None:
        if saved.exists():
            return _unpickling(saved, lambda: VecNormalize.load(str(saved), venv))
        warnings.warn(f"{saved} is missing: training resumes with fresh reward-normalisation "
                      "statistics", stacklevel=3)
    return VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=float(gamma))


def _resolve_opponent(task: Task, team: str, opponent: Any) -> tuple[Any, str | None]:
    """The other team's policy object and its label (None where the core plays it)."""
    if task.family != "game":
        # SharedVecEnv refuses an opponent where the other team is scripted, and says why.
        return opponent, None if opponent is None else policy_label(opponent)
    spec = task.side(team).opponent if opponent is None else opponent
    other = next(t for t in task.teams if t != team)
    return task_policy(spec, other, task), policy_label(spec)


#: Torch device types mozzie-train runs on (with "auto": CUDA if there is a GPU, else CPU).
DEVICE_TYPES = ("cpu", "cuda", "mps")


def check_device(device: Any) -> str:
    """The torch device to train on, checked before any work: ``"auto"`` (CUDA when a GPU is
    available, else CPU: returned resolved, so that ``run.json`` records the device used),
    ``"cpu"``, ``"cuda"``/``"cuda:N"`` with that GPU present, or ``"mps"`` where available.
    Anything else is a one-line ValueError naming ``device`` (not a torch RuntimeError, nor a
    run that records a GPU it never had)."""
    text = str(device)
    if text == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    try:
        dev = torch.device(text)
    except (RuntimeError, TypeError, ValueError) as err:
        raise ValueError(f"device={text!r} is not a torch device; use one of 'auto', "
                         f"{', '.join(repr(t) for t in DEVICE_TYPES)} (or 'cuda:N')") from err
    require(dev.type in DEVICE_TYPES, "device", text, f"be 'auto' or of type {DEVICE_TYPES}")
    if dev.type == "cuda":
        gpus = torch.cuda.device_count() if torch.cuda.is_available() else 0
        require((dev.index or 0) < gpus, "device", text,
                f"name a CUDA GPU of this machine, which has {gpus} "
                f"(torch {torch.__version__}{'' if torch.version.cuda else ', a CPU-only build'})"
                "; use --device cpu")
    if dev.type == "mps":
        require(torch.backends.mps.is_available(), "device", text,
                "be available (this machine has no usable MPS device); use --device cpu")
    return text


def default_run_dir(task: Task | str, algo: str, seed: int, team: str) -> Path:
    """``runs/<task id>/<algo>_<team>_seed<seed>`` (relative to the working directory)."""
    task = get_task(task) if isinstance(task, str) else task
    return Path("runs") / task.id / f"{algo}_{team}_seed{seed}"


# -------------------------------------------------------------------------------- training
def train(task: Task | str, algo: str = "ppo", *, timesteps: int | None = None, seed: int = 0,
          team: str | None = None, opponent: Any = None, run_dir: str | Path | None = None,
          resume: bool = False, hyperparams: dict | None = None, progress_bar: bool = False,
          tensorboard: bool = True, eval_freq: int | None = None,
          eval_episodes: int | None = None, checkpoint_freq: int | None = None,
          device: str = "cpu", verbose: int = 0, torch_threads: int = 1) -> TrainResult:
    """Train ``algo`` for ``team`` on ``task`` into ``run_dir`` (see the module docstring).

    ``timesteps``/``eval_freq``/``eval_episodes``/``checkpoint_freq`` override the
    hyperparameters' ``n_timesteps`` etc.; ``hyperparams`` is merged over the YAML entry (over
    the run's recorded ones with ``resume``). ``opponent``: the other team of a game (a policy
    object, a spec or a model path; None: the side's default). Sets PyTorch to
    ``torch_threads`` intra-op threads (default 1; see the module docstring). Raises ValueError
    for an unknown algo/task/team, bad hyperparameters, bad ``torch_threads``, a run directory
    with a checkpoint without ``resume``, or ``resume`` without one.
    """
    start = time.perf_counter()
    if not isinstance(torch_threads, (int, np.integer)) or isinstance(torch_threads, bool) \
            or torch_threads < 1:
        raise ValueError(f"torch_threads={torch_threads!r} must be an integer >= 1")
    torch.set_num_threads(int(torch_threads))
    device = check_device(device)
    task = get_task(task) if isinstance(task, str) else task
    algo, cls = _algorithm(algo)
    team = task.side(team).team
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    seed = int(seed)
    run_dir = Path(run_dir) if run_dir is not None else default_run_dir(task, algo, seed, team)
    check_output_dir(run_dir, "run_dir")  # before the training it would then lose
    has_checkpoint = (run_dir / CHECKPOINT_ZIP).exists()
    if resume and not has_checkpoint:
        raise ValueError(f"resume: {run_dir} holds no {CHECKPOINT_ZIP} to resume from")
    if not resume and has_checkpoint:
        raise ValueError(f"{run_dir} already holds a run (its {CHECKPOINT_ZIP}): pass --resume "
                         "(resume=True) to continue it, or pick another --run-dir")

    meta = read_run_json(run_dir) if resume else None
    if meta is not None:
        check_same_run(meta, task, algo, team, seed)
    explicit = {"n_timesteps": timesteps, "eval_freq": eval_freq, "eval_episodes": eval_episodes,
                "checkpoint_freq": checkpoint_freq}
    hp = _effective_hyperparams(algo, task, None if meta is None else meta["hyperparams"],
                                hyperparams, explicit)

    settings = hp.get("warm_start")
    teacher = None  # made before the run directory, so that a bad spec leaves none behind
    if settings is not None:
        spec = _scripted_spec(task, team, warm_start.teacher_spec(settings, team))
        teacher = prepare_policy(make_policy(spec, team, task.config), task.config, seed)
    res = hp.get("residual")
    if res is not None:  # the base, resolved and bound before the run directory exists
        res = {**res, "base": _scripted_spec(task, team, warm_start.team_spec(
            res["base"], team, "residual.base", "base"))}
        base = prepare_policy(make_policy(res["base"], team, task.config), task.config, seed)
    opponent, opponent_label = _resolve_opponent(task, team, opponent)
    # train_config changes the training environments only (e.g. their reward terms); the
    # validation and the test episodes are the task's.
    trained_on = task.with_config(**hp["train_config"]) if hp.get("train_config") else task
    venv = SharedVecEnv(trained_on.config, hp["n_envs"], team=team, opponent=opponent,
                        seed=seed, action_repeat=task.action_repeat)
    if res is not None:
        venv = residual.ResidualVecEnv(venv, base, res["scale"])
    venv = VecMonitor(venv)
    if hp.get("normalize_reward"):
        venv = normalized_rewards(venv, hp.get("gamma", 0.99),
                                  run_dir / VECNORMALIZE_PKL if resume else None)
    remove_stale_temps(run_dir)  # of a save that a killed process left unfinished
    tb_dir = str(run_dir / TENSORBOARD_DIR) if tensorboard else None
    if meta is not None:
        model = _load_checkpoint(cls, run_dir, venv, seed, device, verbose, tb_dir)
        evaluations = read_evaluations(run_dir, model.num_timesteps)
        meta.setdefault("resumes", []).append({
            "time": now(), "from_timesteps": int(model.num_timesteps),
            "timesteps": hp["n_timesteps"], "opponent": opponent_label, "argv": list(sys.argv)})
        meta.update(timesteps=hp["n_timesteps"], hyperparams=hp)
    else:
        model = _make_model(cls, hp, venv, seed, device, verbose, tb_dir)
        evaluations = []
        meta = run_metadata(task, algo, team, seed, hp["n_timesteps"], hp, opponent_label,
                            device)
    run_dir.mkdir(parents=True, exist_ok=True)  # once the model is made: a refusal leaves none
    write_run_json(run_dir, meta)
    write_text_atomic(run_dir / HYPERPARAMS_YML, yaml.safe_dump(hp, sort_keys=False))

    validation = ValidationCallback(
        task, team, opponent, hp["eval_episodes"] or task.quick_episodes,
        task.seed + VALIDATION_OFFSET, hp.get("eval_freq"), run_dir, evaluations)
    checkpoint = CheckpointCallback(run_dir, hp.get("checkpoint_freq"),
                                    done_at=model.num_timesteps if resume else None)
    logger = make_logger(run_dir, tensorboard, verbose,
                         resume_from=int(model.num_timesteps) if resume else None)
    model.set_logger(logger)
    timer = PhaseTimer()  # first, so that the validation at the end is not counted
    callbacks = [timer, validation, checkpoint]
    if teacher is not None and not resume:  # a resumed run is past its warm start
        _warm_start(model, teacher, spec, settings, seed, validation, run_dir, meta)
    if res is not None and not resume:  # the loaded checkpoint carries its residual settings
        residual.zero_residual(model, res["base"], res["scale"])
        meta["residual"] = res
        validation.init_callback(model)
        # Timestep 0 is the base itself: the curve's first point, never best_model.zip (which
        # is always a trained correction, so that the learned result is the learner's).
        validation.fire(eligible=False)
        write_run_json(run_dir, meta)
    # Critic burn-in (a warm start's or a residual's): the first updates use advantages of a
    # critic that has seen the starting policy's returns, not of a random one.
    burn_in = max(settings["critic_timesteps"] if settings else 0,
                  res["critic_timesteps"] if res else 0)
    if burn_in > model.num_timesteps:
        callbacks.append(warm_start.FrozenActor(burn_in))
    if settings is not None and settings["kickstart_timesteps"] > model.num_timesteps:
        callbacks.append(warm_start.Kickstart(teacher, settings, seed))
    try:
        model.learn(max(hp["n_timesteps"] - model.num_timesteps, 0),
                    callback=CallbackList(callbacks),
                    reset_num_timesteps=not resume, progress_bar=progress_bar)
    except KeyboardInterrupt:
        save_checkpoint(model, run_dir)  # so that --resume loses at most the current rollout
        raise
    finally:
        logger.close()
    model_path = save_model_atomic(model, run_dir / MODEL_ZIP)
    seconds = time.perf_counter() - start
    meta.update(end_time=now(), num_timesteps=int(model.num_timesteps),
                final_evaluation=validation.evaluations[-1] if validation.evaluations else None)
    write_run_json(run_dir, meta)
    return TrainResult(run_dir=run_dir, model_path=model_path,
                       num_timesteps=int(model.num_timesteps),
                       evaluations=validation.evaluations, seconds=seconds)


def _scripted_spec(task: Task, team: str, spec: str) -> str:
    """``spec``, with ``"planner"`` resolved to the side's model-based reference
    (:func:`mozzie_eval.ceiling.planner_teacher`)."""
    return planner_teacher(task, team) if spec == "planner" else spec


def _warm_start(model: BaseAlgorithm, teacher: Any, teacher_spec: str, settings: dict[str, Any],
                seed: int, validation: ValidationCallback, run_dir: Path,
                meta: dict[str, Any]) -> None:
    """Behaviour-clone the bound scripted ``teacher`` into the fresh ``model``
    (:mod:`mozzie_train.warm_start`), record it in ``run.json`` and validate the clone as the
    learning curve's first point (timestep 0)."""
    meta["warm_start"] = warm_start.behaviour_clone(model, teacher, settings, seed)
    meta["warm_start"]["teacher_spec"] = teacher_spec  # what "planner" resolved to
    validation.init_callback(model)
    validation.fire()
    write_run_json(run_dir, meta)


# ------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", required=True, help="task name or id (mozzie_envs.tasks)")
    parser.add_argument("--algo", default="ppo", choices=tuple(ALGORITHMS))
    parser.add_argument("--timesteps", type=int, default=None, help="budget (n_timesteps)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--team", default=None, help="learning side (default: the task's first)")
    parser.add_argument("--opponent", default=None,
                        help="the other team of a game: scripted spec or model .zip (a pickle: "
                        "load only trusted files)")
    parser.add_argument("--run-dir", type=Path, default=None)
    parser.add_argument("--resume", action="store_true",
                        help="continue from checkpoint.zip (pickles: resume only run "
                        "directories you trust)")
    parser.add_argument("--hyperparams", type=Path, default=None,
                        help="YAML mapping merged over the task's entry")
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="KEY=VALUE", help="override one hyperparameter (YAML value)")
    parser.add_argument("--eval-freq", type=int, default=None,
                        help="validate every N timesteps, >= 0 (0: only at the end)")
    parser.add_argument("--eval-episodes", type=int, default=None)
    parser.add_argument("--checkpoint-freq", type=int, default=None)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-tensorboard", action="store_true", help="no tb/ logs")
    parser.add_argument("--verbose", action="store_true", help="SB3's logs on stdout")
    parser.add_argument("--device", default="cpu",
                        help="torch device: cpu (default), cuda, cuda:N, mps or auto; refused "
                        "where this machine does not have it")
    parser.add_argument("--torch-threads", type=int, default=1,
                        help="PyTorch intra-op threads (default 1; 2 speeds up the slot encoder's "
                        "updates by ~1.4x on an otherwise idle 2-core machine, and slows "
                        "everything down when other jobs hold the cores)")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> TrainResult:
    """CLI entry point: train, then print the run directory and the final validation score."""
    args = parse_args(argv)
    overrides = load_yaml(args.hyperparams) if args.hyperparams else {}
    for assignment in args.assignments:
        set_dotted(overrides, assignment)
    result = train(args.task, args.algo, timesteps=args.timesteps, seed=args.seed,
                   team=args.team, opponent=args.opponent, run_dir=args.run_dir,
                   resume=args.resume, hyperparams=overrides, progress_bar=not args.no_progress,
                   tensorboard=not args.no_tensorboard, eval_freq=args.eval_freq,
                   eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq,
                   device=args.device, verbose=int(args.verbose),
                   torch_threads=args.torch_threads)
    print(f"run dir: {result.run_dir}")
    if result.evaluations:
        last = result.evaluations[-1]
        metric = get_task(args.task).side(args.team).metric
        score, low, high = (f"{math.nan if v is None else v:.4g}"
                            for v in (last["score"], last["ci_low"], last["ci_high"]))
        print(f"final validation {metric} = {score} [{low}, {high}] at {last['timesteps']} "
              f"timesteps ({result.seconds:.0f} s)")
    return result


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
