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
"""

from __future__ import annotations

import ast
import json
import zipfile
from pathlib import Path
from typing import Any

from mozzie_envs.guardians.intruders import BreakAway, Straight

#: Scripted intruder flight policies by name (the learning intruder's interface).
INTRUDER_POLICIES = {"Straight": Straight, "BreakAway": BreakAway}
#: SB3 algorithms by the package of their policy classes.
ALGORITHMS = ("ppo", "sac", "td3", "a2c", "ddpg")


def parse_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``"Name"`` or ``"Name:key=value,key=value"`` -> (name, keywords)."""
    name, _, params = str(spec).partition(":")
    kwargs: dict[str, Any] = {}
    for item in filter(None, (p.strip() for p in params.split(","))):
        key, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"{spec!r}: keywords are written key=value, got {item!r}")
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
    raise ValueError(f"team={team!r} must be one of pursuer, guardians, intruders")


def is_model_path(spec: Any) -> bool:
    """Whether ``spec`` names a saved model (a ``.zip`` path or an existing file)."""
    text = str(spec)
    return text.endswith(".zip") or Path(text).is_file()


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
    """Load a saved SB3 model (its algorithm read from the file), on ``device``."""
    import stable_baselines3

    algo = model_algorithm(path)
    return getattr(stable_baselines3, algo.upper()).load(str(path), device=device)


def make_policy(spec: Any, team: str, config: Any = None, action_repeat: int = 1) -> Any:
    """The policy of ``spec`` for ``team`` (see the module docstring).

    Pursuit laws get the config's ``command_limit`` so that their normalisation matches the
    environment. Models (a path, or an SB3 object with ``predict``) become a
    :class:`~mozzie_envs.sb3.FrozenPolicy` deciding every ``action_repeat`` steps, as they were
    trained. Another object (a policy already) is returned as is.
    """
    from mozzie_envs.sb3 import FrozenPolicy

    if not isinstance(spec, (str, Path)):
        if callable(getattr(spec, "predict", None)) and not callable(spec):
            return FrozenPolicy(spec, action_repeat=action_repeat)
        return spec
    if is_model_path(spec):
        return FrozenPolicy(load_model(spec), action_repeat=action_repeat)
    name, kwargs = parse_spec(str(spec))
    classes = scripted_policies(team)
    if name not in classes:
        raise ValueError(f"policy {spec!r} for team {team!r} must be a model path or one of "
                         f"{sorted(classes)}")
    if team == "pursuer" and config is not None:
        kwargs.setdefault("command_limit", config.command_limit)
    return classes[name](**kwargs)


def task_policy(spec: Any, team: str, task: Any) -> Any:
    """:func:`make_policy` for a task: its configuration and its learners' action repeat."""
    return make_policy(spec, team, task.config, task.action_repeat)


def policy_label(spec: Any) -> str:
    """A short name for tables: the spec itself, or the model's run folder and file."""
    if isinstance(spec, (str, Path)) and is_model_path(spec):
        path = Path(spec)
        return f"{path.parent.name}/{path.stem}" if path.parent.name else path.stem
    return str(spec) if isinstance(spec, (str, Path)) else repr(spec)


__all__ = ["INTRUDER_POLICIES", "is_model_path", "load_model", "make_policy", "model_algorithm",
           "parse_spec", "policy_label", "scripted_policies", "task_policy"]
