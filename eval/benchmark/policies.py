"""Policies by name: scripted baselines from a spec string, trained SB3 models from a path.

A *spec* is either

- a scripted policy: ``"Name"`` or ``"Name:key=value,key=value"`` (values are Python literals),
  where Name is one of the baselines of the team — pursuer:
  ``mozzie_baselines.pursuit.PURSUIT_LAWS``
  (e.g. ``"Naive:mu_star=0.4"``); guardians: ``mozzie_baselines.guardians.GUARDIAN_POLICIES`` (e.g.
  ``"RandomSwarming:k_r=0.2"``); intruders: :data:`INTRUDER_POLICIES` (``"Straight"``,
  ``"BreakAway"``); or
- a path to a model saved by Stable-Baselines3 (``.zip``; the algorithm is read from the file),
  wrapped as a deterministic :class:`~mozzie_envs.sb3.FrozenPolicy` (a model trained as a
  residual, as the :class:`~mozzie_envs.residual.ResidualPolicy` on the base it names); or
- an RLlib run of ``mozzie_train.rllib``: its run directory (the latest checkpoint), a
  checkpoint directory, or an exported actor ``mozzie_actors/<team>.pt``, played
  deterministically (the Gaussian's mean, clipped into the action space, as SB3 clips) by
  :class:`RLlibActorPolicy` with torch alone: no Ray is needed, and the file is plain tensors
  (``torch.load(weights_only=True)``), so loading it runs no code.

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
    """Whether ``spec`` names a saved model (a ``.zip`` path, an existing file, or an RLlib
    run or checkpoint directory of ``mozzie_train.rllib``)."""
    text = str(spec)
    try:
        return text.endswith(".zip") or Path(text).is_file() or is_rllib_run(text)
    except OSError:  # e.g. a long scripted spec: "File name too long"
        return False


#: Entries every Stable-Baselines3 model zip has: its JSON attributes and the policy weights.
MODEL_ENTRIES = ("data", "policy.pth")


def model_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` entry of a saved SB3 model, after checking the zip holds what SB3
    needs (:data:`MODEL_ENTRIES`); a missing, foreign or damaged file is a ValueError naming
    the file and what is wrong with it."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"policy={str(path)!r}: no such model file")
    try:
        with zipfile.ZipFile(path) as archive:
            missing = [name for name in MODEL_ENTRIES if name not in archive.namelist()]
            if missing:
                raise ValueError(f"policy={str(path)!r} is not a Stable-Baselines3 model zip: "
                                 f"it has no {' and no '.join(missing)} entry")
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError, OSError) as err:
        raise ValueError(f"policy={str(path)!r} is not a Stable-Baselines3 model zip, or is "
                         f"damaged ({type(err).__name__}: {err})") from err
    if not isinstance(data, dict) or not isinstance(data.get("policy_class", {}), dict):
        raise ValueError(f"policy={str(path)!r}: its 'data' entry holds a "
                         f"{type(data).__name__} where SB3 writes an object of the model's "
                         "attributes: not a Stable-Baselines3 model, or damaged")
    return data


def model_algorithm(path: str | Path) -> str:
    """The SB3 algorithm ("ppo", "sac", …) of a saved model, read from its ``data`` entry."""
    data = model_data(path)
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
    except Exception as err:  # a damaged entry: torch and SB3 raise many kinds of errors
        raise ValueError(f"policy={str(path)!r}: cannot load the model: "
                         f"{_damaged_entries(path) or 'SB3 refuses it'} "
                         f"({type(err).__name__}: {_first_line(err)})") from err


def _damaged_entries(path: str | Path) -> str:
    """Which ``.pth`` entries of a model zip torch cannot read (only called after a failed
    load, to name the entry at fault), e.g. ``"its policy.pth is damaged"``; '' if none."""
    import io

    import torch

    bad = []
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            if name.endswith(".pth"):
                try:
                    torch.load(io.BytesIO(archive.read(name)), map_location="cpu",
                               weights_only=True)
                except Exception:  # any failure means torch cannot read the entry
                    bad.append(name)
    return f"its {' and '.join(bad)} {'is' if len(bad) == 1 else 'are'} damaged" if bad else ""


def _first_line(err: BaseException) -> str:
    """The first line of an error's message (torch's run over several lines)."""
    text = str(err).strip()
    return text.splitlines()[0] if text else ""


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
    """``cls(**kwargs)``; an unknown keyword, a value of the wrong type or out of the range the
    baseline's constructor checks (a NaN or infinite gain, a bool for a number) is a
    ValueError naming the spec and the keyword."""
    parameters = inspect.signature(cls).parameters
    if not any(p.kind is p.VAR_KEYWORD for p in parameters.values()):
        unknown = sorted(set(kwargs) - set(parameters))
        if unknown:
            raise ValueError(f"policy {spec!r}: {cls.__name__} takes no keyword {unknown}; its "
                             f"keywords: {sorted(parameters)}")
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as err:  # the constructors check their own gains
        raise ValueError(f"policy {spec!r}: {err}") from err


def make_policy(spec: Any, team: str, config: Any = None, action_repeat: int = 1) -> Any:
    """The policy of ``spec`` for ``team`` (see the module docstring).

    Pursuit laws get the config's ``command_limit`` so that their normalisation matches the
    environment. A model file's spaces are checked against ``team``'s under ``config`` (when
    given). Models (a path, or an SB3 object with ``predict``) become a
    :class:`~mozzie_envs.sb3.FrozenPolicy` deciding every ``action_repeat`` steps, as they were
    trained. Another object (a policy already) is returned as is.
    """
    if isinstance(spec, (str, Path)) and is_rllib_run(spec):
        return load_rllib_policy(spec, team, config, action_repeat)
    # The SB3 face only for SB3 models: RLlib's environment has no Stable-Baselines3.
    if not isinstance(spec, (str, Path)):
        if callable(getattr(spec, "predict", None)) and not callable(spec):
            return model_policy(spec, team, config, action_repeat)
        return spec
    if is_model_path(spec):
        model = load_model(spec)
        if config is not None:
            check_model_spaces(model, config, team, spec)
        return model_policy(model, team, config, action_repeat)
    name, kwargs = parse_spec(str(spec))
    classes = scripted_policies(team)
    if name not in classes:
        raise ValueError(f"policy {spec!r} for team {team!r} must be a model path or one of "
                         f"{sorted(classes)}")
    if team == "pursuer" and config is not None:
        kwargs.setdefault("command_limit", config.command_limit)
    policy = _make_scripted(classes[name], kwargs, spec)
    if team == "pursuer" and config is not None and callable(getattr(policy, "bind", None)):
        # A model-based pursuer (the Replanner) plans with the environment's own parameters.
        try:
            policy = policy.bind(config) or policy
        except ValueError as err:
            raise ValueError(f"policy {spec!r}: {err}") from err
    return policy


def model_policy(model: Any, team: str, config: Any = None, action_repeat: int = 1) -> Any:
    """An SB3 model as a deterministic batch policy: a :class:`~mozzie_envs.sb3.FrozenPolicy`,
    or, for a model trained as a residual (:mod:`mozzie_envs.residual`), a
    :class:`~mozzie_envs.residual.ResidualPolicy` on the scripted base its file names."""
    from mozzie_envs.residual import ResidualPolicy, residual_settings
    from mozzie_envs.sb3 import FrozenPolicy

    settings = residual_settings(model)
    if settings is None:
        return FrozenPolicy(model, action_repeat=action_repeat)
    base = make_policy(settings["base"], team, config)
    return ResidualPolicy(base, model, settings["scale"], action_repeat)


def task_policy(spec: Any, team: str, task: Any) -> Any:
    """:func:`make_policy` for a task: its configuration and its learners' action repeat."""
    return make_policy(spec, team, task.config, task.action_repeat)


