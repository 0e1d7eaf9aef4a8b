"""Do a guardian task's reward terms rank the scripted strategies as its metric P_cap does?

A learner maximises its reward, and is judged by P_cap: a reward term that ranks strategies
otherwise teaches something else than the task. :func:`term_returns` plays each scripted
strategy of a task on its test episodes (episode t seeded ``task.seed + t``, in chunks of 100
seeded as ``mozzie-evaluate`` seeds them) and sums, per episode, every term of the guardians'
"capture" reward at unit weight (:attr:`~mozzie_envs.guardians.batch.GuardiansBatch.reward_terms`):
the capture reward, the encounter reward, the station cost, the certificate shaping in version
1's form (Φ(s′) − Φ(s), ``shaping_potential="escape"``) and in version 2's (γΦ(s′) − Φ(s) with
the learner's γ and potentials that vanish at the end, "absorbing"), and the formation term in
version 2's form. Both forms are stepped in lockstep with the same actions (the strategies do not
see the reward: their observations are checked equal). A version's episode return is then the
weighted sum of these (its task's weights), and so is each term alone.

Usage::

    python -m mozzie_eval.benchmark.reward_ranking --tasks guardians-gamma0.9 guardians-gamma0.5 \\
        guardians-latency [--workers 2] [--out results]

Each (task, strategy) is written atomically to ``<out>/reward_ranking/<task id>/<stem>.json``
(resumable: a rerun reads what is there). The printed tables give, per task, P_cap and the mean
episode return (undiscounted, as training logs it) of each strategy under version 1's reward,
version 2's, and each term alone, with Kendall's τ_b of each column against P_cap.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from mozzie_envs.guardians.batch import REWARD_TERMS, GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.tasks import GUARDIAN_GAMMA, GUARDIAN_REWARD, GUARDIAN_REWARD_V1, Task, get_task
from mozzie_eval.benchmark.evaluate import CHUNK, output_stem
from mozzie_eval.benchmark.policies import make_policy
from mozzie_eval.common.io import check_output_dir, read_json, remove_stale_temps, write_json_atomic
from mozzie_eval.common.sweep import chunk_policy_seed, make_executor, prepare_policy

#: The default tasks: the full-control guardian tasks.
DEFAULT_TASKS = ("guardians-gamma0.9", "guardians-gamma0.5", "guardians-latency")
#: Every term at unit weight, in version 1's form and in version 2's.
UNIT_TERMS = {"capture_reward": 1.0, "encounter_reward": 1.0, "station_cost": 1.0,
              "certificate_shaping": 1.0, "formation_shaping": 1.0}
#: The columns of the tables: (name, form, term); form "v1" is the "escape" potential with
#: γ = 1, "v2" the "absorbing" one with the learner's γ.
COLUMNS = (("capture", "v1", "capture"), ("encounter", "v1", "encounter"),
           ("station cost", "v1", "station"), ("certificate v1", "v1", "certificate"),
           ("certificate v2", "v2", "certificate"), ("formation v2", "v2", "formation"))
#: Which weight of a reward dict weighs each term.
_WEIGHTS = {"capture": "capture_reward", "encounter": "encounter_reward",
            "station": "station_cost", "certificate": "certificate_shaping",
            "formation": "formation_shaping"}


def forms(config: GuardiansConfig, gamma: float = GUARDIAN_GAMMA) -> dict[str, GuardiansConfig]:
    """``config`` with every reward term at unit weight in version 1's form ("v1": γ = 1,
    "escape") and version 2's ("v2": ``gamma``, "absorbing")."""
    base = dataclasses.replace(config, reward="capture", **UNIT_TERMS)
    return {"v1": dataclasses.replace(base, shaping_gamma=1.0, shaping_potential="escape"),
            "v2": dataclasses.replace(base, shaping_gamma=gamma, shaping_potential="absorbing")}


