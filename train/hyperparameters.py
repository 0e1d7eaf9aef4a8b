"""The hyperparameters of ``mozzie-train`` (:mod:`mozzie_train.sb3`): each algorithm's YAML file
``train/hyperparams/<algo>.yml`` (the ``mozzie_train.hyperparams`` data folder), read with a
safe loader, merged with a run's overrides (``--hyperparams``, ``--set``, the flags) and checked,
key by key, before anything is trained or written.
"""

from __future__ import annotations

import inspect
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule

from mozzie_envs.core.validation import require
from mozzie_envs.tasks import TASKS, Task, get_task
from mozzie_eval.common.io import to_jsonable
from mozzie_train import extractors, residual, warm_start

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: Hyperparameters train() consumes itself; all others are the algorithm's keyword arguments.
TRAIN_KEYS = ("n_timesteps", "n_envs", "policy", "policy_kwargs", "eval_freq", "eval_episodes",
              "checkpoint_freq", "noise_std", "normalize_reward", "warm_start",
              "train_config", "residual")
#: What may change when a run is resumed (the rest is fixed by the checkpoint).
RESUMABLE_KEYS = ("n_timesteps", "eval_freq", "eval_episodes", "checkpoint_freq")
#: Hyperparameters that may be given as ``lin_<value>`` (linear decay to 0).
SCHEDULES = ("learning_rate", "clip_range")
ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU,
    "leaky_relu": torch.nn.LeakyReLU, "gelu": torch.nn.GELU, "silu": torch.nn.SiLU}


class _Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader, except that ``3e-4`` is a float (YAML 1.1 wants ``3.0e-4``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[0-9][0-9_]*[eE][-+]?[0-9]+"
               r"|\.[0-9_]+(?:[eE][-+]?[0-9]+)?|\.(?:inf|Inf|INF))$|^\.(?:nan|NaN|NAN)$"),
    list("-+0123456789."))


def parse_yaml(text: str, source: str = "YAML") -> Any:
    """YAML text (safe; ``3e-4`` is a float). Malformed text, or a tag the safe loader refuses
    (``!!python/object/apply:…``: it would run code), is a one-line ValueError naming
    ``source`` (the file, or the ``--set`` assignment) and the line."""
    try:
        return yaml.load(text, Loader=_Loader)  # safe: _Loader is a SafeLoader
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ValueError(f"{source}: not valid YAML for the safe loader: {problem}{where}"
                         ) from err


def load_yaml(path: str | Path) -> dict[str, Any]:
    """A YAML file holding a mapping (an empty file is an empty mapping)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{path}: not a YAML text file ({err})") from err
    except IsADirectoryError as err:
        raise ValueError(f"{path} is a folder, not a YAML file") from err
    data = parse_yaml(text, str(path)) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of hyperparameters, not "
                         f"{type(data).__name__}")
    return data


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` merged over ``base`` (a new dict): mappings key by key, other values replaced."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def _algorithm(algo: str) -> tuple[str, type[BaseAlgorithm]]:
    name = str(algo).lower()
    if name not in ALGORITHMS:
        raise ValueError(f"algo={algo!r} must be one of {tuple(ALGORITHMS)}")
    return name, ALGORITHMS[name]


def load_hyperparams(algo: str, task_name: str) -> dict:
    """The hyperparameters of ``algo`` for a task: its entry in ``train/hyperparams/<algo>.yml``
    (by unversioned name; a versioned id is accepted) merged over the file's ``default``."""
    algo, _ = _algorithm(algo)
    name = get_task(task_name).name
    path = HYPERPARAMS_DIR / f"{algo}.yml"
    entries = load_yaml(path)
    unknown = sorted(set(entries) - {"default", *TASKS})
    if unknown:  # a misspelt task name would silently fall back to the default
        raise ValueError(f"{path}: entries {unknown} are not tasks; tasks: {sorted(TASKS)}")
    return merge(entries.get("default") or {}, entries.get(name) or {})


def set_dotted(mapping: dict[str, Any], assignment: str) -> dict[str, Any]:
    """Apply ``"key=value"`` or ``"outer.inner=value"`` (value: YAML) to ``mapping``."""
    key, eq, text = assignment.partition("=")
    if not eq or not key.strip():
        raise ValueError(f"--set {assignment!r}: write key=value")
    *outer, last = key.strip().split(".")
    node = mapping
    for part in outer:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ValueError(f"--set {assignment!r}: {part!r} is not a mapping")
    node[last] = parse_yaml(text, f"--set {assignment!r}")
    return mapping


