"""Alternating best-response training for the guardians-vs-intruders game, then cross-play.

Usage::

    mozzie-game [--task guardians-vs-intruders] [--algo ppo] [--rounds 3]
        [--timesteps N (per phase)] [--seed 0] [--run-dir runs/<task id>/game_<algo>_seed<S>]
        [--resume] [--episodes N (cross-play episodes per cell; default task.quick_episodes)]
        [--set key=value ...] [--no-progress] [--no-tensorboard]

Round r (r = 0 … rounds − 1) has two phases, each one :func:`mozzie_train.sb3.train` run:

a. ``round{r}_guardians``: the guardians learn (seed ``seed + 2r``) against a
   :class:`~mozzie_train.pool.PolicyPool` of the intruders' scripted policies
   (``task.side("guardians").opponents``) and the frozen intruder models of rounds < r;
b. ``round{r}_intruders``: the intruders learn (seed ``seed + 2r + 1``) against the guardians'
   scripted policies (``task.side("intruders").opponents``) and the frozen guardian models of
   rounds ≤ r (so round r's intruders answer round r's guardians).

Each phase writes ``<run dir>/round{r}_<team>/`` (``model.zip``, ``run.json``, …, see
:mod:`mozzie_train.sb3`); its ``model.zip`` is loaded frozen (deterministic actions,
:func:`load_frozen`) for the later pools. In a pool, environment b is played by member
b % M (see :mod:`mozzie_train.pool`), so pick ``n_envs`` (``--set n_envs=…``) a multiple of the pool
sizes for an even mixture. A phase's validation (``mozzie_train.sb3``) plays the same pool,
episode t
(t < 100, one evaluation batch) against member t % M, so the same holds for ``eval_episodes``.

After the last round, :func:`crossplay` plays every guardian policy (the scripted baselines of
``task.side("guardians").baselines`` and each round's model) against every intruder policy
(``task.side("intruders").baselines`` and each round's model) with
:func:`mozzie_eval.benchmark.evaluate.evaluate`, the same episodes (seeds ``task.seed + t``) in
every cell.

Files in the run dir (all written atomically):

- ``game.json``: the progress state (settings, the phases completed with their model paths,
  relative to the run dir), rewritten after each phase. ``--resume`` skips the completed
  phases, resumes an interrupted phase from its ``checkpoint.zip`` (else trains it afresh) and
  takes the settings it is not given (timesteps, hyperparameters, rounds, episodes) from here;
  settings given must match, except ``--rounds`` (more rounds extend the game) and
  ``--episodes`` (cross-play only). Without ``--resume`` an existing ``game.json`` is an error.
- ``game_run.json``: the task (``task.to_dict()``), the arguments of every invocation, library
  versions and the git revision.
- ``crossplay.json`` (per cell: mean J_G with its 95 % interval, P(capture before/after
  intrusion), P(intrusion), …), ``crossplay.csv`` (one row per cell), ``crossplay.md`` (the J_G
  table with each row's intruder best response in bold, the guardians' maximin row) and
  ``crossplay.png`` (heat map), in the style of :mod:`mozzie_eval.figures.payoff_matrix`.

``--hyperparams FILE.yml`` (a flat mapping, as ``mozzie-train``'s; a ``residual.base`` or
``warm_start.teacher`` in it may map each team to its own spec) and then ``--set key=value``
override the hyperparameters of ``train/hyperparams/<algo>.yml`` for every phase, as
``mozzie-train``'s do (``--set``: YAML values; dotted keys reach into mappings:
``policy_kwargs.net_arch=[64,64]``).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mozzie_envs
from mozzie_envs.core.validation import require_int
from mozzie_envs.sb3 import FrozenPolicy
from mozzie_envs.tasks import Task, get_task
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import is_model_path, make_policy, policy_label, task_policy
from mozzie_eval.common.extras import require_extra
from mozzie_eval.common.io import (
    check_output_dir,
    read_json,
    remove_stale_temps,
    to_jsonable,
    write_json_atomic,
    write_text_atomic,
)
from mozzie_eval.figures.payoff_matrix import (
    PROBABILITIES,
    jg_matrix,
    markdown_report,
    plot_heatmap,
    security_strategy,
)
from mozzie_train.pool import PolicyPool
from mozzie_train.runs import CHECKPOINT_ZIP, git_state, now, versions
from mozzie_train.sb3 import ALGORITHMS, effective_hyperparams, load_yaml, set_dotted, train

DEFAULT_TASK = "guardians-vs-intruders"
TEAMS = ("guardians", "intruders")
DEFAULT_ROUNDS = 3
STATE_FILE = "game.json"
RUN_INFO_FILE = "game_run.json"
CROSSPLAY_STEM = "crossplay"
STATE_FORMAT = 1


# ------------------------------------------------------------------------------------ naming
def default_run_dir(task: Task, algo: str, seed: int) -> Path:
    """``runs/<task id>/game_<algo>_seed<seed>``."""
    return Path("runs") / task.id / f"game_{algo}_seed{seed}"


def phase_name(round_index: int, team: str) -> str:
    """The run folder of a phase: ``round{r}_{team}``."""
    return f"round{round_index}_{team}"


def model_label(algo: str, round_index: int) -> str:
    """The label of a round's model in pools and tables (the team is the table's axis)."""
    return f"{algo}_round{round_index}"


def other_team(team: str) -> str:
    """The opponent of ``team`` in the game."""
    return TEAMS[1 - TEAMS.index(team)]


def phase_seed(seed: int, round_index: int, team: str) -> int:
    """``seed + 2r`` for the guardians, ``seed + 2r + 1`` for the intruders."""
    return int(seed) + 2 * round_index + TEAMS.index(team)


def opponent_specs(task: Task, team: str, round_index: int, models: Mapping[str, Path],
                   algo: str) -> dict[str, Any]:
    """Label -> spec of the pool ``team`` trains against in round ``round_index``.

    The other team's scripted policies (``task.side(team).opponents``), then its frozen models:
    rounds < r for the guardians (who move first), rounds ≤ r for the intruders. ``models``
    maps :func:`phase_name` to model paths.
    """
    other = other_team(team)
    last = round_index if team == "guardians" else round_index + 1
    specs: dict[str, Any] = {spec: spec for spec in task.side(team).opponents}
    for r in range(last):
        specs[model_label(algo, r)] = models[phase_name(r, other)]
    return specs


def _check_game_task(task: Task) -> None:
    if task.family != "game" or set(task.teams) != set(TEAMS):
        raise ValueError(f"task {task.id} must be a two-team game with sides {TEAMS} "
                         f"(family={task.family!r}, teams={task.teams})")


# --------------------------------------------------------------------------------- cross-play
def crossplay(task: Task | str, guardians: Mapping[str, Any], intruders: Mapping[str, Any],
              episodes: int, seed: int | None = None, out: Path | None = None
              ) -> dict[str, Any]:
    """J_G of every guardian policy against every intruder policy (labels -> spec or policy).

    Each cell is :func:`mozzie_eval.benchmark.evaluate.evaluate` of the guardian policy with the
    intruder one
    as
    opponent: ``episodes`` episodes seeded ``seed + t`` (default the task's), the same in every
    cell, so cells are paired. Model paths are loaded once (:func:`load_frozen`). Returns a
    report in :mod:`mozzie_eval.figures.payoff_matrix`'s layout (``cells``, ``best_responses``,
    ``security_strategy``, ``matrix``); with ``out``, also writes
    ``crossplay.{json,csv,md,png}`` there (:func:`write_crossplay`).
    """
    task = get_task(task) if isinstance(task, str) else task
    _check_game_task(task)
    if not guardians or not intruders:
        raise ValueError("crossplay needs at least one guardian and one intruder policy")
    seed = task.seed if seed is None else int(seed)
    # Load each model once; scripted specs stay strings (evaluate builds a fresh copy per cell).
    g_pol = {label: _loaded(spec, task, "guardians") for label, spec in guardians.items()}
    i_pol = {label: _loaded(spec, task, "intruders") for label, spec in intruders.items()}
    start = time.perf_counter()
    cells: dict[str, dict[str, Any]] = {}
    for g, g_policy in g_pol.items():
        cells[g] = {}
        for i, i_policy in i_pol.items():
            result = evaluate(task, g_policy, team="guardians", opponent=i_policy,
                              episodes=episodes, seed=seed)
            cells[g][i] = _cell(result)
    seconds = time.perf_counter() - start
    g_labels, i_labels = list(g_pol), list(i_pol)
    summaries = {(g, i): cells[g][i] for g in g_labels for i in i_labels}
    responses = best_responses(summaries, g_labels, i_labels)
    config = task.config
    report = {
        "script": "mozzie_train.game.crossplay",
        "version": mozzie_envs.__version__,
        "task": task.id,
        "game": {"preset": None, "eta": config.eta, "tau": config.payoff_tau,
                 "gamma": config.gamma, "alpha": config.alpha,
                 "n_guardians": config.n_guardians, "n_intruders": config.n_intruders},
        "guardians": g_labels,
        "intruders": i_labels,
        "policies": {"guardians": {k: _describe(v) for k, v in guardians.items()},
                     "intruders": {k: _describe(v) for k, v in intruders.items()}},
        "episodes": int(episodes), "seed": seed, "workers": 1, "seconds": seconds,
        "statistics": {"j_g": "mean ± 1.96·s/√n, normal approximation, sample SD (ddof 1)",
                       "probabilities": "per intruder, n = episodes·N_T, 95 % Wilson interval"},
        "best_responses": responses,
        "security_strategy": security_strategy(responses),
        "intruder_security_strategy": intruder_security_strategy(summaries, g_labels, i_labels),
        "matrix": jg_matrix(summaries, g_labels, i_labels),
        "cells": cells,
    }
    if out is not None:
        report["paths"] = {k: str(v) for k, v in write_crossplay(report, out).items()}
    return report


def load_frozen(path: str | Path, task: Task, team: str) -> FrozenPolicy:
    """A saved model of ``team`` as a deterministic batch policy, deciding at the task's action
    repeat (its spaces checked against the team's)."""
    return task_policy(str(path), team, task)


def _loaded(spec: Any, task: Task, team: str) -> Any:
    if isinstance(spec, (str, Path)) and is_model_path(spec):
        return load_frozen(spec, task, team)
    return spec


def _describe(spec: Any) -> str:
    return str(spec) if isinstance(spec, (str, Path)) else policy_label(spec)


def _cell(result: dict[str, Any]) -> dict[str, Any]:
    """One cell in mozzie_eval.figures.payoff_matrix's layout, from an evaluate() result."""
    metrics = result["metrics"]
    j_g = metrics["J_G"]
    probabilities = {name: {"successes": metrics[name]["successes"], "trials": metrics[name]["n"],
                            "estimate": metrics[name]["estimate"], "ci": metrics[name]["ci"]}
                     for name in PROBABILITIES}
    return {"j_g": {"mean": j_g["estimate"], "ci": list(j_g["ci"]), "sd": j_g["sd"],
                    "n": j_g["n"]},
            "j_i_mean": metrics["J_I"]["estimate"],
            "probabilities": probabilities,
            "env_steps": result["env_steps"], "seconds": result["seconds"]}


def best_responses(summaries: Mapping[tuple[str, str], dict[str, Any]], guardians: Sequence[str],
                   intruders: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per guardian policy, the intruder policies with the lowest mean J_G (ties: all of them).

    The layout of :func:`mozzie_eval.figures.payoff_matrix.best_responses`, without the paired
    margin
    (``margin`` is None): :func:`mozzie_eval.benchmark.evaluate.evaluate` returns no per-episode
    J_G.
    """
    out: dict[str, dict[str, Any]] = {}
    for g in guardians:
        means = {i: summaries[g, i]["j_g"]["mean"] for i in intruders}
        finite = [m for m in means.values() if math.isfinite(m)]
        lowest = min(finite) if finite else math.nan
        ties = [i for i, m in means.items() if m == lowest] or list(intruders[:1])
        ranked = sorted((m, k) for k, (i, m) in enumerate(means.items())
                        if i not in ties and math.isfinite(m))
        out[g] = {"intruder": ties[0], "ties": ties, "j_g": lowest,
                  "runner_up": intruders[ranked[0][1]] if ranked else None, "margin": None}
    return out


def intruder_security_strategy(summaries: Mapping[tuple[str, str], dict[str, Any]],
                               guardians: Sequence[str], intruders: Sequence[str]) -> str:
    """The intruder policy whose worst case (the largest J_G over the guardians) is smallest."""
    return min(intruders, key=lambda i: max(summaries[g, i]["j_g"]["mean"] for g in guardians))


def crossplay_markdown(report: dict[str, Any]) -> str:
    """:func:`mozzie_eval.figures.payoff_matrix.markdown_report` under a cross-play title, plus the
    policies."""
    body = markdown_report(report).split("\n", 1)[1]  # its own title names a payoff preset
    if all(r["margin"] is None for r in report["best_responses"].values()):
        body = body.replace("Best responses (J_G(runner-up) − J_G(best), paired over the same "
                            "seeds):", "Best responses (lowest mean J_G; ties listed):")
    policies = report["policies"]
    lines = [f"# Cross-play on {report['task']}: J_G = −J_I of every guardian policy against "
             "every intruder policy", "",
             "Guardians: " + ", ".join(f"{k} ({v})" if k != v else k
                                       for k, v in policies["guardians"].items()) + ".",
             "Intruders: " + ", ".join(f"{k} ({v})" if k != v else k
                                       for k, v in policies["intruders"].items()) + ".",
             f"Intruders' security strategy (smallest worst case for them): "
             f"**{report['intruder_security_strategy']}**."]
    return "\n".join(lines) + "\n" + body


def crossplay_csv(report: dict[str, Any]) -> str:
    """One row per cell: mean J_G and its interval, then each per-intruder proportion."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["guardians", "intruders", "J_G", "J_G_ci_low", "J_G_ci_high", "episodes",
                     *(f"{name}{s}" for name in PROBABILITIES for s in ("", "_ci_low",
                                                                       "_ci_high")),
                     "best_response"])
    for g in report["guardians"]:
        for i in report["intruders"]:
            cell = report["cells"][g][i]
            j_g = cell["j_g"]
            probabilities = []
            for name in PROBABILITIES:
                p = cell["probabilities"][name]
                probabilities += [repr(float(p["estimate"])), repr(float(p["ci"][0])),
                                  repr(float(p["ci"][1]))]
            writer.writerow([g, i, repr(float(j_g["mean"])), repr(float(j_g["ci"][0])),
                             repr(float(j_g["ci"][1])), j_g["n"], *probabilities,
                             int(i in report["best_responses"][g]["ties"])])
    return buffer.getvalue()


