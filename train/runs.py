"""Run directories: the metadata that makes a training run traceable, and its SB3 logger.

A run directory holds everything one ``mozzie_train.sb3`` run produced (the layout is documented in
:mod:`mozzie_train.sb3`). This module writes and checks ``run.json`` (what was trained, with which
code and software) and builds the logger that writes ``progress.csv`` and ``tb/``.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

from stable_baselines3.common.logger import (
    CSVOutputFormat,
    HumanOutputFormat,
    KVWriter,
    Logger,
    TensorBoardOutputFormat,
)

from mozzie_eval.io import to_jsonable, write_json_atomic

RUN_JSON = "run.json"
HYPERPARAMS_YML = "hyperparams.yml"
PROGRESS_CSV = "progress.csv"
TENSORBOARD_DIR = "tb"
CHECKPOINT_ZIP = "checkpoint.zip"
CHECKPOINT_JSON = "checkpoint.json"
REPLAY_BUFFER = "replay_buffer.pkl"
VECNORMALIZE_PKL = "vecnormalize.pkl"
MODEL_ZIP = "model.zip"
BEST_MODEL_ZIP = "best_model.zip"
EVALUATIONS_JSON = "evaluations.json"
EVALUATIONS_CSV = "evaluations.csv"

#: Distributions whose versions are recorded (a number depends on all of them).
PACKAGES = ("numpy", "torch", "stable_baselines3", "gymnasium", "pettingzoo", "mozzie_envs")
#: The checkout this code lives in (its git revision is recorded, whatever the cwd).
REPO_ROOT = Path(__file__).resolve().parents[1]


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def versions() -> dict[str, str | None]:
    """Python's and :data:`PACKAGES`' versions (None for a package that is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name.replace("_", "-"))
        except importlib.metadata.PackageNotFoundError:
            # A checkout used without installing it still knows its own version.
            module = sys.modules.get(name)
            out[name] = getattr(module, "__version__", None)
    return out


def git_state(root: Path = REPO_ROOT) -> dict[str, Any]:
    """``{"revision": HEAD's sha, "dirty": uncommitted changes?}``; both None outside a checkout.

    ``--no-optional-locks`` keeps ``git status`` from rewriting the index, so that recording a
    run never races with the user's own git commands.
    """
    def git(*args: str) -> str:
        return subprocess.run(["git", "--no-optional-locks", *args], cwd=root, check=True,
                              capture_output=True, text=True, timeout=30).stdout

    try:
        revision = git("rev-parse", "HEAD").strip()
        dirty = bool(git("status", "--porcelain").strip())
    except (OSError, subprocess.SubprocessError):
        return {"revision": None, "dirty": None}
    return {"revision": revision, "dirty": dirty}


def run_metadata(task: Any, algo: str, team: str, seed: int, timesteps: int,
                 hyperparams: dict[str, Any], opponent: str | None,
                 device: str) -> dict[str, Any]:
    """The content of ``run.json`` at the start of a run."""
    import torch

    return {
        "task": task.to_dict(), "algo": algo, "team": team, "seed": int(seed),
        "timesteps": int(timesteps), "hyperparams": to_jsonable(hyperparams),
        "opponent": opponent, "device": device, "torch_threads": torch.get_num_threads(),
        "argv": list(sys.argv), "versions": versions(),
        "platform": {"system": platform.platform(), "machine": platform.machine(),
                     "processor": platform.processor() or None},
        "git": git_state(), "start_time": now(), "resumes": [],
    }


def read_run_json(run_dir: Path) -> dict[str, Any]:
    """``run.json`` of ``run_dir`` (ValueError if it is missing or unreadable)."""
    path = Path(run_dir) / RUN_JSON
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"cannot resume from {run_dir}: {path.name} is missing or unreadable "
                         f"({err})") from err


def write_run_json(run_dir: Path, meta: dict[str, Any]) -> Path:
    """Write ``run.json`` atomically."""
    return write_json_atomic(Path(run_dir) / RUN_JSON, meta)


def check_same_run(meta: dict[str, Any], task: Any, algo: str, team: str, seed: int) -> None:
    """Refuse to resume a run with a different task, configuration, algorithm, team or seed."""
    recorded = {"task": meta.get("task", {}).get("id"), "algo": meta.get("algo"),
                "team": meta.get("team"), "seed": meta.get("seed"),
                "config": meta.get("task", {}).get("config")}
    # A JSON round trip makes the current config comparable with the recorded one.
    config = json.loads(json.dumps(to_jsonable(task.to_dict()["config"])))
    wanted = {"task": task.id, "algo": algo, "team": team, "seed": int(seed), "config": config}
    diff = [f"{key}: run has {recorded[key]!r}, asked for {wanted[key]!r}"
            for key in ("task", "algo", "team", "seed") if recorded[key] != wanted[key]]
    if recorded["config"] != wanted["config"]:
        diff.append("config: the task's configuration differs from the run's")
    if diff:
        raise ValueError("cannot resume: the run directory holds a different run ("
                         + "; ".join(diff) + "); pick another --run-dir")


class _AppendingCSV(CSVOutputFormat):
    """SB3's CSV writer, continuing an existing ``progress.csv`` instead of truncating it.

    SB3 opens the file with "w+", which would erase the history of a resumed run. Here the
    existing header becomes the known keys; SB3's own code still rewrites the file when a new
    key appears, so columns stay aligned.
    """

    def __init__(self, filename: str):
        self.file = open(filename, "r+")  # closed by Logger.close(), as SB3's own
        header = self.file.readline().rstrip("\n")
        self.keys = header.split(",") if header else []
        self.separator, self.quotechar = ",", '"'
        self.file.seek(0, 2)


def make_logger(run_dir: Path, tensorboard: bool, verbose: int, resume: bool = False) -> Logger:
    """The SB3 logger of a run: ``progress.csv`` (continued with ``resume``), ``tb/`` (a
    resumed run adds an event file, which TensorBoard merges by step), stdout if verbose."""
    run_dir = Path(run_dir)
    csv_path = run_dir / PROGRESS_CSV
    formats: list[KVWriter] = [_AppendingCSV(str(csv_path)) if resume and csv_path.exists()
                               else CSVOutputFormat(str(csv_path))]
    if tensorboard:
        formats.append(TensorBoardOutputFormat(str(run_dir / TENSORBOARD_DIR)))
    if verbose:
        formats.append(HumanOutputFormat(sys.stdout))
    return Logger(folder=str(run_dir), output_formats=formats)


__all__ = ["BEST_MODEL_ZIP", "CHECKPOINT_JSON", "CHECKPOINT_ZIP", "EVALUATIONS_CSV",
           "EVALUATIONS_JSON", "HYPERPARAMS_YML", "MODEL_ZIP", "PROGRESS_CSV", "REPLAY_BUFFER",
           "RUN_JSON", "TENSORBOARD_DIR", "check_same_run", "git_state", "make_logger", "now",
           "read_run_json", "run_metadata", "versions", "write_run_json"]