def _integer(hp: dict[str, Any], key: str, minimum: int, optional: bool = False) -> None:
    value = hp.get(key)
    if value is None and optional:
        return
    ok = (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
          and math.isfinite(value) and float(value).is_integer() and value >= minimum)
    if not ok:
        name = "timesteps (n_timesteps)" if key == "n_timesteps" else key
        raise ValueError(f"{name}={value!r} must be an integer >= {minimum}")
    hp[key] = int(value)


def _activation(value: Any) -> type[torch.nn.Module]:
    """The activation class of ``policy_kwargs.activation_fn``: a name of
    :data:`ACTIVATIONS` or of a torch.nn module that SB3 can build with no arguments and that
    maps a tensor to one of its shape (an element-wise activation); otherwise a ValueError
    naming the key, not an error from inside SB3 that names only the class."""
    if isinstance(value, type) and issubclass(value, torch.nn.Module):
        cls = value
    else:
        cls = ACTIVATIONS.get(str(value).lower()) or getattr(torch.nn, str(value), None)
    rule = f"must be one of {sorted(ACTIVATIONS)} or a torch.nn activation's class name"
    if not (isinstance(cls, type) and issubclass(cls, torch.nn.Module)):
        raise ValueError(f"policy_kwargs.activation_fn={value!r} {rule}")
    try:  # SB3 calls activation_fn() and applies it between the layers
        probe = torch.zeros(2, 3)
        ok = cls()(probe).shape == probe.shape
    except Exception:  # a module that needs arguments, or is no element-wise function
        ok = False
    if not ok:
        raise ValueError(f"policy_kwargs.activation_fn={value!r} is not an activation "
                         f"(torch.nn.{cls.__name__}() does not map a tensor to one of its "
                         f"shape): it {rule}")
    return cls


def _activation_name(cls: type[torch.nn.Module]) -> str:
    return next((name for name, c in ACTIVATIONS.items() if c is cls), cls.__name__)


#: Hyperparameters that must be integers >= 1 (SB3 asserts some, fails late on others).
POSITIVE_INTEGERS = ("n_steps", "batch_size", "n_epochs", "buffer_size")
#: Hyperparameters that are fractions: (key, whether 0 is allowed); all are at most 1. A
#: discount γ > 1 makes returns diverge; SB3 would train on without a word.
FRACTIONS = (("gamma", False), ("gae_lambda", True), ("tau", False))


def _check_types(hp: dict[str, Any], cls: type[BaseAlgorithm]) -> None:
    """Each keyword argument of ``cls`` has the type of its default (a number for a number, a
    bool for a bool; ``lin_<value>`` for a schedule), so that a bad ``--set`` value is refused
    here, naming its key, rather than by an assertion or a TypeError deep inside SB3."""
    defaults = {name: p.default for name, p in inspect.signature(cls.__init__).parameters.items()}
    for key in POSITIVE_INTEGERS:
        if key in hp:
            _integer(hp, key, 1)
    for key, value in hp.items():
        default = defaults.get(key)
        if key in SCHEDULES and isinstance(value, str):
            try:
                float(value.removeprefix("lin_"))
                ok = value.startswith("lin_")
            except ValueError:
                ok = False
            if not ok:
                raise ValueError(f"{key}={value!r} must be a number or lin_<number> (linear decay)")
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{key}={value!r} must be true or false")
        elif isinstance(default, (int, float)) and key != "train_freq":
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not number or not math.isfinite(value):
                raise ValueError(f"{key}={value!r} must be a finite number (default {default!r})")
            if isinstance(default, int):
                if not float(value).is_integer():
                    raise ValueError(f"{key}={value!r} must be an integer (default {default!r})")
                hp[key] = int(value)