def policy_label(spec: Any) -> str:
    """A short name for tables: the spec itself, or the model's run folder and file."""
    if isinstance(spec, (str, Path)) and is_model_path(spec):
        path = Path(spec)
        return f"{path.parent.name}/{path.stem}" if path.parent.name else path.stem
    return str(spec) if isinstance(spec, (str, Path)) else repr(spec)


# ------------------------------------------------------------------ RLlib exported actors
#: The folder of a ``mozzie_train.rllib`` checkpoint that holds the exported actors, its
#: pointer file in a run directory, and the format tag of an actor file.
RLLIB_ACTORS_DIR = "mozzie_actors"
RLLIB_CHECKPOINT_JSON = "checkpoint.json"
RLLIB_ACTOR_FORMAT = "mozzie-rllib-actor"
#: Activations an exported actor may use, by the name it records.
RLLIB_ACTOR_ACTIVATIONS = ("Tanh", "ReLU", "SiLU", "ELU", "Sigmoid", "GELU")
#: A team's first agent in its PettingZoo face (for the space check).
_TEAM_AGENT = {"guardians": "guardian_0", "intruders": "intruder_0", "pursuer": "pursuer",
               "target": "target", "males": "male_0", "females": "female_0"}


def _rllib_checkpoint_dir(path: Path) -> Path | None:
    """The checkpoint folder of a run directory (its ``checkpoint.json``) or of itself."""
    if (path / RLLIB_ACTORS_DIR).is_dir():
        return path
    pointer = path / RLLIB_CHECKPOINT_JSON
    if pointer.is_file():
        try:
            latest = json.loads(pointer.read_text(encoding="utf-8"))["path"]
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise ValueError(f"policy={str(path)!r}: {pointer.name} is unreadable ({err})") from err
        return path / latest
    return None


