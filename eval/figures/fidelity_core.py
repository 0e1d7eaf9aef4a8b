"""The fidelity report's machinery: budgets, code versions, the cached simulations, verdicts.

Every row of :mod:`mozzie_eval.figures.fidelity` (:mod:`~mozzie_eval.figures.fidelity_pursuit`,
:mod:`~mozzie_eval.figures.fidelity_guardians`, :mod:`~mozzie_eval.figures.fidelity_checks`) is a
:class:`Claim` measured through a :class:`Context` and judged with the helpers here.

Statistics: proportions carry 95 % Wilson intervals; means over episodes carry mean ± 1.96·s/√n.
A claimed exact proportion ("never", "always") is held only if every trial agrees; a claimed
"≈ p" is held if the interval comes within :data:`APPROX_TOL` of p; an ordering is judged on the
point estimates (the intervals are shown beside them), except the motion of Fig. 5.9's optimum,
which must also be resolved by a parametric bootstrap
(:func:`~mozzie_eval.figures.fidelity_guardians.judge_optimum_moves`).

Budgets (trials per P_cap cell; Chapter 4 control period; speed runs; game episodes) are in
:data:`BUDGETS`: the default gives intervals of about ±0.06 at P_cap = 0.5, ``--quick`` is a fast
check of the machinery whose verdicts are not to be trusted. ``--trials`` overrides the trials
of every P_cap cell and of the game.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.benchmark.report_cache import Cache

#: Tolerance of an "≈ p" proportion claim: held if the Wilson interval reaches within it of p.
APPROX_TOL = 0.02


# ------------------------------------------------------------------------------------ budgets
@dataclass(frozen=True)
class Budget:
    """How much simulation each claim gets."""

    name: str
    trials: int  # per P_cap cell (Chapter 5)
    map_trials: int  # per point of the capture-region map (short episodes)
    pursuit_dt: float  # control period of the deterministic Chapter 4 runs (s)
    pursuit_seeds: int  # episodes of the noisy Table 4.2 condition
    kr: tuple[float, ...]  # K_r grid of Fig. 5.9
    speed_envs: int  # environments per (K_r, W) of Fig. 5.7
    speed_settle: float
    speed_measure: float
    speed_w: tuple[float, ...]  # W grid of Fig. 5.7 (rad/√s)
    game_episodes: int  # per cell of the §6.2.3 game
    bisect_dt: float  # step of the Γ′ bisection (s)


#: Fig. 5.9's K_r grid: 0 to 0.9 in steps of 0.1 ((5.17): K_r ∈ [0, 1)). The optimum moves by
#: less than 0.1 between N_P = 6 and 14 (README), so a coarser grid cannot place it.
FIG_5_9_KR = tuple(round(0.1 * i, 1) for i in range(10))

BUDGETS = {
    "default": Budget("default", trials=200, map_trials=100, pursuit_dt=2e-4, pursuit_seeds=20,
                      kr=FIG_5_9_KR, speed_envs=8, speed_settle=10.0,
                      speed_measure=20.0,
                      speed_w=tuple(float(w) for w in np.geomspace(0.1, 20.0, 10)),
                      game_episodes=200, bisect_dt=0.002),
    "quick": Budget("quick", trials=40, map_trials=20, pursuit_dt=1e-3, pursuit_seeds=5,
                    kr=(0.0, 0.3, 0.9), speed_envs=2, speed_settle=4.0, speed_measure=6.0,
                    speed_w=(0.2, 1.0, 5.0), game_episodes=20, bisect_dt=0.01),
}


# -------------------------------------------------------------------------- code versions
#: Module groups whose source a result depends on (packages: every .py file under them).
PURSUIT_CODE = ("mozzie_envs.core", "mozzie_envs.pursuit", "mozzie_baselines.pursuit",
                "mozzie_eval.common.rollout", "mozzie_eval.figures.pursuit_table")
GUARDIANS_CODE = ("mozzie_envs.core", "mozzie_envs.guardians", "mozzie_envs.analysis",
                  "mozzie_baselines.guardians", "mozzie_eval.common.sweep")


def code_version(modules: Sequence[str]) -> str:
    """SHA-256 prefix of the source of ``modules`` (a package: all its ``.py`` files)."""
    digest = hashlib.sha256()
    for name in sorted(set(modules)):
        origin = Path(importlib.util.find_spec(name).origin)
        files = sorted(origin.parent.rglob("*.py")) if origin.name == "__init__.py" else [origin]
        for path in files:
            digest.update(str(path.relative_to(origin.parent)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _key(*parts: Any) -> str:
    return json.dumps(parts, sort_keys=True, default=str, separators=(",", ":"))


def _policy_id(policy: Any) -> dict[str, Any]:
    """A policy's class and its plain parameters (its defaults are in the code version)."""
    plain = {k: v for k, v in vars(policy).items()
             if isinstance(v, (bool, int, float, str, type(None)))}
    return {"class": type(policy).__name__, "params": plain}


