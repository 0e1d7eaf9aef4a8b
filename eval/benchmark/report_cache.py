"""The report's evaluations, resumable: finished ones cached by key in ``cache.json``
(:class:`Cache`), and :class:`Evaluator`, which plays a policy through it on the report's episode
budget."""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import Task
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import is_model_path
from mozzie_eval.common.io import read_json_cache, write_text_atomic


class Cache:
    """Finished evaluations by key, persisted atomically after each one (resumable reports)."""

    def __init__(self, path: Path):
        self.path = path
        self.entries: dict[str, Any] = read_json_cache(path)
        self.computed = self.reused = 0

    def get_or_run(self, key: str, compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        """The cached result of ``key``, else ``compute()`` stored under it."""
        if key in self.entries:
            self.reused += 1
        else:
            self.computed += 1
            self.entries[key] = json.loads(json.dumps(compute(), default=_jsonable))
            # Plain json keeps NaN (a mean over no episodes) as NaN, so a cached result reads
            # back exactly as computed.
            write_text_atomic(self.path, json.dumps(self.entries))
        return self.entries[key]


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def _fingerprint(spec: Any) -> str:
    """A spec's identity for the cache: the file's SHA-256 for a model, else the spec."""
    if isinstance(spec, (str, Path)) and is_model_path(spec) and Path(spec).is_file():
        stat = Path(spec).stat()
        return _file_digest(str(Path(spec).resolve()), stat.st_mtime_ns, stat.st_size)
    return str(spec)


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    """SHA-256 prefix of a file, hashed once per (path, mtime, size): sweeps ask repeatedly."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


class Evaluator:
    """:func:`mozzie_eval.benchmark.evaluate.evaluate` through the cache, with the report's episode
    budget."""

    def __init__(self, cache: Cache, quick: bool, episodes: int | None, workers: int):
        self.cache, self.quick, self.episodes, self.workers = cache, quick, episodes, workers

    def episodes_for(self, task: Task) -> int:
        """The protocol's episodes (quick ones with --quick), capped by --episodes."""
        n = task.quick_episodes if self.quick else task.episodes
        return min(n, self.episodes) if self.episodes else n

    def __call__(self, task: Task, spec: Any, team: str, opponent: Any = None,
                 label: str | None = None) -> dict[str, Any]:
        episodes = self.episodes_for(task)
        key = json.dumps([task.id, team, _fingerprint(spec), _fingerprint(opponent), episodes,
                          task.seed, _config_key(task)])
        result = self.cache.get_or_run(key, lambda: evaluate(
            task, spec, team=team, opponent=opponent, episodes=episodes,
            workers=self.workers))
        return {**result, "policy": label or result["policy"]}


#: Configuration fields that change who is paid but no metric: left out of the key, so that
#: the cached results stay valid for every value (and from before the field existed).
METRIC_NEUTRAL_FIELDS = ("intruder_credit",)


def _config_key(task: Task) -> str:
    """A short hash of the task's configuration (sweeps evaluate tasks at other Γ, K_r)."""
    config = {key: value for key, value in task.to_dict()["config"].items()
              if key not in METRIC_NEUTRAL_FIELDS}
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]