def is_rllib_run(spec: Any) -> bool:
    """Whether ``spec`` is an RLlib run directory, checkpoint directory or exported actor."""
    try:
        path = Path(str(spec))
        if path.suffix == ".pt":
            return path.is_file()
        return path.is_dir() and ((path / RLLIB_ACTORS_DIR).is_dir()
                                  or (path / RLLIB_CHECKPOINT_JSON).is_file())
    except OSError:
        return False


def rllib_actor_path(spec: str | Path, team: str) -> Path:
    """The exported actor file of ``team`` for an RLlib run/checkpoint directory or file."""
    path = Path(spec)
    if path.suffix == ".pt" and path.is_file():
        return path
    checkpoint = _rllib_checkpoint_dir(path) if path.is_dir() else None
    if checkpoint is None:
        raise ValueError(f"policy={str(spec)!r} is not an RLlib run, checkpoint or actor file")
    actor = checkpoint / RLLIB_ACTORS_DIR / f"{team}.pt"
    if not actor.is_file():
        have = sorted(p.stem for p in (checkpoint / RLLIB_ACTORS_DIR).glob("*.pt"))
        raise ValueError(f"policy={str(spec)!r} has no actor for team {team!r} (it has {have})")
    return actor


def actor_network(state: dict[str, Any]) -> Any:
    """The torch ``Sequential`` of an exported actor's ``layers`` (Linear + activations)."""
    import torch

    modules = []
    for layer in state["layers"]:
        kind = layer["kind"]
        if kind == "linear":
            weight, bias = layer["weight"], layer["bias"]
            linear = torch.nn.Linear(weight.shape[1], weight.shape[0])
            with torch.no_grad():
                linear.weight.copy_(weight)
                linear.bias.copy_(bias)
            modules.append(linear)
        elif kind == "LeakyReLU":
            modules.append(torch.nn.LeakyReLU(float(layer["slope"])))
        elif kind in RLLIB_ACTOR_ACTIVATIONS:
            modules.append(getattr(torch.nn, kind)())
        else:
            raise ValueError(f"actor layer kind {kind!r} is not one of linear, LeakyReLU, "
                             f"{RLLIB_ACTOR_ACTIVATIONS}")
    return torch.nn.Sequential(*modules).eval()


def load_rllib_actor(path: str | Path) -> dict[str, Any]:
    """An exported actor file (plain tensors: ``torch.load(weights_only=True)`` runs no code)."""
    import torch

    try:
        state = torch.load(str(path), map_location="cpu", weights_only=True)
    except Exception as err:  # a damaged or foreign file: torch raises many kinds of errors
        raise ValueError(f"policy={str(path)!r}: cannot load the RLlib actor "
                         f"({type(err).__name__}: {err})") from err
    if not isinstance(state, dict) or state.get("format") != RLLIB_ACTOR_FORMAT:
        raise ValueError(f"policy={str(path)!r} is not an actor exported by mozzie_train.rllib")
    return state


