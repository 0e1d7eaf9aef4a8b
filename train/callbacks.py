"""SB3 callbacks of :mod:`mozzie_train.sb3`: validation during training and atomic checkpoints.

Everything here is written atomically (a temporary file in the same folder, then ``os.replace``;
see :mod:`mozzie_eval.common.io`), so an interrupted run never leaves a half-written model,
checkpoint or
learning curve behind.
"""

from __future__ import annotations

import csv
import io
import math
import pickle
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from mozzie_envs.residual import RESIDUAL_ATTRIBUTE
from mozzie_envs.tasks import Task
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import model_policy
from mozzie_eval.common.io import (
    read_json,
    to_jsonable,
    write_json_atomic,
    write_text_atomic,
    write_with_atomic,
)
from mozzie_train.runs import (
    BEST_MODEL_ZIP,
    CHECKPOINT_JSON,
    CHECKPOINT_ZIP,
    EVALUATIONS_CSV,
    EVALUATIONS_JSON,
    REPLAY_BUFFER,
    VECNORMALIZE_PKL,
    now,
)


def save_model_atomic(model: BaseAlgorithm, path: Path) -> Path:
    """``model.save`` to ``path`` atomically (with a residual model's base and scale)."""
    include = [RESIDUAL_ATTRIBUTE] if hasattr(model, RESIDUAL_ATTRIBUTE) else None
    return write_with_atomic(path, lambda file: model.save(file, include=include))


def save_checkpoint(model: BaseAlgorithm, run_dir: Path) -> dict[str, Any]:
    """Write ``checkpoint.zip`` (+ ``replay_buffer.pkl`` for off-policy models, +
    ``vecnormalize.pkl`` with reward normalisation), then ``checkpoint.json``; returns the
    content of the latter.

    The replay buffer goes first and ``checkpoint.json`` last, so that a crash in between
    leaves at worst a buffer newer than the model, never a model without its buffer.
    """
    run_dir = Path(run_dir)
    has_buffer = getattr(model, "replay_buffer", None) is not None
    if has_buffer:
        write_with_atomic(run_dir / REPLAY_BUFFER, model.save_replay_buffer)
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:  # its running return statistics (VecNormalize pickles no env)
        write_with_atomic(run_dir / VECNORMALIZE_PKL, lambda f: pickle.dump(normalizer, f))
    save_model_atomic(model, run_dir / CHECKPOINT_ZIP)
    info = {"num_timesteps": int(model.num_timesteps), "time": now(),
            "replay_buffer": has_buffer}
    write_json_atomic(run_dir / CHECKPOINT_JSON, info)
    return info