def write_crossplay(report: dict[str, Any], out: Path) -> dict[str, Path]:
    """Write ``crossplay.json``, ``.csv``, ``.md`` and ``.png`` under ``out``, atomically."""
    out = Path(out)
    report = {k: v for k, v in report.items() if k != "paths"}
    paths = {"json": write_json_atomic(out / f"{CROSSPLAY_STEM}.json", report),
             "csv": write_text_atomic(out / f"{CROSSPLAY_STEM}.csv", crossplay_csv(report)),
             "md": write_text_atomic(out / f"{CROSSPLAY_STEM}.md", crossplay_markdown(report))}
    paths["png"] = plot_heatmap(report, out / f"{CROSSPLAY_STEM}.png")
    return paths


# ------------------------------------------------------------------------------ run records
def _plain(value: Any) -> Any:
    """``value`` as it reads back from JSON (for comparing settings with game.json)."""
    return json.loads(json.dumps(to_jsonable(value)))


def _write_run_info(game_dir: Path, task: Task, args: dict[str, Any]) -> None:
    path = game_dir / RUN_INFO_FILE
    invocations = []
    if path.is_file():
        invocations = read_json(path).get("invocations", [])
    invocations.append({"start_time": now(), "argv": list(sys.argv), "args": args})
    # The same records as a phase's run.json (mozzie_train.runs), for the game as a whole.
    write_json_atomic(path, {"script": "mozzie_train.game", "task": task.to_dict(),
                             "args": args, "invocations": invocations,
                             "versions": versions(), "git": git_state()})