def play_terms(config: GuardiansConfig, spec: str, seed: int, index: int, size: int,
               gamma: float = GUARDIAN_GAMMA) -> dict[str, np.ndarray]:
    """Episodes ``index·CHUNK …`` (``size`` of them, seeded ``seed + index·CHUNK + b``, the
    policy ``chunk_policy_seed(seed, index)``) of ``spec`` on both :func:`forms` of ``config``
    in lockstep; per episode, every term's undiscounted sum (``"<form>/<term>"``) and
    γ-discounted sum (``"<form>/<term>/discounted"``) up to the step that ends it, and
    ``captured``."""
    configs = forms(config, gamma)
    batches = {form: GuardiansBatch(cfg, size) for form, cfg in configs.items()}
    obs = {form: b.reset(seed=seed + index * CHUNK) for form, b in batches.items()}
    policy = prepare_policy(make_policy(spec, "guardians", config), configs["v1"],
                            chunk_policy_seed(seed, index))
    sums = {f"{form}/{term}{kind}": np.zeros(size) for form in configs
            for term in REWARD_TERMS for kind in ("", "/discounted")}
    done, weight = np.zeros(size, bool), np.ones(size)
    while not done.all():
        if not np.array_equal(obs["v1"], obs["v2"]):
            raise RuntimeError("the two reward forms' observations differ: the reward leaked "
                               "into the dynamics")
        action = policy(obs["v1"])
        ended = np.zeros(size, bool)
        for form, batch in batches.items():
            result = batch.step(action)
            obs[form] = result.obs
            live = ~done
            for term, values in batch.reward_terms.items():
                sums[f"{form}/{term}"] += np.where(live, values, 0.0)
                sums[f"{form}/{term}/discounted"] += np.where(live, weight * values, 0.0)
            ended = result.terminated | result.truncated
        weight = weight * gamma
        done |= ended
    sums["captured"] = batches["v1"].metrics()["captured"].any(axis=1).astype(float)
    return sums


def _play_star(args: tuple) -> dict[str, np.ndarray]:
    return play_terms(*args)


