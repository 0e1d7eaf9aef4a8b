"""Run directories: the metadata that makes a training run traceable, and its SB3 logger.

A run directory holds everything one ``mozzie_train.sb3`` run produced (the layout is documented in
:mod:`mozzie_train.sb3`). This module writes and checks ``run.json`` (what was trained, with which
code and software) and builds the logger that writes ``progress.csv`` and ``tb/``.
"""

from __future__ import annotations

import csv
import json
import platform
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

from mozzie_eval.common.io import read_json, to_jsonable, write_json_atomic, write_text_atomic
from mozzie_train.provenance import git_state, now
from mozzie_train.provenance import versions as _versions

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
#: The column of progress.csv that holds a row's timesteps (the step of its TensorBoard events).
TIMESTEPS_COLUMN = "time/total_timesteps"

#: Distributions whose versions are recorded (a number depends on all of them).
PACKAGES = ("numpy", "torch", "stable_baselines3", "gymnasium", "pettingzoo", "mozzie_envs")


def versions() -> dict[str, str | None]:
    """The versions of :data:`PACKAGES` and Python (:func:`mozzie_train.provenance.versions`)."""
    return _versions(PACKAGES)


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
        return read_json(path)
    except (OSError, ValueError) as err:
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


def truncate_progress(path: Path, up_to: int) -> int:
    """Cut ``progress.csv`` back to the rows logged at ``<= up_to`` timesteps; returns how many
    lines were dropped.

    A process killed after its last checkpoint has logged rows the resumed run will log again
    (from the checkpoint's timesteps on), and may have left a partial last line. Dropped: rows
    past ``up_to``, a last line without its newline and any row whose cell count is not the
    header's. The file is rewritten atomically, keeping the other lines as they were.
    """
    text = Path(path).read_text(encoding="utf-8")
    lines = text.split("\n")
    complete, partial = lines[:-1], lines[-1]  # "" when the file ends with its newline
    if not complete:  # not even a whole header: start the file afresh
        if partial:
            write_text_atomic(path, "")
        return int(bool(partial))
    header = next(csv.reader([complete[0]]))
    column = header.index(TIMESTEPS_COLUMN) if TIMESTEPS_COLUMN in header else None

    def keep(line: str) -> bool:
        cells = next(csv.reader([line]), [])
        if len(cells) != len(header):
            return False
        try:
            return column is None or not cells[column] or float(cells[column]) <= up_to
        except ValueError:
            return False

    kept = [complete[0], *filter(keep, complete[1:])]
    dropped = len(complete) - len(kept) + bool(partial)
    if dropped:
        write_text_atomic(path, "".join(line + "\n" for line in kept))
    return dropped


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


class _PurgingTensorBoard(TensorBoardOutputFormat):
    """SB3's TensorBoard writer, opened with a ``purge_step``: TensorBoard then hides the
    events of earlier files in the folder at steps ``>= purge_step`` (those of a killed process
    after its checkpoint), so the resumed run's events continue one curve."""

    def __init__(self, folder: str, purge_step: int):
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=folder, purge_step=purge_step)
        self._is_closed = False


def make_logger(run_dir: Path, tensorboard: bool, verbose: int,
                resume_from: int | None = None) -> Logger:
    """The SB3 logger of a run: ``progress.csv``, ``tb/`` (TensorBoard), stdout if verbose.

    ``resume_from``: the checkpoint's timesteps of a resumed run. Its logs continue as one
    learning curve: ``progress.csv`` is cut back to the rows at ``<= resume_from`` timesteps
    (:func:`truncate_progress`) and then appended to; ``tb/`` gets a new event file whose
    ``purge_step`` (``resume_from + 1``) makes TensorBoard drop the earlier files' events logged
    after the checkpoint (SB3 logs at step = timesteps).
    """
    run_dir = Path(run_dir)
    csv_path = run_dir / PROGRESS_CSV
    resume = resume_from is not None
    if resume and csv_path.exists():
        truncate_progress(csv_path, resume_from)
    formats: list[KVWriter] = [_AppendingCSV(str(csv_path)) if resume and csv_path.exists()
                               else CSVOutputFormat(str(csv_path))]
    if tensorboard:
        folder = str(run_dir / TENSORBOARD_DIR)
        formats.append(_PurgingTensorBoard(folder, resume_from + 1) if resume
                       else TensorBoardOutputFormat(folder))
    if verbose:
        formats.append(HumanOutputFormat(sys.stdout))
    return Logger(folder=str(run_dir), output_formats=formats)


__all__ = ["BEST_MODEL_ZIP", "CHECKPOINT_JSON", "CHECKPOINT_ZIP", "EVALUATIONS_CSV",
           "EVALUATIONS_JSON", "HYPERPARAMS_YML", "MODEL_ZIP", "PROGRESS_CSV", "REPLAY_BUFFER",
           "RUN_JSON", "TENSORBOARD_DIR", "TIMESTEPS_COLUMN", "check_same_run", "git_state",
           "make_logger", "now", "read_run_json", "run_metadata", "truncate_progress", "versions",
           "write_run_json"]