# ------------------------------------------------------------------------------------ the game
def _load_state(game_dir: Path, task: Task, algo: str, seed: int, settings: dict[str, Any],
                ) -> dict[str, Any]:
    """game.json, checked against this invocation; settings not given (None) are filled in."""
    state = read_json(game_dir / STATE_FILE)
    expected = {"task": task.id, "algo": algo, "seed": seed}
    for key, value in expected.items():
        if state.get(key) != value:
            raise ValueError(f"resume: {game_dir / STATE_FILE} has {key}={state.get(key)!r}, "
                             f"this run {key}={value!r}")
    if state["config"]["task"] != _plain(task.to_dict()):
        raise ValueError(f"resume: the task configuration differs from {game_dir / STATE_FILE}")
    for key in ("timesteps", "hyperparams"):
        given, stored = settings[key], state["config"][key]
        if given is not None and _plain(given) != stored:
            raise ValueError(f"resume: {key}={given!r} differs from {stored!r} in "
                             f"{game_dir / STATE_FILE}; resume without it or use another run dir")
    return state


def train_game(task: Task | str = DEFAULT_TASK, algo: str = "ppo", rounds: int | None = None,
               timesteps: int | None = None, seed: int = 0, run_dir: Path | str | None = None,
               resume: bool = False, episodes: int | None = None,
               hyperparams: dict[str, Any] | None = None, progress_bar: bool = False,
               tensorboard: bool = True) -> dict[str, Any]:
    """Alternating best-response training and cross-play (see the module docstring).

    ``rounds``: None means 3 for a new game and game.json's number when resuming (so that a
    plain resume never extends a game). ``timesteps`` per phase (None: the algorithm's default);
    ``hyperparams`` are merged over ``train/hyperparams/<algo>.yml``; ``episodes`` per
    cross-play cell (None: the task's ``quick_episodes``). With ``resume``, None for timesteps,
    hyperparams or episodes also means game.json's value. Returns
    ``{"run_dir", "state", "phases", "crossplay", "paths"}``.
    """
    task = get_task(task) if isinstance(task, str) else task
    _check_game_task(task)
    algo = str(algo).lower()
    if algo not in ALGORITHMS:
        raise ValueError(f"algo={algo!r} must be one of {tuple(ALGORITHMS)}")
    seed = require_int("seed", seed, 0)
    game_dir = Path(run_dir) if run_dir is not None else default_run_dir(task, algo, seed)
    check_output_dir(game_dir, "run_dir")
    state_path = game_dir / STATE_FILE
    remove_stale_temps(game_dir)  # of a write that a killed game left unfinished
    settings = {"timesteps": timesteps, "hyperparams": hyperparams}
    if state_path.is_file():
        if not resume:
            raise ValueError(f"{state_path} exists: pass resume=True (--resume) to continue "
                             "that game, or choose another run dir")
        state = _load_state(game_dir, task, algo, seed, settings)
    else:
        state = {"format": STATE_FORMAT, "task": task.id, "algo": algo, "seed": seed,
                 "rounds": None,
                 "config": {"task": _plain(task.to_dict()), "timesteps": timesteps,
                            "hyperparams": _plain(hyperparams), "episodes": None},
                 "phases": [], "crossplay": None, "complete": False}
    config = state["config"]
    timesteps, hyperparams = config["timesteps"], config["hyperparams"]
    done_rounds = 1 + max((p["round"] for p in state["phases"]), default=-1)
    rounds = int(rounds if rounds is not None else state["rounds"] or DEFAULT_ROUNDS)
    if rounds < max(done_rounds, 1):
        raise ValueError(f"rounds={rounds} must be >= 1 and >= the {done_rounds} round(s) "
                         f"already in {state_path}")
    episodes = int(episodes if episodes is not None else config["episodes"]
                   or task.quick_episodes)
    if episodes < 1:
        raise ValueError(f"episodes={episodes} must be >= 1")
    # Every phase's settings, checked before game.json exists: a refused game leaves no files
    # (train() would refuse them only at the first phase, after the game's records).
    effective_hyperparams(algo, task, hyperparams, timesteps)
    if state["rounds"] != rounds:
        state["complete"] = False
    state["rounds"], config["episodes"] = rounds, episodes
    args = {"task": task.id, "algo": algo, "rounds": rounds, "timesteps": timesteps,
            "seed": seed, "run_dir": str(game_dir), "resume": resume, "episodes": episodes,
            "hyperparams": hyperparams, "progress_bar": progress_bar, "tensorboard": tensorboard}
    game_dir.mkdir(parents=True, exist_ok=True)
    _write_run_info(game_dir, task, args)
    write_json_atomic(state_path, state)

    completed = {p["name"]: p for p in state["phases"]}
    models = {name: game_dir / p["model_path"] for name, p in completed.items()}
    frozen: dict[str, Any] = {}  # model path -> FrozenPolicy, loaded once per invocation

    def member(spec: Any, team: str) -> Any:
        if isinstance(spec, Path):
            key = str(spec)
            if key not in frozen:
                frozen[key] = load_frozen(key, task, team)
            return frozen[key]
        return make_policy(spec, team, task.config)  # a fresh scripted policy per pool

    for r in range(rounds):
        for team in TEAMS:
            name = phase_name(r, team)
            if name in completed:
                if not models[name].is_file():
                    raise ValueError(f"{state_path} lists phase {name} as done, but its model "
                                     f"{models[name]} is missing")
                continue
            specs = opponent_specs(task, team, r, models, algo)
            pool = PolicyPool([member(spec, other_team(team)) for spec in specs.values()],
                              list(specs))
            phase_dir = game_dir / name
            resumed = resume and (phase_dir / CHECKPOINT_ZIP).is_file()
            print(f"[game] {name}: {team} vs {pool.labels}"
                  f"{' (resumed from its checkpoint)' if resumed else ''}", flush=True)
            result = train(task, algo, timesteps=timesteps, seed=phase_seed(seed, r, team),
                           team=team, opponent=pool, run_dir=phase_dir, resume=resumed,
                           hyperparams=hyperparams, progress_bar=progress_bar,
                           tensorboard=tensorboard)
            model_path = Path(result.model_path)
            record = {"name": name, "round": r, "team": team, "seed": phase_seed(seed, r, team),
                      "run_dir": name, "model_path": _relative(model_path, game_dir),
                      "opponents": {k: _describe(v) if not isinstance(v, Path)
                                    else _relative(v, game_dir) for k, v in specs.items()},
                      "num_timesteps": int(result.num_timesteps),
                      "seconds": float(result.seconds), "resumed": resumed}
            state["phases"].append(record)
            completed[name] = record
            models[name] = game_dir / record["model_path"]
            state["crossplay"] = None  # a new model: any earlier cross-play is stale
            write_json_atomic(state_path, state)

    phases = [completed[phase_name(r, team)] for r in range(rounds) for team in TEAMS]
    guardians = {spec: spec for spec in task.side("guardians").baselines}
    intruders = {spec: spec for spec in task.side("intruders").baselines}
    for r in range(rounds):
        guardians[model_label(algo, r)] = models[phase_name(r, "guardians")]
        intruders[model_label(algo, r)] = models[phase_name(r, "intruders")]
    wanted = {"episodes": episodes, "seed": task.seed, "guardians": list(guardians),
              "intruders": list(intruders)}
    previous = state.get("crossplay") or {}
    json_path = game_dir / f"{CROSSPLAY_STEM}.json"
    if {k: previous.get(k) for k in wanted} == wanted and json_path.is_file():
        report = read_json(json_path)
        print(f"[game] cross-play up to date: {json_path}", flush=True)
    else:
        print(f"[game] cross-play: {len(guardians)} × {len(intruders)} cells × {episodes} "
              "episodes", flush=True)
        report = crossplay(task, guardians, intruders, episodes, out=game_dir)
        state["crossplay"] = {**wanted, "security_strategy": report["security_strategy"],
                              "paths": {k: _relative(Path(v), game_dir)
                                        for k, v in report["paths"].items()}}
    state["complete"] = True
    write_json_atomic(state_path, state)
    paths = {k: game_dir / v for k, v in state["crossplay"]["paths"].items()}
    paths.update(state=state_path, run_info=game_dir / RUN_INFO_FILE)
    return {"run_dir": game_dir, "state": state, "phases": phases, "crossplay": report,
            "paths": paths}


