"""Tune a task's scripted baselines on its validation episodes (``mozzie-tune``).

Usage::

    mozzie-tune --task guardians-gamma0.9 [--strategy RandomSwarming --strategy Orbiting ...]
        [--episodes 200] [--generations 10] [--popsize 8] [--seed 0] [--no-grid]
        [--workers N | --ray ADDRESS] [--out results]
    mozzie-tune --task pursuit-tracking [--strategy BioInspired ...] [...]
    mozzie-tune --write-task-baselines [--out results] [--baselines-file FILE] [--no-merge]
    MOZZIE_TUNED_BASELINES=results/tuned_baselines.json mozzie-report ...   # use them

The tunable strategies are the guardian strategies (Static, RandomSwarming, VelocityAlignment,
Orbiting, Circling; Chapter 5) and the pursuit laws of ``mozzie_baselines.pursuit``
(BioInspired u_A, PartialStability u_B, SlidingMode u_C, Naive u_D, PurePursuit,
ProportionalNavigation; Chapter 4). Each is tuned for its own team's side of a task, against
that side's metric in its direction (``Side.higher_is_better``): P_cap or J_G up for the
guardians, the return up on pursuit-intercept and pursuit-noisy, J = ∫r²dt *down* on
pursuit-tracking. One code path serves both: a strategy is its search space.

For each strategy (default: every tunable strategy among the side's baselines) the search is

1. the default: the strategy with its current default gains (the reference score);
2. Fig. 5.9's grid over K_r (:data:`K_R_GRID`, other gains at their defaults), for the
   strategies that have a random force (RandomSwarming, VelocityAlignment); ``--no-grid`` skips it;
3. ``--initial-samples`` points drawn uniformly in the strategy's box (the [0, 1]-rescaled
   search space, from a NumPy generator seeded with ``--seed``): a space-filling start, so that
   the search leaves a plateau where the default scores 0 (e.g. Orbiting at Γ = 0.5);
4. CMA-ES (the ``cma`` library) over the strategy's free gains (:func:`search_space`), in the
   box of its bounds rescaled to [0, 1]^d (CMA's own bound handling; the gains of
   :data:`LOG_SCALE`, κ and N'_θ, spread geometrically over theirs), started at the best point
   so far with step σ0 = :data:`SIGMA0`, for ``generations`` × ``popsize`` candidates. Its
   random stream is seeded with ``--seed`` (+ 1: ``cma`` reads a seed of 0 as "from the
   clock"), so the same command gives the same search. A candidate is first moved onto the
   strategy's admissible set (:func:`feasible`: an orbit's R_min ≤ v_max²/ū_P, a circle's
   speed ≤ √(ū_P R), the sliding-mode ε ≤ |v_cl| of Remark 4.4).

The bounds follow the dissertation where it states conditions (see :func:`search_space` and
:func:`_pursuit_space` of :mod:`mozzie_eval.benchmark.tune_space`, which cite them): (5.3) for
the guardians' c; for the pursuit laws v_cl < 0 (4.3), κ > 0 (4.5), N'_r, N'_θ ≥ ū_T (4.17)
through (4.24), η1, η2 ≥ ū_T and ν, N, ε > 0 under (4.26), ū_T being the task's target bound.
Gains that fix a law's structure rather than its tuning stay fixed (BioInspired's saturated form
(4.24), Naive's v_cl, the range floor and command limit).

Every candidate is scored with :func:`mozzie_eval.benchmark.evaluate.evaluate` on the same
``episodes``
validation episodes, seeded ``task.seed + VALIDATION_OFFSET + t`` (the training code's
convention; the test episodes ``task.seed + t`` are never seen), with the same policy seed:
common random numbers, so two candidates differ only by their gains, and one candidate always
gets the same score. Parameters are rounded to 4 significant digits before they are scored, so
the spec string written is exactly the policy that was scored. The budget is
``1 + len(grid) + initial_samples + generations × popsize`` evaluations of ``episodes``
episodes each (fewer when a candidate repeats: repeats are looked up, not replayed).
``--workers`` spreads the guardian episodes over processes; pursuit episodes run as one
vectorised batch in this process.

Outputs under ``<out>/tune/<task id>/``, written atomically:

- ``<strategy>.json``: the best spec string (usable wherever a baseline spec is, e.g.
  ``"RandomSwarming:k_r=0.31,w=1.2"``), its parameters and validation score with its 95 %
  interval, the default's, the search space, the budget and the whole search history;
- ``<strategy>.state.json``: the search state, rewritten after every evaluation: the settings,
  the history of scored candidates and, for every finished CMA-ES generation, the candidates it
  asked and the losses it was told. It is plain JSON, never code: no CMA-ES object is stored.
  A run killed at any point resumes from it when started again with the same arguments: the
  strategy is rebuilt from its seed and options and replayed generation by generation (every
  candidate it asks again is looked up in the history, not replayed), which reproduces its
  state exactly (the stored candidates check that it does), so the run loses at most the
  evaluation in progress and ends with the same result as an uninterrupted run. Other
  arguments are refused (use another ``--out`` or delete the file). A ``<strategy>.state.pkl``
  of an older version (a pickle, which could run code when loaded) is never loaded: it is
  ignored with a one-line warning (delete it to silence the warning).

``--write-task-baselines`` collects every ``<out>/tune/<task id>/<strategy>.json`` into
``<out>/tuned_baselines.json`` (or ``--baselines-file``), never into the package: the shipped
``mozzie_envs/tuned_baselines.json`` is read-only (naming it is refused). Each task's tuned
specs join the baselines of the side they were tuned for (those ``mozzie-report`` and
``mozzie-game`` play, and ``mozzie-report``'s learning curves draw) once the tasks read that
file: set the environment variable ``MOZZIE_TUNED_BASELINES`` to it (see
:mod:`mozzie_envs.tasks`); a spec itself is a ``mozzie-evaluate --policy``::

    mozzie-tune --write-task-baselines --out results
    MOZZIE_TUNED_BASELINES=results/tuned_baselines.json mozzie-report --tasks guardians-gamma0.9

It merges: the entries for tasks and strategies that ``<out>`` does not hold are kept as they
are, taken from the file itself when it exists and else from the shipped file (so the override
holds every task's tuned baselines, and the pursuit laws can be tuned into a fresh ``--out``
without dropping the guardians' entries); ``--no-merge`` writes ``<out>``'s results alone. The
tuned baselines shipped with the package are changed only in a source checkout, by copying the
written file over ``mozzie_envs/tuned_baselines.json`` and committing it.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.tasks import (
    TUNED_BASELINES_ENV,
    TUNED_BASELINES_FILE,
    VALIDATION_OFFSET,
    Side,
    Task,
    get_task,
    same_dynamics,
)
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import parse_spec
from mozzie_eval.benchmark.tune_space import (
    LOG_SCALE,
    TUNABLE,
    decode,
    defaults,
    encode,
    search_space,
    spec_string,
    strategy_team,
)
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import read_json, remove_stale_temps, to_jsonable, write_json_atomic
from mozzie_eval.common.ray_backend import add_ray_argument, open_executor

#: Fig. 5.9's abscissa: K_r from 0 (crystallised) to 1 in steps of 0.1.
K_R_GRID = tuple(round(0.1 * i, 1) for i in range(11))
#: Uniform random points scored before CMA-ES (a space-filling start; ``--initial-samples``).
INITIAL_SAMPLES = 8
#: CMA-ES initial step in the [0, 1]-rescaled box.
SIGMA0 = 0.2
#: Strategies with a random force K_r, which get Fig. 5.9's grid first.
GRID_STRATEGIES = ("RandomSwarming", "VelocityAlignment")
#: Budget of a run without flags.
DEFAULT_EPISODES, DEFAULT_GENERATIONS, DEFAULT_POPSIZE = 200, 10, 8
#: Version of the ``<strategy>.state.json`` layout; a state of another layout is refused.
STATE_FORMAT = 1
#: Suffix of a search state beside its result ``<strategy>.json``.
STATE_SUFFIX = ".state.json"
#: Name of the file ``--write-task-baselines`` writes under ``--out`` by default.
TASK_BASELINES_NAME = "tuned_baselines.json"


# ------------------------------------------------------------------------------ the search
def validation_seed(task: Task) -> int:
    """Seed of validation episode 0 (the training code's convention; disjoint from the tests)."""
    return task.seed + VALIDATION_OFFSET


def score_candidate(task: Task, spec: str, team: str, episodes: int, workers: int,
                    executor: Executor | None = None) -> dict[str, Any]:
    """The side's metric of ``spec`` on the validation episodes (common random numbers)."""
    result = evaluate(task, spec, team=team, episodes=episodes, seed=validation_seed(task),
                      workers=workers, executor=executor)
    return {"estimate": float(result["score"]["estimate"]),
            "ci": [float(c) for c in result["score"]["ci"]]}


def _cma_version() -> str | None:
    try:
        import cma
    except ImportError:
        return None
    return str(getattr(cma, "__version__", "unknown"))


def load_state(path: Path, settings: dict[str, Any]) -> dict[str, Any]:
    """The search state in the JSON file ``path``, checked against ``settings``.

    JSON only: reading it runs no code whatever the file holds. A file of another layout, of
    another search (other settings) or of the wrong shape raises ``ValueError`` naming it.
    """
    state = read_json(path)
    if state.get("format") != STATE_FORMAT:
        raise ValueError(f"{path} is not a mozzie-tune search state of format {STATE_FORMAT} "
                         f"(format {state.get('format')!r}); delete it or use another --out")
    if state.get("settings") != to_jsonable(settings):
        raise ValueError(f"{path} holds a search with other settings "
                         f"({state.get('settings')}); delete it or use another --out")
    history, generations = state.get("history"), state.get("generations")
    if (not isinstance(history, list) or not isinstance(generations, list)
            or not all(isinstance(r, dict) and isinstance(r.get("spec"), str)
                       and isinstance(r.get("phase"), str)
                       and isinstance(r.get("estimate"), (int, float)) for r in history)
            or not all(isinstance(g, dict) and isinstance(g.get("asked"), list)
                       for g in generations)):
        raise ValueError(f"{path} is damaged: its history or generations are not those "
                         "mozzie-tune writes; delete it or use another --out")
    return state


class Search:
    """One strategy's search on one task, checkpointed to ``state_path`` (JSON) after every
    evaluation.

    The state (:func:`load_state`) holds the settings (task, strategy, budget, seed), the
    history of scored candidates and, per finished CMA-ES generation, the candidates asked and
    the losses told; resuming with other settings raises ``ValueError``. It holds no CMA-ES
    object: a resumed search rebuilds the strategy from its seed and options and replays it
    (see the module docstring). A pickled state of an older version beside it
    (``<strategy>.state.pkl``) is ignored with a warning, never loaded.
    """

    def __init__(self, task: Task, strategy: str, team: str, settings: dict[str, Any],
                 state_path: Path, workers: int = 1, executor: Executor | None = None):
        self.task, self.strategy, self.team = task, strategy, team
        self.settings, self.state_path, self.workers = settings, Path(state_path), workers
        self.executor = executor
        self.sign = 1.0 if task.side(team).higher_is_better else -1.0
        self.state: dict[str, Any] = {"format": STATE_FORMAT, "settings": to_jsonable(settings),
                                      "cma": _cma_version(), "history": [], "generations": []}
        legacy = self.state_path.with_name(f"{strategy}.state.pkl")
        if legacy.exists():
            # Unpickling a file runs whatever code it names: a planted file must stay inert.
            warnings.warn(f"ignoring {legacy}: an older mozzie-tune's pickled search state, "
                          f"never loaded (unpickling can run code); the search state is now "
                          f"{self.state_path.name}", stacklevel=2)
        if self.state_path.exists():
            self.state = load_state(self.state_path, settings)
        self.cache = {rec["spec"]: rec for rec in self.state["history"]}
        self.evaluated = 0  # evaluations played by this process (not looked up)
        self._stream: Any = None  # NumPy's global random state as CMA-ES last left it

    @property
    def history(self) -> list[dict[str, Any]]:
        """Every scored candidate, in the order scored."""
        return self.state["history"]

    def _save(self) -> None:
        write_json_atomic(self.state_path, self.state)

    def score(self, phase: str, params: dict[str, float]) -> dict[str, Any]:
        """Score ``params`` (looked up when already scored); appended to the history."""
        spec = spec_string(self.strategy, params)
        if spec not in self.cache:
            score = score_candidate(self.task, spec, self.team, self.settings["episodes"],
                                    self.workers, self.executor)
            self.evaluated += 1
            record = {"phase": phase, "spec": spec, "params": params, **score}
            self.history.append(record)
            self.cache[spec] = record
            self._save()
        return self.cache[spec]

    def best(self, records: list[dict[str, Any]] | None = None) -> dict[str, Any]:
        """The best of ``records`` (default: the history so far; the earliest among equals)."""
        records = self.history if records is None else records
        return max(records, key=lambda r: (self.sign * r["estimate"], -records.index(r)))

    def run(self) -> dict[str, Any]:
        config = self.task.config
        self.score("default", {})
        if self.settings["grid"]:
            for k_r in self.settings["grid"]:
                self.score("grid", {"k_r": float(k_r)})
        # Drawn whole from a generator of their own: the same points on every run or resume.
        dimension = len(search_space(self.strategy, config))
        points = np.random.default_rng(self.settings["seed"]).random(
            (self.settings.get("initial_samples", 0), dimension))
        for x in points:
            self.score("random", decode(self.strategy, x, config))
        generations = self.settings["generations"]
        if generations:
            es = self._strategy(config)
            for generation in range(generations):
                self._generation(es, generation, config)
        return self.best()

    def _start_point(self, config: Any) -> np.ndarray:
        # The best point before CMA-ES (a resumed history holds CMA-ES records too).
        before = [r for r in self.history if not r["phase"].startswith("cma")]
        params = {**defaults(self.strategy, config), **self.best(before)["params"]}
        return encode(self.strategy, params, config)

    def _strategy(self, config: Any) -> Any:
        """A fresh CMA-ES strategy from the search's start point, seed and options."""
        import cma

        # cma samples from NumPy's global stream, which its "seed" option seeds; it reads 0
        # (and None) as "seed from the clock", hence the + 1.
        es = cma.CMAEvolutionStrategy(
            self._start_point(config), SIGMA0,
            {"bounds": [0.0, 1.0], "popsize": self.settings["popsize"],
             "seed": cma_seed(self.settings["seed"]), "verbose": -9})
        self._stream = np.random.get_state()  # noqa: NPY002
        return es

    def _generation(self, es: Any, generation: int, config: Any) -> None:
        """Ask, score (look up what is scored already) and tell one generation; a generation
        finished before a resume is replayed, and must ask the candidates it asked then."""
        # Between its own calls CMA-ES gets back the global stream as it left it, so whatever
        # the evaluations draw from it, a replayed search draws the same candidates.
        np.random.set_state(self._stream)  # noqa: NPY002
        asked = [np.asarray(x, float) for x in es.ask()]
        self._stream = np.random.get_state()  # noqa: NPY002
        done = self.state["generations"]
        if generation < len(done) and not np.array_equal(np.asarray(done[generation]["asked"]),
                                                         np.asarray(asked)):
            raise ValueError(
                f"{self.state_path}: replaying CMA-ES generation {generation} asks other "
                f"candidates than the run that wrote it (cma {_cma_version()} here, "
                f"{self.state.get('cma')} there); delete it or use another --out")
        phase = f"cma{generation}"
        losses = [-self.sign * self.score(phase, decode(self.strategy, x, config))["estimate"]
                  for x in asked]
        np.random.set_state(self._stream)  # noqa: NPY002
        es.tell(asked, losses)
        self._stream = np.random.get_state()  # noqa: NPY002
        if generation == len(done):
            done.append({"asked": [x.tolist() for x in asked], "losses": losses})
            self._save()


def cma_seed(seed: int) -> int:
    """The ``cma`` seed of the user's ``seed`` >= 0: seed + 1, since ``cma`` seeds a 0 from the
    clock (the tuner's default ``--seed 0`` was not reproducible before this)."""
    if not 0 <= seed < 2**32 - 1:
        raise ValueError(f"seed={seed!r} must be in [0, 2**32 - 2]")
    return int(seed) + 1


def tune(task: Task | str, strategy: str, out: str | Path, *, team: str | None = None,
         episodes: int = DEFAULT_EPISODES, generations: int = DEFAULT_GENERATIONS,
         popsize: int = DEFAULT_POPSIZE, grid: bool = True, seed: int = 0,
         workers: int = 1, initial_samples: int = INITIAL_SAMPLES,
         executor: Executor | None = None) -> dict[str, Any]:
    """Tune ``strategy`` on ``task`` (see the module docstring); writes and returns the result.

    ``executor`` (e.g. a :class:`~mozzie_eval.common.ray_backend.RayExecutor`) runs each
    evaluation's
    episode chunks instead of ``workers`` processes; the search is the same either way."""
    task = get_task(task) if isinstance(task, str) else task
    own = strategy_team(strategy)  # validates the name
    side = task.side(own if team is None and own in task.teams else team)
    if side.team != own:
        raise ValueError(f"task {task.id}, team {side.team!r}: {strategy} is a strategy of team "
                         f"{own!r}; this side's tunable strategies: {tunable_strategies(side)}")
    for name, value, least in (("episodes", episodes, 1), ("generations", generations, 0),
                               ("popsize", popsize, 2), ("seed", seed, 0),
                               ("initial_samples", initial_samples, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ValueError(f"{name}={value!r} must be an integer >= {least}")
    cma_seed(seed)  # in NumPy's range
    folder = Path(out) / "tune" / task.id
    folder.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(folder)
    settings = {"task": task.id, "team": side.team, "strategy": strategy, "episodes": episodes,
                "generations": generations, "popsize": popsize, "seed": int(seed),
                "grid": list(K_R_GRID) if grid and strategy in GRID_STRATEGIES else [],
                "initial_samples": initial_samples,
                "validation_seed": validation_seed(task)}
    start = time.perf_counter()
    search = Search(task, strategy, side.team, settings, folder / f"{strategy}{STATE_SUFFIX}",
                    workers, executor)
    best = search.run()
    history = search.history
    result = {
        "task": task.id, "team": side.team, "strategy": strategy, "metric": side.metric,
        "spec": best["spec"], "params": best["params"],
        "score": {"estimate": best["estimate"], "ci": best["ci"]},
        "default": {k: v for k, v in history[0].items() if k != "phase"},
        "default_params": defaults(strategy, task.config),
        "search_space": {k: list(v) for k, v in search_space(strategy, task.config).items()},
        "log_scale": sorted(LOG_SCALE.get(strategy, ())),
        "budget": {"episodes_per_evaluation": episodes, "grid_points": len(settings["grid"]),
                   "initial_samples": initial_samples,
                   "generations": generations, "popsize": popsize,
                   "evaluations_planned": 1 + len(settings["grid"]) + initial_samples
                                          + generations * popsize,
                   "evaluations": len(history), "episodes": len(history) * episodes},
        "seed": int(seed), "validation_seed": settings["validation_seed"],
        "method": "default, " + (f"K_r grid {settings['grid']}, " if settings["grid"] else "")
                  + (f"{initial_samples} uniform random points, " if initial_samples else "")
                  + f"then CMA-ES (cma, σ0 = {SIGMA0} in the [0, 1]-rescaled box); common random "
                  f"numbers on the validation episodes ({side.metric}, "
                  f"{'higher' if side.higher_is_better else 'lower'} is better)",
        "history": history, "seconds": time.perf_counter() - start,
    }
    write_json_atomic(folder / f"{strategy}.json", result)
    return result


# ------------------------------------------------------------------------- task baselines
def collect_tuned(out: str | Path) -> dict[str, Any]:
    """The tuned baselines of every ``<out>/tune/<task id>/<strategy>.json`` (not the search
    states beside them), by task name."""
    tasks: dict[str, Any] = {}
    for path in sorted(Path(out).glob("tune/*/*.json")):
        if path.name.endswith(STATE_SUFFIX):  # a search state, not a result
            continue
        result = read_json(path)
        task = get_task(result["task"])  # a stale version raises here
        parse_spec(result["spec"])
        entry = {"spec": result["spec"], "strategy": result["strategy"], "team": result["team"],
                 "validation": result["score"], "default_validation": {
                     "estimate": result["default"]["estimate"], "ci": result["default"]["ci"]},
                 "budget": result["budget"], "seed": result["seed"]}
        tasks.setdefault(task.name, {"id": task.id, "baselines": []})["baselines"].append(entry)
    if not tasks:
        raise ValueError(f"no tuning results under {Path(out) / 'tune'}; run mozzie-tune first")
    return {"about": _ABOUT, "tasks": tasks}


_ABOUT = ("Tuned scripted baselines, written by mozzie-tune --write-task-baselines from its "
          "validation-episode searches (see mozzie_eval.benchmark.tune).")


def merge_tuned(old: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    """The ``tasks`` of a baselines file ``old`` updated with ``new`` (both by task name).

    A task only in ``old`` keeps its entry untouched; a task of ``new`` replaces the strategies
    it tunes and keeps ``old``'s others when both are for the same task id (version), or for
    versions whose scripted strategies play the same episodes (:func:`same_dynamics`: the entry
    then takes ``new``'s id), and replaces the whole entry otherwise. Baselines are listed by
    strategy, tasks by name.
    """
    merged = dict(old)
    for name, entry in new.items():
        previous = old.get(name)
        if previous is not None and (previous.get("id") == entry["id"]
                                     or same_dynamics(previous.get("id"), entry["id"])):
            by_strategy = {b["strategy"]: b for b in previous["baselines"]}
            by_strategy.update({b["strategy"]: b for b in entry["baselines"]})
            entry = {**previous, "id": entry["id"],
                     "baselines": [by_strategy[k] for k in sorted(by_strategy)]}
        merged[name] = entry
    return {name: merged[name] for name in sorted(merged)}


def _is_shipped(path: Path) -> bool:
    """Whether ``path`` is the package's shipped tuned-baselines file (or a link to it)."""
    try:
        return path.resolve() == TUNED_BASELINES_FILE.resolve()
    except OSError:
        return False


def write_task_baselines(out: str | Path, path: str | Path | None = None,
                         merge: bool = True) -> Path:
    """Write :func:`collect_tuned` to ``path`` (default ``<out>/tuned_baselines.json``), a file
    the tasks read when ``MOZZIE_TUNED_BASELINES`` names it (:mod:`mozzie_envs.tasks`).

    The shipped :data:`~mozzie_envs.tasks.TUNED_BASELINES_FILE` is package data, read-only:
    naming it raises ``ValueError``. With ``merge`` (the default) the entries that ``out`` does
    not tune are kept as they are (:func:`merge_tuned`), from ``path`` when it exists and else
    from the shipped file, so that the file stands in for the shipped one whole and tuning one
    family into a fresh ``out`` does not drop the others; ``merge=False`` writes ``out``'s
    results alone.
    """
    path = Path(out) / TASK_BASELINES_NAME if path is None else Path(path)
    if _is_shipped(path):
        raise ValueError(f"{path} is the package's shipped tuned-baselines file, which is not "
                         "written; write under --out (the default) and point "
                         f"{TUNED_BASELINES_ENV} at that file")
    collected = collect_tuned(out)
    base = path if path.is_file() else TUNED_BASELINES_FILE
    if merge and base.is_file():
        existing = read_json(base)
        collected = {**existing, "about": existing.get("about", _ABOUT),
                     "tasks": merge_tuned(existing.get("tasks", {}), collected["tasks"])}
    return write_json_atomic(path, collected)


# -------------------------------------------------------------------------------------- CLI
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-tune", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", help="task name or id (mozzie_envs.tasks)")
    parser.add_argument("--strategy", action="append", default=None,
                        help=f"one of {list(TUNABLE)}; repeat for several (default: the "
                             "task's tunable baselines)")
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES,
                        help="validation episodes per evaluation")
    parser.add_argument("--generations", type=int, default=DEFAULT_GENERATIONS)
    parser.add_argument("--popsize", type=int, default=DEFAULT_POPSIZE)
    parser.add_argument("--no-grid", action="store_true", help="skip Fig. 5.9's K_r grid")
    parser.add_argument("--initial-samples", type=int, default=INITIAL_SAMPLES,
                        help="uniform random points scored before CMA-ES starts")
    parser.add_argument("--seed", type=int, default=0, help="seed of the CMA-ES stream")
    parser.add_argument("--workers", type=int, default=1)
    add_ray_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--write-task-baselines", action="store_true",
                        help=f"collect <out>/tune/ into <out>/{TASK_BASELINES_NAME} (the "
                             "shipped file is never written); the tasks read it when "
                             f"{TUNED_BASELINES_ENV}=<out>/{TASK_BASELINES_NAME} is set (e.g. "
                             f"{TUNED_BASELINES_ENV}=results/{TASK_BASELINES_NAME} mozzie-report)")
    parser.add_argument("--baselines-file", type=Path, default=None,
                        help="with --write-task-baselines: the file to write instead of "
                             f"<out>/{TASK_BASELINES_NAME}")
    parser.add_argument("--no-merge", action="store_true",
                        help="with --write-task-baselines: replace the file instead of keeping "
                             "its entries for the tasks and strategies not under <out>/tune/")
    args = parser.parse_args(argv)
    if not args.write_task_baselines and args.task is None:
        parser.error("give --task (or --write-task-baselines)")
    return args


def tunable_strategies(side: Side) -> list[str]:
    """The tunable strategies among a side's baselines, in their order."""
    names = [parse_spec(spec)[0] for spec in side.baselines]
    return [name for name in dict.fromkeys(names)
            if name in TUNABLE and strategy_team(name) == side.team]


def task_strategies(task: Task, team: str | None = None) -> list[str]:
    """The tunable strategies among the baselines of the task's side ``team`` (default: its
    first side): the guardian strategies or the pursuit laws."""
    return tunable_strategies(task.side(team))


def main(argv: Sequence[str] | None = None,
         echo: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """CLI entry point: tune each strategy, print best vs default; or write the task file."""
    args = parse_args(argv)
    if args.task is not None:  # the search is CMA-ES; writing the task file needs no cma
        require_extra("cma", "tune", "mozzie-tune")
    results = []
    if args.task is not None:
        task = get_task(args.task)
        with open_executor(args.workers, args.ray) as executor:
            for strategy in args.strategy or task_strategies(task):
                r = tune(task, strategy, args.out, episodes=args.episodes,
                         generations=args.generations, popsize=args.popsize,
                         grid=not args.no_grid, seed=args.seed, workers=args.workers,
                         initial_samples=args.initial_samples, executor=executor)
                results.append(r)
                _report(echo, task, strategy, r, args.episodes)
    if args.write_task_baselines:
        path = write_task_baselines(args.out, args.baselines_file, not args.no_merge)
        echo(f"wrote {path}; the tasks read it with {TUNED_BASELINES_ENV}={path}")
    return results


def _report(echo: Callable[[str], None], task: Task, strategy: str, r: dict[str, Any],
            episodes: int) -> None:
    """One line: the tuned spec and score against the default's."""
    echo(f"{task.id} {strategy}: {r['spec']} {r['metric']} = {_interval(r['score'])} "
         f"(default {_interval(r['default'])}; {r['budget']['evaluations']} evaluations "
         f"× {episodes} validation episodes, {r['seconds']:.0f} s)")


def _interval(score: dict[str, Any]) -> str:
    return f"{score['estimate']:.3f} [{score['ci'][0]:.3f}, {score['ci'][1]:.3f}]"


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
