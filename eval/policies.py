"""Policies by name: scripted baselines from a spec string, trained SB3 models from a path.

A *spec* is either

- a scripted policy: ``"Name"`` or ``"Name:key=value,key=value"`` (values are Python literals),
  where Name is one of the baselines of the team — pursuer:
  ``mozzie_baselines.pursuit.PURSUIT_LAWS``
  (e.g. ``"Naive:mu_star=0.4"``); guardians: ``mozzie_baselines.guardians.GUARDIAN_POLICIES`` (e.g.
  ``"RandomSwarming:k_r=0.2"``); intruders: :data:`INTRUDER_POLICIES` (``"Straight"``,
  ``"BreakAway"``); or
- a path to a model saved by Stable-Baselines3 (``.zip``; the algorithm is read from the file),
  wrapped as a deterministic :class:`~mozzie_envs.sb3.FrozenPolicy`.

Every policy returned maps the team's batch observations to batch actions and keeps the
baselines' optional ``bind(config)`` / ``reset(seed=...)`` interface.

Loading a model runs code: an SB3 ``.zip`` holds pickled objects (so does ``vecnormalize.pkl``),
and a crafted file executes whatever it was made to when it is loaded. Load only models you
trust; :func:`load_model` says so once per file with an :class:`UntrustedModelWarning`.
"""

from __future__ import annotations

import ast
import inspect
import json
import warnings
import zipfile
from pathlib import Path
from typing import Any

from mozzie_envs.guardians.intruders import BreakAway, Straight

#: Scripted intruder flight policies by name (the learning intruder's interface).
INTRUDER_POLICIES = {"Straight": Straight, "BreakAway": BreakAway}
#: SB3 algorithms by the package of their policy classes.
ALGORITHMS = ("ppo", "sac", "td3", "a2c", "ddpg")


class UntrustedModelWarning(UserWarning):
    """A model (a pickle inside) is being loaded from a file: a crafted file runs code."""


#: Files already warned about by :func:`warn_untrusted` (once per file and process).
_WARNED: set[str] = set()


def warn_untrusted(path: str | Path, stacklevel: int = 2) -> None:
    """Warn (once per file) that loading ``path`` unpickles it, i.e. may run its code."""
    key = str(Path(path).resolve())
    if key in _WARNED:
        return
    _WARNED.add(key)
    warnings.warn(f"loading {path}: model files are pickles and run code when loaded; load only "
                  "files you trust", UntrustedModelWarning, stacklevel=stacklevel + 1)


def parse_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``"Name"`` or ``"Name:key=value,key=value"`` -> (name, keywords)."""
    name, _, params = str(spec).partition(":")
    kwargs: dict[str, Any] = {}
    for item in filter(None, (p.strip() for p in params.split(","))):
        key, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"{spec!r}: keywords are written key=value, got {item!r}")
        if key.strip() in kwargs:
            raise ValueError(f"{spec!r}: keyword {key.strip()!r} is given twice")
        try:
            kwargs[key.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError) as err:
            raise ValueError(f"{spec!r}: {value.strip()!r} is not a Python literal") from err
    return name.strip(), kwargs


def scripted_policies(team: str) -> dict[str, type]:
    """The scripted policy classes of a team, by name."""
    if team in ("pursuer", "target"):
        from mozzie_baselines.pursuit import PURSUIT_LAWS

        if team == "target":
            raise ValueError("team='target' has no scripted baselines: the scripted targets are "
                             "part of the environment (PursuitConfig.target)")
        return dict(PURSUIT_LAWS)
    if team == "guardians":
        from mozzie_baselines.guardians import GUARDIAN_POLICIES

        return dict(GUARDIAN_POLICIES)
    if team == "intruders":
        return dict(INTRUDER_POLICIES)
    if team == "males":
        from mozzie_baselines.mosquito import MALE_POLICIES

        return dict(MALE_POLICIES)
    raise ValueError(f"team={team!r} must be one of pursuer, guardians, intruders, males")


def is_model_path(spec: Any) -> bool:
    """Whether ``spec`` names a saved model (a ``.zip`` path or an existing file)."""
    text = str(spec)
    try:
        return text.endswith(".zip") or Path(text).is_file()
    except OSError:  # e.g. a long scripted spec: "File name too long"
        return False


def model_algorithm(path: str | Path) -> str:
    """The SB3 algorithm ("ppo", "sac", …) of a saved model, read from its ``data`` entry."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"policy={str(path)!r}: no such model file")
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as err:
        raise ValueError(f"policy={str(path)!r} is not a Stable-Baselines3 model zip") from err
    module = str(data.get("policy_class", {}).get("__module__", ""))
    for algo in ALGORITHMS:
        if f".{algo}." in f".{module}.":
            return algo
    # PPO and A2C share the on-policy classes of common.policies; only PPO clips.
    if module.endswith("common.policies"):
        return "ppo" if "clip_range" in data else "a2c"
    raise ValueError(f"policy={str(path)!r}: cannot tell its algorithm from {module!r}")