# ----------------------------------------------------------------------------- simulations
@dataclass
class Context:
    """What a claim's measurement gets: the budget, the seed, the workers and the cache."""

    budget: Budget
    seed: int
    workers: int
    cache: Cache

    def p_cap(self, config: GuardiansConfig, policy: Any, trials: int | None = None
              ) -> dict[str, Any]:
        """Cached :func:`mozzie_eval.common.sweep.capture_probability` of one cell, with the counts
        the
        claims need (capture among encounters, among aligned encounters)."""
        from mozzie_eval.common.sweep import Proportion, capture_probability

        trials = trials or self.budget.trials
        chunk = min(trials, 100)
        key = _key("p_cap", config.to_dict(), _policy_id(policy), trials, self.seed, chunk,
                   code_version(GUARDIANS_CODE))

        def compute() -> dict[str, Any]:
            res = capture_probability(config, policy, trials, seed=self.seed,
                                      workers=self.workers, chunk=chunk)
            out = res.outcomes
            cap, enc, ali = (out[k].astype(bool) for k in ("captured", "encounter", "aligned"))
            return {"p_cap": vars(res.p_cap), "p_enctr": vars(res.p_enctr),
                    "p_align": vars(res.p_align),
                    "cap_given_enctr": vars(Proportion.of(int((cap & enc).sum()), int(enc.sum()))),
                    "cap_given_aligned": vars(Proportion.of(int((cap & ali).sum()),
                                                            int(ali.sum()))),
                    "seconds": res.seconds}

        return self.cache.get_or_run(key, compute)

    def pursuit(self, condition: str, law: str, dt: float | None = None) -> dict[str, Any]:
        """Cached Fig. 4.6 rollout of one law under one condition of
        :func:`mozzie_eval.figures.pursuit_table.condition_configs` (control period ``dt`` of the
        deterministic ones, default the budget's): each metric's mean and interval."""
        from mozzie_eval.common.rollout import rollout
        from mozzie_eval.figures import pursuit_table as pt
        from mozzie_eval.figures.fidelity_pursuit import pursuit_law_specs
        from mozzie_eval.figures.payoff_matrix import mean_interval

        config = pt.condition_configs(dt or self.budget.pursuit_dt)[condition]
        seeds = self.budget.pursuit_seeds
        key = _key("pursuit", condition, law, dataclasses.asdict(config), seeds, self.seed,
                   code_version(PURSUIT_CODE))

        def compute() -> dict[str, Any]:
            res = rollout(config, pt.make_law(pursuit_law_specs()[law], config),
                          num_envs=pt.num_envs_for(config, seeds), seed=self.seed)
            captured = res.metrics["captured"].astype(bool)
            return {name: mean_interval(values[captured] if name == "T_cap" else values)
                    for name, values in res.metrics.items()}

        return self.cache.get_or_run(key, compute)


# ------------------------------------------------------------------------------- verdicts
def fmt_prop(p: dict[str, Any]) -> tuple[str, str]:
    """(``k/n = p``, ``[low, high]``) of a proportion."""
    est = "—" if p["trials"] == 0 else f"{p['estimate']:.3f}"
    return f"{p['successes']}/{p['trials']} = {est}", f"[{p['ci'][0]:.3f}, {p['ci'][1]:.3f}]"


def exact_proportion(props: dict[str, dict[str, Any]], value: float) -> tuple[bool, str]:
    """Held if every proportion is exactly ``value`` (0 or 1: "never" / "always") in all trials;
    the reason names the cells that break it. Cells without trials do not count."""
    bad = [name for name, p in props.items()
           if p["trials"] and p["successes"] != round(value * p["trials"])]
    empty = [name for name, p in props.items() if not p["trials"]]
    if bad:
        return False, "; ".join(f"{n}: {fmt_prop(props[n])[0]}" for n in bad)
    if len(empty) == len(props):
        return False, "no trials to judge"
    return True, ""


def approx_proportion(props: dict[str, dict[str, Any]], value: float,
                      tol: float = APPROX_TOL) -> tuple[bool, str]:
    """Held if each proportion's 95 % interval reaches within ``tol`` of ``value`` ("≈ p")."""
    bad = [name for name, p in props.items()
           if p["ci"][0] > value + tol or p["ci"][1] < value - tol]
    if bad:
        return False, "; ".join(f"{n}: {' '.join(fmt_prop(props[n]))}" for n in bad)
    return True, ""


def smallest(values: dict[str, float], best: str, largest: bool = False) -> tuple[bool, str]:
    """Held if ``values[best]`` is strictly below (``largest``: above) every other value; the
    reason names those that beat or tie it."""
    sign = -1.0 if largest else 1.0
    beaten = [n for n, v in values.items() if n != best and sign * v <= sign * values[best]]
    if beaten:
        word = "largest" if largest else "smallest"
        return False, (f"{best} {values[best]:.3g} is not the {word}: "
                       + ", ".join(f"{n} {values[n]:.3g}" for n in beaten))
    return True, ""


def non_decreasing(labels: Sequence[str], values: Sequence[float], strict_end: bool = True
                   ) -> tuple[bool, str]:
    """Held if ``values`` never decrease along ``labels`` and (``strict_end``) end above where
    they start."""
    drops = [f"{labels[k]} → {labels[k + 1]}: {values[k]:g} → {values[k + 1]:g}"
             for k in range(len(values) - 1) if values[k + 1] < values[k]]
    if drops:
        return False, "decreases " + "; ".join(drops)
    if strict_end and len(values) > 1 and not values[-1] > values[0]:
        return False, f"does not move: {values[0]:g} at {labels[0]} and {labels[-1]}"
    return True, ""


# ------------------------------------------------------------------------------ the claims
@dataclass(frozen=True)
class Claim:
    """A quantitative claim: ``measure(ctx) -> data`` (cached), ``judge(data) -> row fields``."""

    id: str
    source: str
    statement: str
    measure: Callable[[Context], dict[str, Any]]
    judge: Callable[[dict[str, Any]], dict[str, Any]]
    code: tuple[str, ...]


def verdict(measured: str, interval: str | None, held: bool, reason: str = "") -> dict[str, Any]:
    """The judged fields of a row."""
    return {"measured": measured, "interval": interval, "held": bool(held),
            "reason": "" if held else reason}