class _Periodic(BaseCallback):
    """Calls :meth:`fire` whenever ``num_timesteps`` reaches the next multiple of ``freq``
    (``freq`` 0 or None: never), and at the end of training unless it just fired.

    Multiples are counted from 0, so a resumed run keeps the schedule of the original one.
    ``done_at``: the timesteps at which the last firing happened before this callback (e.g. the
    checkpoint a run resumed from), so that it is not repeated at the end.
    """

    def __init__(self, freq: int | None, done_at: int | None = None):
        super().__init__()
        self.freq = int(freq or 0)
        self.done_at = done_at
        self._next: int | None = None

    def _after(self, timesteps: int) -> int | None:
        return (timesteps // self.freq + 1) * self.freq if self.freq > 0 else None

    def _init_callback(self) -> None:
        self._next = self._after(self.model.num_timesteps)

    def _on_step(self) -> bool:
        if self._next is not None and self.model.num_timesteps >= self._next:
            self._fire()
            self._next = self._after(self.model.num_timesteps)
        return True

    def _on_training_end(self) -> None:
        if self.done_at != self.model.num_timesteps:
            self._fire()

    def _fire(self) -> None:
        self.fire()
        self.done_at = self.model.num_timesteps

    def fire(self) -> None:
        """The periodic action."""
        raise NotImplementedError


class PhaseTimer(BaseCallback):
    """Logs where a run's time goes: ``time/rollout_s`` (collecting rollouts, with any validation
    that fires during one) and ``time/update_s`` (the algorithm's updates between rollouts),
    cumulative seconds since the callback started, at the end of each rollout and of training
    (on-policy algorithms; off-policy ones update inside their rollouts)."""

    def __init__(self):
        super().__init__()
        self.rollout_s = self.update_s = 0.0
        self._mark: float | None = None

    def _on_rollout_start(self) -> None:
        now_s = time.perf_counter()
        if self._mark is not None:  # the time since the last rollout ended went to the update
            self.update_s += now_s - self._mark
        self._mark = now_s

    def _on_rollout_end(self) -> None:
        now_s = time.perf_counter()
        self.rollout_s += now_s - self._mark
        self._mark = now_s
        self._record()

    def _on_training_end(self) -> None:
        if self._mark is not None:  # the last update, after the last rollout
            self.update_s += time.perf_counter() - self._mark
            self._mark = None
        self._record()

    def _record(self) -> None:
        self.logger.record("time/rollout_s", self.rollout_s)
        self.logger.record("time/update_s", self.update_s)

    def _on_step(self) -> bool:
        return True


class CheckpointCallback(_Periodic):
    """Save :func:`save_checkpoint` every ``freq`` timesteps and at the end of training."""

    def __init__(self, run_dir: Path, freq: int | None, done_at: int | None = None):
        super().__init__(freq, done_at)
        self.run_dir = Path(run_dir)

    def fire(self) -> None:
        save_checkpoint(self.model, self.run_dir)


class ValidationCallback(_Periodic):
    """Evaluate the model every ``freq`` timesteps and at the end of training.

    Each evaluation plays ``episodes`` episodes of ``task`` under its protocol with
    :func:`mozzie_eval.benchmark.evaluate.evaluate` (the model as a deterministic
    :class:`~mozzie_envs.sb3.FrozenPolicy`, or on its base if it is a residual,
    ``opponent`` playing the other team of a game), from episode seed ``seed`` on: the caller
    picks validation seeds disjoint from the task's test seeds. It appends a record
    ``{"timesteps", "score", "ci_low", "ci_high", "seconds", "elapsed", <metric>: estimate, …}``
    to :attr:`evaluations` (``seconds``: the evaluation's own time; ``elapsed``: since the
    callback was made), logs ``eval/<metric>`` for every metric, rewrites ``evaluations.json``
    and ``.csv``, and saves ``best_model.zip`` when the side's metric improves (in the metric's
    direction). ``evaluations``: earlier records (a resumed run's), kept and extended.
    """

    def __init__(self, task: Task, team: str, opponent: Any, episodes: int, seed: int,
                 freq: int | None, run_dir: Path, evaluations: list[dict[str, Any]] | None = None):
        earlier = list(evaluations or [])
        super().__init__(freq, earlier[-1]["timesteps"] if earlier else None)
        self.task, self.team, self.opponent = task, team, opponent
        self.side = task.side(team)
        self.episodes, self.seed = int(episodes), int(seed)
        self.run_dir = Path(run_dir)
        self.evaluations = earlier
        self.best: dict[str, Any] | None = None
        for record in earlier:
            if not record.get("base_only") and self._improves(record["score"]):
                self.best = record
        self._start = time.perf_counter()

    def _improves(self, score: float | None) -> bool:
        if score is None or not math.isfinite(score):
            return False
        if self.best is None:
            return True
        best = self.best["score"]
        return score > best if self.side.higher_is_better else score < best

    def fire(self, eligible: bool = True) -> None:
        """Validate now; ``eligible=False`` records the score without making the model the
        best (a residual's timestep 0 is its base alone, not a trained model)."""
        policy = model_policy(self.model, self.team, self.task.config, self.task.action_repeat)
        result = evaluate(self.task, policy, team=self.team, opponent=self.opponent,
                          episodes=self.episodes, seed=self.seed)
        score = result["score"]
        # As in the JSON file, a non-finite value (e.g. T_cap without a capture) is None.
        record = to_jsonable({
            "timesteps": self.model.num_timesteps, "score": score["estimate"],
            "ci_low": score["ci"][0], "ci_high": score["ci"][1], "seconds": result["seconds"],
            "elapsed": time.perf_counter() - self._start,
            **{name: m["estimate"] for name, m in result["metrics"].items()},
            **({} if eligible else {"base_only": True})})
        self.evaluations.append(record)
        for name, metric in result["metrics"].items():
            self.logger.record(f"eval/{name}", float(metric["estimate"]))
        self.logger.record("time/total_timesteps", record["timesteps"], exclude="tensorboard")
        # Dump now (as SB3's EvalCallback does): the final evaluation comes after the
        # algorithm's last dump and would otherwise never reach the logs.
        self.logger.dump(record["timesteps"])
        if eligible and self._improves(record["score"]):
            self.best = record
            save_model_atomic(self.model, self.run_dir / BEST_MODEL_ZIP)
        write_evaluations(self.run_dir, self.summary())

    def summary(self) -> dict[str, Any]:
        """The content of ``evaluations.json``: the protocol, the best record, all records."""
        return {"task": self.task.id, "team": self.team, "metric": self.side.metric,
                "higher_is_better": self.side.higher_is_better, "episodes": self.episodes,
                "seed": self.seed,
                "best": None if self.best is None else {"timesteps": self.best["timesteps"],
                                                        "score": self.best["score"]},
                "evaluations": self.evaluations}


def write_evaluations(run_dir: Path, summary: dict[str, Any]) -> None:
    """Write ``evaluations.json`` (the summary) and ``evaluations.csv`` (one row per record)."""
    run_dir = Path(run_dir)
    write_json_atomic(run_dir / EVALUATIONS_JSON, summary)
    records = summary["evaluations"]
    fields = list(dict.fromkeys(key for record in records for key in record))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fields, restval="", lineterminator="\n")
    writer.writeheader()
    writer.writerows(records)
    write_text_atomic(run_dir / EVALUATIONS_CSV, buffer.getvalue())


def read_evaluations(run_dir: Path, up_to: int) -> list[dict[str, Any]]:
    """The records of ``evaluations.json`` at ``timesteps <= up_to`` ([] without the file).

    A run resumed from a checkpoint at ``up_to`` timesteps drops the evaluations made after that
    checkpoint: the model they evaluated is gone, and the resumed run evaluates again.
    A damaged file, or one of another shape, is a ValueError naming it.
    """
    path = Path(run_dir) / EVALUATIONS_JSON
    if not path.exists():
        return []
    records = read_json(path).get("evaluations", [])
    if not (isinstance(records, list) and all(isinstance(r, dict) and isinstance(
            r.get("timesteps"), int) for r in records)):
        raise ValueError(f"{path}: 'evaluations' must be a list of records with their "
                         "'timesteps'; not a file this program wrote")
    return [record for record in records if record["timesteps"] <= up_to]


__all__ = ["CheckpointCallback", "ValidationCallback", "read_evaluations", "save_checkpoint",
           "save_model_atomic", "write_evaluations"]