def load_model(path: str | Path, device: str = "cpu") -> Any:
    """Load a saved SB3 model (its algorithm read from the file), on ``device``.

    Emits an :class:`UntrustedModelWarning` (once per file): loading unpickles the file.
    """
    import stable_baselines3

    algo = model_algorithm(path)
    warn_untrusted(path)
    try:
        return getattr(stable_baselines3, algo.upper()).load(str(path), device=device)
    except (zipfile.BadZipFile, EOFError, KeyError, RuntimeError) as err:
        raise ValueError(f"policy={str(path)!r}: cannot load the model ({err})") from err


def team_spaces(config: Any, team: str) -> tuple[Any, Any]:
    """The observation and action spaces of one row of ``team`` under ``config``, as
    :class:`~mozzie_envs.sb3.SharedVecEnv` (which trains the models) builds them."""
    from mozzie_envs.sb3 import SharedVecEnv

    try:
        env = SharedVecEnv(config, 1, team=team)
    except ValueError:  # the other team learns too and needs a stand-in (never called here)
        env = SharedVecEnv(config, 1, team=team, opponent=lambda obs: obs)
    return env.observation_space, env.action_space


def check_model_spaces(model: Any, config: Any, team: str, name: Any) -> None:
    """Refuse a model whose observation or action shape is not ``team``'s under ``config``
    (a model trained for another task or team), before it is asked for an action."""
    obs_space, act_space = team_spaces(config, team)
    got = (getattr(model.observation_space, "shape", None), getattr(model.action_space, "shape",
                                                                     None))
    want = (obs_space.shape, act_space.shape)
    if got != want:
        raise ValueError(f"policy={str(name)!r} observes {got[0]} and acts {got[1]}, but team "
                         f"{team!r} here observes {want[0]} and acts {want[1]}: the model was "
                         "trained for another task or team")


def _make_scripted(cls: type, kwargs: dict[str, Any], spec: Any) -> Any:
    """``cls(**kwargs)``; an unknown keyword or a value of the wrong type is a ValueError."""
    parameters = inspect.signature(cls).parameters
    if not any(p.kind is p.VAR_KEYWORD for p in parameters.values()):
        unknown = sorted(set(kwargs) - set(parameters))
        if unknown:
            raise ValueError(f"policy {spec!r}: {cls.__name__} takes no keyword {unknown}; its "
                             f"keywords: {sorted(parameters)}")
    try:
        return cls(**kwargs)
    except TypeError as err:
        raise ValueError(f"policy {spec!r}: {err}") from err


def make_policy(spec: Any, team: str, config: Any = None, action_repeat: int = 1) -> Any:
    """The policy of ``spec`` for ``team`` (see the module docstring).

    Pursuit laws get the config's ``command_limit`` so that their normalisation matches the
    environment. A model file's spaces are checked against ``team``'s under ``config`` (when
    given). Models (a path, or an SB3 object with ``predict``) become a
    :class:`~mozzie_envs.sb3.FrozenPolicy` deciding every ``action_repeat`` steps, as they were
    trained. Another object (a policy already) is returned as is.
    """
    from mozzie_envs.sb3 import FrozenPolicy

    if not isinstance(spec, (str, Path)):
        if callable(getattr(spec, "predict", None)) and not callable(spec):
            return FrozenPolicy(spec, action_repeat=action_repeat)
        return spec
    if is_model_path(spec):
        model = load_model(spec)
        if config is not None:
            check_model_spaces(model, config, team, spec)
        return FrozenPolicy(model, action_repeat=action_repeat)
    name, kwargs = parse_spec(str(spec))
    classes = scripted_policies(team)
    if name not in classes:
        raise ValueError(f"policy {spec!r} for team {team!r} must be a model path or one of "
                         f"{sorted(classes)}")
    if team == "pursuer" and config is not None:
        kwargs.setdefault("command_limit", config.command_limit)
    return _make_scripted(classes[name], kwargs, spec)


def task_policy(spec: Any, team: str, task: Any) -> Any:
    """:func:`make_policy` for a task: its configuration and its learners' action repeat."""
    return make_policy(spec, team, task.config, task.action_repeat)


def policy_label(spec: Any) -> str:
    """A short name for tables: the spec itself, or the model's run folder and file."""
    if isinstance(spec, (str, Path)) and is_model_path(spec):
        path = Path(spec)
        return f"{path.parent.name}/{path.stem}" if path.parent.name else path.stem
    return str(spec) if isinstance(spec, (str, Path)) else repr(spec)


__all__ = ["INTRUDER_POLICIES", "UntrustedModelWarning", "check_model_spaces", "is_model_path",
           "load_model", "make_policy", "model_algorithm", "parse_spec", "policy_label",
           "scripted_policies", "task_policy", "team_spaces", "warn_untrusted"]