def _relative(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` when inside it (portable game.json), else as given."""
    try:
        return str(Path(path).resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(path)


# ---------------------------------------------------------------------------------------- CLI
def parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``["n_steps=64", "policy_kwargs.net_arch=[32,32]"]`` -> nested dict, as
    ``mozzie_train.sb3``'s
    ``--set`` reads it (:func:`mozzie_train.sb3.set_dotted`: YAML values, dotted keys)."""
    out: dict[str, Any] = {}
    for item in items:
        set_dotted(out, item)
    return out


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mozzie-game",
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default=DEFAULT_TASK, help="a game task (mozzie_envs.tasks)")
    parser.add_argument("--algo", default="ppo", help="SB3 algorithm (train/hyperparams/)")
    parser.add_argument("--rounds", type=int, default=None,
                        help=f"rounds of best responses (default {DEFAULT_ROUNDS}, or game.json's "
                        "with --resume)")
    parser.add_argument("--timesteps", type=int, default=None, help="timesteps per phase")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--run-dir", type=Path, default=None,
                        help="default runs/<task id>/game_<algo>_seed<S>")
    parser.add_argument("--resume", action="store_true",
                        help="continue the game in --run-dir from its game.json")
    parser.add_argument("--episodes", type=int, default=None,
                        help="cross-play episodes per cell (default the task's quick_episodes)")
    parser.add_argument("--hyperparams", type=Path, default=None,
                        help="YAML mapping merged over the task's entry for every phase (as "
                        "mozzie-train's); --set applies over it")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="hyperparameter override (repeatable)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-tensorboard", action="store_true", help="no TensorBoard logs")
    args = parser.parse_args(argv)
    try:
        merged = load_yaml(args.hyperparams) if args.hyperparams else {}
        for item in args.overrides:
            set_dotted(merged, item)
    except ValueError as err:
        parser.error(str(err))
    args.hyperparams = merged or None
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """CLI entry point: train the rounds, run the cross-play, print the J_G table."""
    args = parse_args(argv)
    require_extra("matplotlib", "plot", "mozzie-game")  # the cross-play heat map, at the end
    result = train_game(args.task, args.algo, rounds=args.rounds, timesteps=args.timesteps,
                        seed=args.seed, run_dir=args.run_dir, resume=args.resume,
                        episodes=args.episodes, hyperparams=args.hyperparams,
                        progress_bar=not args.no_progress, tensorboard=not args.no_tensorboard)
    report = result["crossplay"]
    print(f"guardians' security strategy: {report['security_strategy']}; "
          f"intruders': {report['intruder_security_strategy']}")
    for path in result["paths"].values():
        print(f"wrote {path}")
    return result


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