def term_returns(task: Task, spec: str, workers: int = 1, episodes: int | None = None,
                 executor: concurrent.futures.Executor | None = None) -> dict[str, Any]:
    """Mean per-episode sums of every term (see :func:`play_terms`) of ``spec`` over the task's
    test episodes (or the first ``episodes``), with P_cap."""
    episodes = task.episodes if episodes is None else int(episodes)
    jobs = [(task.config, spec, task.seed, c, min(CHUNK, episodes - c * CHUNK))
            for c in range(-(-episodes // CHUNK))]
    if executor is None and workers == 1:
        parts = [_play_star(job) for job in jobs]
    else:
        own = executor is None
        pool = make_executor(workers) if own else executor
        try:
            parts = list(pool.map(_play_star, jobs))
        finally:
            if own:
                pool.shutdown()
    sums = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    return {"task": task.id, "policy": spec, "episodes": episodes, "seed": task.seed,
            "gamma": GUARDIAN_GAMMA, "p_cap": float(sums.pop("captured").mean()),
            "means": {name: float(v.mean()) for name, v in sums.items()},
            "sds": {name: float(v.std(ddof=1)) if v.size > 1 else 0.0
                    for name, v in sums.items()}}


def version_return(row: dict[str, Any], weights: dict[str, Any], discounted: bool = False
                   ) -> float:
    """The mean episode return of ``row``'s strategy under a reward of ``weights`` (a task's
    reward dict: its ``shaping_potential`` picks the form of the shaping terms)."""
    form = "v2" if weights.get("shaping_potential") == "absorbing" else "v1"
    suffix = "/discounted" if discounted else ""
    return float(sum(weights.get(key, 0.0) * row["means"][f"{form}/{term}{suffix}"]
                     for term, key in _WEIGHTS.items()))


#: Sums closer than this are ties (a telescoped sum is 0 up to rounding, ~1e-16).
TIE = 1e-12


def kendall(values: Sequence[float], reference: Sequence[float]) -> float:
    """Kendall's τ_b of ``values`` against ``reference`` (1: the same order; NaN if either
    is constant), values within :data:`TIE` of each other counted as ties."""
    values = np.round(np.asarray(values, float) / TIE) * TIE
    if len(set(values)) < 2 or len(set(reference)) < 2:
        return float("nan")
    return float(stats.kendalltau(values, reference).statistic)


def columns() -> list[tuple[str, Any]]:
    """(name, row -> value) of every column: the two versions' returns, undiscounted and
    γ-discounted, then each term alone."""
    out = [("v1 reward", lambda r: version_return(r, GUARDIAN_REWARD_V1)),
           ("v2 reward", lambda r: version_return(r, GUARDIAN_REWARD)),
           ("v1 reward, γ-disc.", lambda r: version_return(r, GUARDIAN_REWARD_V1, True)),
           ("v2 reward, γ-disc.", lambda r: version_return(r, GUARDIAN_REWARD, True))]
    out += [(name, lambda r, f=form, t=term: r["means"][f"{f}/{t}"])
            for name, form, term in COLUMNS]
    out += [(f"{name}, γ-disc.", lambda r, f=form, t=term: r["means"][f"{f}/{t}/discounted"])
            for name, form, term in COLUMNS if term in ("capture", "certificate", "formation")
            and (form == "v2" or term == "capture")]
    return out


#: The columns of the totals table (the rest are the terms table's).
TOTALS = 4


def table(rows: Sequence[dict[str, Any]], which: str = "totals") -> str:
    """The markdown table of one task's rows, sorted by P_cap, with τ_b against P_cap:
    ``which="totals"`` the versions' returns, "terms" each term alone."""
    rows = sorted(rows, key=lambda r: -r["p_cap"])
    cols = columns()
    cols = cols[:TOTALS] if which == "totals" else cols[TOTALS:]
    lines = ["| strategy | P_cap | " + " | ".join(name for name, _ in cols) + " |",
             "|" + "---|" * (len(cols) + 2)]
    values = {name: [get(r) for r in rows] for name, get in cols}
    for i, row in enumerate(rows):
        lines.append(f"| `{row['policy']}` | {row['p_cap']:.3f} | "
                     + " | ".join(_number(values[name][i]) for name, _ in cols) + " |")
    p_cap = [r["p_cap"] for r in rows]
    lines.append("| Kendall τ_b vs P_cap | 1 | "
                 + " | ".join(_tau(kendall(values[name], p_cap)) for name, _ in cols) + " |")
    return "\n".join(lines)


def tau_summary(results: dict[str, Sequence[dict[str, Any]]]) -> str:
    """One markdown table: Kendall's τ_b against P_cap of every column (rows) on every task."""
    tasks = list(results)
    lines = ["| reward | " + " | ".join(tasks) + " |", "|" + "---|" * (len(tasks) + 1)]
    for name, get in columns():
        cells = []
        for task in tasks:
            rows = results[task]
            cells.append(_tau(kendall([get(r) for r in rows], [r["p_cap"] for r in rows])))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _tau(value: float) -> str:
    return "—" if not np.isfinite(value) else f"{value:.2f}"


def _number(value: float) -> str:
    """Three decimals, or three significant digits for the small discounted sums (0 for a
    sum that is 0 up to rounding)."""
    if abs(value) < TIE:
        return "0"
    return f"{value:.3f}" if abs(value) >= 0.01 else f"{value:.2e}"


def measure(task_names: Sequence[str], out: Path, workers: int = 1,
            episodes: int | None = None) -> dict[str, list[dict[str, Any]]]:
    """Every (task, baseline) row, read where written already, else played and written."""
    results: dict[str, list[dict[str, Any]]] = {}
    executor = make_executor(workers) if workers > 1 else None
    try:
        for name in task_names:
            task = get_task(name)
            folder = Path(out) / "reward_ranking" / task.id
            remove_stale_temps(folder)
            rows = results.setdefault(task.id, [])
            for spec in task.side().baselines:
                stem = output_stem({"team": "guardians", "policy": spec, "opponent": None})
                path = folder / f"{stem}.json"
                if path.is_file():
                    row = read_json(path)
                else:
                    row = term_returns(task, spec, workers, episodes, executor)
                    write_json_atomic(path, row)
                print(f"{task.id} {spec}: P_cap {row['p_cap']:.3f}, v1 "
                      f"{version_return(row, GUARDIAN_REWARD_V1):.3f}, v2 "
                      f"{version_return(row, GUARDIAN_REWARD):.3f}", flush=True)
                rows.append(row)
    finally:
        if executor is not None:
            executor.shutdown()
    return results


def main(argv: Sequence[str] | None = None) -> dict[str, list[dict[str, Any]]]:
    """CLI entry point: measure, print one table per task."""
    parser = argparse.ArgumentParser(prog="python -m mozzie_eval.benchmark.reward_ranking",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    parser.add_argument("--episodes", type=int, default=None, help="default: the protocol's")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    check_output_dir(args.out)
    results = measure(args.tasks, args.out, args.workers, args.episodes)
    print(f"\nKendall τ_b against P_cap (γ = {GUARDIAN_GAMMA} per step)\n")
    print(tau_summary(results))
    for task_id, rows in results.items():
        for which in ("totals", "terms"):
            print(f"\n{task_id}: mean episode return, {which}\n")
            print(table(rows, which))
    return results


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