class RLlibActorPolicy:
    """An RLlib team policy exported by ``mozzie_train.rllib``, as a deterministic batch
    policy: obs (..., D) -> actions (..., A), the Gaussian's mean clipped into the action space.

    With ``action_repeat=k`` it decides every k-th call and holds its action in between, as
    :class:`~mozzie_envs.sb3.FrozenPolicy` does; ``reset()`` makes the next call a decision.
    ``observation_space``/``action_space`` are the spaces it was trained on.
    """

    def __init__(self, state: dict[str, Any], action_repeat: int = 1, name: Any = None):
        import gymnasium
        import numpy as np

        if not isinstance(action_repeat, int) or isinstance(action_repeat, bool) \
                or action_repeat < 1:
            raise ValueError(f"action_repeat={action_repeat!r} must be an integer >= 1")
        self.state, self.action_repeat, self.name = state, action_repeat, name
        self.team = state["team"]
        self.net = actor_network(state)
        self._act = int(state["act_size"])
        self._low = np.asarray(state["low"], np.float64)
        self._high = np.asarray(state["high"], np.float64)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (int(state["obs_size"]),),
                                                      np.float32)
        self.action_space = gymnasium.spaces.Box(self._low.astype(np.float32),
                                                 self._high.astype(np.float32),
                                                 dtype=np.float32)
        self._held: Any = None
        self._calls = 0

    def reset(self, seed: int | None = None) -> RLlibActorPolicy:
        """Start new episodes: the next call decides afresh."""
        self._held, self._calls = None, 0
        return self

    def actions(self, obs: Any) -> Any:
        """The deterministic actions of ``obs`` (..., D), float64, with no hold."""
        import numpy as np
        import torch

        obs = np.asarray(obs, dtype=np.float32)
        with torch.no_grad():
            out = self.net(torch.from_numpy(obs.reshape(-1, obs.shape[-1]))).numpy()
        mean = out[:, :self._act].astype(np.float64)
        return np.clip(mean, self._low, self._high).reshape(obs.shape[:-1] + (self._act,))

    def __call__(self, obs: Any) -> Any:
        shape = tuple(getattr(obs, "shape", ()))[:-1]
        decide = (self._calls % self.action_repeat == 0 or self._held is None
                  or self._held.shape[:-1] != shape)
        self._calls += 1
        if not decide:
            return self._held
        actions = self.actions(obs)
        if self.action_repeat > 1:
            self._held = actions
        return actions

    def __deepcopy__(self, memo: dict) -> RLlibActorPolicy:
        # Evaluation copies its policies per chunk: the copies share the (read-only) network.
        copy = RLlibActorPolicy.__new__(RLlibActorPolicy)
        copy.__dict__.update(self.__dict__)
        copy._held, copy._calls = None, 0
        return copy

    def __repr__(self) -> str:
        return f"RLlibActorPolicy({self.team!r}, {self.name!s})"


def _face_spaces(config: Any, team: str) -> tuple[Any, Any]:
    """``team``'s spaces in the PettingZoo face of ``config`` (what RLlib trains on)."""
    from mozzie_envs.guardians.config import GuardiansConfig
    from mozzie_envs.mosquito.mating import MatingModelConfig
    from mozzie_envs.pursuit.config import PursuitConfig

    if isinstance(config, GuardiansConfig):
        from mozzie_envs.guardians.parallel import GuardiansParallelEnv as face
    elif isinstance(config, PursuitConfig):
        from mozzie_envs.pursuit.parallel import PursuitParallelEnv as face
    elif isinstance(config, MatingModelConfig):
        from mozzie_envs.mating_swarm_v0 import MatingSwarmParallelEnv as face
    else:
        raise ValueError(f"config={config!r} is not an environment configuration")
    env = face(config)
    agent = _TEAM_AGENT.get(team)
    if agent not in env.possible_agents:
        raise ValueError(f"team={team!r} has no agents in this configuration (agents: "
                         f"{env.possible_agents[:3]}…)")
    return env.observation_space(agent), env.action_space(agent)


def load_rllib_policy(spec: str | Path, team: str, config: Any = None,
                      action_repeat: int = 1) -> RLlibActorPolicy:
    """:class:`RLlibActorPolicy` of ``team`` from an RLlib run/checkpoint directory or actor
    file; its spaces are checked against ``team``'s under ``config`` (when given)."""
    path = rllib_actor_path(spec, team)
    state = load_rllib_actor(path)
    if state.get("team") != team:
        raise ValueError(f"policy={str(spec)!r}: {path.name} is team {state.get('team')!r}'s "
                         f"actor, not {team!r}'s")
    policy = RLlibActorPolicy(state, action_repeat=action_repeat, name=spec)
    if config is not None:
        obs_space, act_space = _face_spaces(config, team)
        got = (policy.observation_space.shape, policy.action_space.shape)
        want = (obs_space.shape, act_space.shape)
        if got != want:
            raise ValueError(f"policy={str(spec)!r} observes {got[0]} and acts {got[1]}, but "
                             f"team {team!r} here observes {want[0]} and acts {want[1]}: the "
                             "actor was trained for another task or team")
    return policy


__all__ = ["INTRUDER_POLICIES", "RLlibActorPolicy", "UntrustedModelWarning", "actor_network",
           "check_model_spaces", "is_model_path", "is_rllib_run", "load_model",
           "load_rllib_actor", "load_rllib_policy", "make_policy", "model_algorithm",
           "parse_spec", "policy_label", "rllib_actor_path", "scripted_policies", "task_policy",
           "team_spaces", "warn_untrusted"]