def check_hyperparams(hp: dict[str, Any], algo: str) -> dict[str, Any]:
    """Validate effective hyperparameters; returns them normalised (ints as ints, activation
    classes as names), as they are recorded. ValueError names the offending key."""
    algo, cls = _algorithm(algo)
    hp = dict(hp)
    for key in ("n_timesteps", "n_envs", "policy"):
        if key not in hp:
            raise ValueError(f"hyperparameter {key!r} is missing")
    _integer(hp, "n_timesteps", 1)
    _integer(hp, "n_envs", 1)
    _integer(hp, "eval_episodes", 1, optional=True)
    for key in ("eval_freq", "checkpoint_freq"):
        _integer(hp, key, 0, optional=True)
    hp.setdefault("eval_episodes", None)
    kwargs = dict(hp.get("policy_kwargs") or {})
    if "activation_fn" in kwargs:
        kwargs["activation_fn"] = _activation_name(_activation(kwargs["activation_fn"]))
    if "features_extractor_class" in kwargs:
        kwargs["features_extractor_class"] = extractors.features_extractor_name(
            extractors.features_extractor(kwargs["features_extractor_class"]))
    hp["policy_kwargs"] = kwargs
    if hp.get("warm_start") is not None:
        hp["warm_start"] = warm_start.check_warm_start(hp["warm_start"], algo)
    if hp.get("residual") is not None:
        hp["residual"] = residual.check_residual(hp["residual"], algo, hp.get("warm_start"))
    if hp.get("train_config") is not None and not isinstance(hp["train_config"], dict):
        raise ValueError(f"train_config={hp['train_config']!r} must be a mapping of "
                         "configuration fields to values")
    if "noise_std" in hp:
        if algo == "ppo":
            raise ValueError("noise_std: PPO explores with its stochastic policy and takes no "
                             "action noise (SAC and TD3 do)")
        std = hp["noise_std"]
        if not isinstance(std, (int, float)) or isinstance(std, bool) or not std >= 0:
            raise ValueError(f"noise_std={std!r} must be a number >= 0")
    accepted = set(inspect.signature(cls.__init__).parameters) - {
        "self", "policy", "env", "seed", "device", "verbose", "tensorboard_log", "policy_kwargs",
        "action_noise", "_init_setup_model"}
    unknown = sorted(set(hp) - set(TRAIN_KEYS) - accepted)
    if unknown:
        raise ValueError(f"hyperparameters {unknown} are neither mozzie-train's {list(TRAIN_KEYS)} "
                         f"nor keyword arguments of {cls.__name__}: {sorted(accepted)}")
    _check_types(hp, cls)
    for key, zero in FRACTIONS:
        if key in hp:
            value = hp[key]
            require((0 <= value if zero else 0 < value) and value <= 1, key, value,
                    f"be in {'[' if zero else '('}0, 1]")
    starts = inspect.signature(cls.__init__).parameters.get("learning_starts")
    if starts is not None:
        learning_starts = hp.get("learning_starts", starts.default)
        if hp["n_timesteps"] <= learning_starts:
            raise ValueError(f"timesteps={hp['n_timesteps']} must exceed learning_starts="
                             f"{learning_starts}: {cls.__name__} would collect random experience "
                             "and never learn (raise --timesteps or lower it with --set "
                             "learning_starts=N)")
    return to_jsonable(hp)


def _schedule(value: Any) -> Any:
    if isinstance(value, str) and value.startswith("lin_"):
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return value


def _effective_hyperparams(algo: str, task: Task, recorded: dict[str, Any] | None,
                           overrides: dict[str, Any] | None,
                           explicit: dict[str, Any]) -> dict[str, Any]:
    """YAML entry (or a resumed run's ``recorded`` ones) <- ``overrides`` <- explicit arguments
    (those not None), checked; a resume may change only :data:`RESUMABLE_KEYS`."""
    base = recorded if recorded is not None else load_hyperparams(algo, task.name)
    hp = merge(base, overrides or {})
    hp.update({key: value for key, value in explicit.items() if value is not None})
    hp = check_hyperparams(hp, algo)
    if recorded is not None:
        changed = sorted(key for key in set(hp) | set(recorded) if key not in RESUMABLE_KEYS
                         and hp.get(key) != recorded.get(key))
        if changed:
            raise ValueError(f"cannot change {changed} when resuming (the checkpoint fixes "
                             f"them; only {list(RESUMABLE_KEYS)} may change)")
    return hp


def effective_hyperparams(algo: str, task: Task, hyperparams: dict[str, Any] | None = None,
                          timesteps: int | None = None) -> dict[str, Any]:
    """The checked hyperparameters a new :func:`~mozzie_train.sb3.train` run of ``algo`` on
    ``task`` would use (the YAML entry, ``hyperparams`` over it, ``timesteps`` over both);
    ValueError names a bad one. For callers that start several runs and must refuse bad
    settings before writing."""
    return _effective_hyperparams(algo, task, None, hyperparams, {"n_timesteps": timesteps})
