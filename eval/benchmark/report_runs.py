"""The report's trained runs: the models found on disk (:func:`find_runs`) and the commands
that train them again (:func:`reproduce_commands`)."""

from __future__ import annotations

import dataclasses
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mozzie_envs.tasks import TASKS
from mozzie_eval.common.io import read_json


@dataclasses.dataclass(frozen=True)
class Run:
    """A trained model found on disk: its task, team, algorithm, seed and files."""

    task: str
    team: str
    algo: str
    seed: int
    model: Path
    folder: Path
    timesteps: int | None

    @property
    def task_name(self) -> str:
        """The run's task without its version (``guardians-gamma0.9``)."""
        return self.task.rsplit("-v", 1)[0]

    @property
    def stale(self) -> bool:
        """Whether the run was trained on an older version of its task than the suite's."""
        return self.task_name in TASKS and TASKS[self.task_name].id != self.task

    @property
    def label(self) -> str:
        """The policy's name in tables: ``<algo> seed<S> (<run folder>)``, with the task it was
        trained on when that is an older version (the report evaluates it on that version where
        the suite keeps it, :data:`~mozzie_envs.tasks.SUPERSEDED`, else on the current one)."""
        trained = f", trained on {self.task}" if self.stale else ""
        return f"{self.algo.upper()} seed{self.seed} ({self.folder.name}{trained})"

    def evaluations(self) -> list[dict[str, Any]]:
        """The run's learning curve (``evaluations.json``), [] if it has none."""
        from mozzie_train.callbacks import read_evaluations

        return read_evaluations(self.folder, up_to=sys.maxsize)


def find_runs(folders: Sequence[Path]) -> list[Run]:
    """Every ``model.zip`` or ``best_model.zip`` with a ``run.json`` beside it under
    ``folders``, sorted by path, and every ``train.rllib`` run (a ``run.json`` beside a
    ``checkpoint.json``), one per team.

    The model evaluated is the run's ``best_model.zip`` where it has one (the checkpoint with the
    best validation score: model selection on the validation episodes, which the test episodes
    never meet), else its final ``model.zip``; an RLlib run's, its latest checkpoint's actor. A
    published run may keep its best model alone (its final one's validation is in
    ``evaluations.csv``)."""
    runs = []
    for folder in folders:
        for meta in sorted(Path(folder).glob("**/run.json")):
            best = meta.parent / "best_model.zip"
            if not ((meta.parent / "model.zip").is_file() or best.is_file()):
                runs += _rllib_runs(meta)
                continue
            model = best if best.is_file() else meta.parent / "model.zip"
            info = read_json(meta)
            task = info.get("task", {})
            task_id = task.get("id") if isinstance(task, dict) else str(task)
            runs.append(Run(task=str(task_id), team=str(info.get("team")),
                            algo=str(info.get("algo", "?")), seed=int(info.get("seed", 0)),
                            model=model, folder=meta.parent,
                            timesteps=info.get("num_timesteps") or info.get("timesteps")))
    return runs


def _rllib_runs(meta: Path) -> list[Run]:
    """The runs of a ``train.rllib`` run directory, one per learning team (its latest
    checkpoint's actor, which :func:`~mozzie_eval.benchmark.policies.make_policy` loads from the
    folder)."""
    if not (meta.parent / "checkpoint.json").is_file():
        return []
    info = read_json(meta)
    if info.get("library") != "rllib":
        return []
    task = info.get("task", {})
    task_id = task.get("id") if isinstance(task, dict) else str(task)
    return [Run(task=str(task_id), team=str(team), algo=f"rllib-{info.get('algo', 'ppo')}",
                seed=int(info.get("seed", 0)), model=meta.parent, folder=meta.parent,
                timesteps=info.get("env_steps"))
            for team in info.get("teams", [])]


#: The console script that trained a run, by the name of the program in its recorded argv.
TRAINERS = {"sb3.py": "mozzie-train", "mozzie-train": "mozzie-train",
            "game.py": "mozzie-game", "mozzie-game": "mozzie-game",
            "rllib.py": "mozzie-train-rllib", "mozzie-train-rllib": "mozzie-train-rllib"}


def reproduce_command(run: Run) -> str:
    """A shell command that trains ``run`` again.

    A run trained by ``mozzie-train`` or ``mozzie-game`` (however invoked: console script or
    ``python -m``) gets that script with its recorded arguments. A run trained from Python (as the
    quick report's) gets the equivalent ``mozzie-train`` command: its task, algorithm, team, seed
    and budget, and its own ``hyperparams.yml``. A phase of a game trained from Python has none.
    """
    meta = read_json(run.folder / "run.json")
    argv = [str(a) for a in meta.get("argv") or []]
    script = TRAINERS.get(Path(argv[0]).name) if argv else None
    if script is not None:
        return shlex.join([script, *argv[1:]])
    hyperparams = run.folder / "hyperparams.yml"
    if (run.folder.parent / "game.json").is_file() or not hyperparams.is_file():
        return f"# {run.folder}: trained from Python (see its run.json)"
    return shlex.join(["mozzie-train", "--task", run.task, "--algo", run.algo, "--team", run.team,
                       "--seed", str(run.seed), "--timesteps", str(meta["timesteps"]),
                       "--hyperparams", str(hyperparams)])


def reproduce_commands(runs: list[Run], argv: Sequence[str]) -> list[str]:
    """The training command of every run (:func:`reproduce_command`), then this report's."""
    commands = [reproduce_command(run) for run in runs]
    commands.append(shlex.join(["mozzie-report", *argv]))
    return list(dict.fromkeys(commands))  # the phases of one game share its command
