"""The benchmark task suite: named, versioned environment configurations with their protocol.

A :class:`Task` fixes everything a published number depends on: the environment configuration,
which team learns, the evaluation protocol (episodes, the seed of episode 0, the metric and its
direction) and the scripted baselines it is compared with. Results quoted as
``<task id>: <metric> = x [lo, hi]`` are comparable across papers as long as the id (name and
version) matches; a change to anything a task fixes bumps its version, and an older id then
raises a stale-version error (:data:`STALE_REASONS` says what changed).

Usage::

    from mozzie_envs.tasks import TASKS, get_task
    task = get_task("guardians-gamma0.9")        # or "guardians-gamma0.9-v1"
    task.config, task.team, task.metric, task.episodes

Evaluation (``mozzie-evaluate``) plays episode t of the protocol in the environment
seeded ``task.seed + t`` — the same episodes for every policy — and reports the metric with a
95 % interval (Wilson for proportions, normal approximation for means). The best scripted
baseline of each task, with its interval, is computed by ``mozzie-report`` (see
``docs/benchmark/report.md``), never typed in here.

Metrics (per episode, then averaged):

- ``p_cap``: the intruder (or the target) was captured; a proportion.
- ``return``: the learner's undiscounted episode return (the environment's reward).
- ``J``: the pursuit cost ∫ r² dt of Fig. 4.7 over the horizon (lower is better).
- ``J_G``: the guardians' payoff −Σ_i J_i of (6.1) (the intruders' side is ``J_I`` = −J_G).
- ``p_couple``: a learning male coupled with a female (Definition 3.1) within the episode.

Tuned baselines: each side's baselines are followed by the specs tuned for it on the validation
episodes (``mozzie-tune``), read from the package's shipped ``mozzie_envs/tuned_baselines.json``
(:data:`TUNED_BASELINES_FILE`, which the code never writes). To use your own tuned baselines,
write them under your results folder and point the environment variable
``MOZZIE_TUNED_BASELINES`` at that file before the process starts, e.g.::

    mozzie-tune --task guardians-gamma0.9 --out results
    mozzie-tune --write-task-baselines --out results      # writes results/tuned_baselines.json
    export MOZZIE_TUNED_BASELINES=results/tuned_baselines.json
    mozzie-report --tasks guardians-gamma0.9 --no-train   # the tuned specs among the baselines

The override replaces the shipped file (``mozzie-tune --write-task-baselines`` starts its file
from the shipped entries, so the tasks it did not tune keep theirs); it is read when this module
is first imported (:func:`tuned_baselines_file`). :func:`tuned_entries` and
:func:`tuned_baselines` also take a ``path`` to read another file explicitly.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.mosquito.mating import MatingModelConfig
from mozzie_envs.pursuit.config import PursuitConfig

FAMILIES = ("pursuit", "guardians", "game", "mating")
#: Validation episode t (training, tuning) is seeded ``task.seed + VALIDATION_OFFSET + t``; the
#: test episodes of the protocol are ``task.seed + t``, t < 1,000,000, so the two never meet.
VALIDATION_OFFSET = 1_000_000
#: Tuned scripted baselines per task, shipped with the package: read-only (``mozzie-tune
#: --write-task-baselines`` writes under its ``--out``; :mod:`mozzie_eval.tune`).
TUNED_BASELINES_FILE = Path(__file__).with_name("tuned_baselines.json")
#: Environment variable naming a tuned-baselines file that replaces :data:`TUNED_BASELINES_FILE`.
TUNED_BASELINES_ENV = "MOZZIE_TUNED_BASELINES"
#: metric name -> (kind, higher_is_better); "proportion" metrics get Wilson intervals.
METRICS: dict[str, tuple[str, bool]] = {
    "p_cap": ("proportion", True),
    "return": ("mean", True),
    "J": ("mean", False),
    "J_G": ("mean", True),
    "J_I": ("mean", True),
    "p_couple": ("proportion", True),
}


@dataclass(frozen=True)
class Side:
    """One team of a task as the learner sees it: which SB3 team, its metric, its baselines.

    ``opponent`` is the scripted policy that plays the other team when this side is evaluated
    (None when the other team is scripted inside the environment); ``opponents`` are the other
    team's scripted policies a report crosses this side with.
    """

    team: str
    metric: str
    baselines: tuple[str, ...]
    opponent: str | None = None
    opponents: tuple[str, ...] = ()

    @property
    def higher_is_better(self) -> bool:
        """Whether a larger value of the side's metric is better."""
        return METRICS[self.metric][1]


@dataclass(frozen=True)
class Task:
    """A benchmark task: configuration + learner side(s) + evaluation protocol.

    ``sides[0]`` is the default learner. ``episodes``/``quick_episodes`` are the protocol's and
    the smoke version's number of evaluation episodes; episode t is seeded ``seed + t``.
    ``action_repeat``: a learned policy decides every this many environment steps and its
    action is held in between (zero-order hold; ``SharedVecEnv(action_repeat=...)``,
    ``FrozenPolicy(action_repeat=...)``); the scripted baselines act every step, as printed.
    """

    name: str
    version: int
    family: str
    description: str
    config: PursuitConfig | GuardiansConfig | MatingModelConfig
    sides: tuple[Side, ...]
    episodes: int
    quick_episodes: int
    seed: int = 1_000_000
    action_repeat: int = 1

    def __post_init__(self) -> None:
        if self.family not in FAMILIES:
            raise ValueError(f"family={self.family!r} must be one of {FAMILIES}")
        for side in self.sides:
            if side.metric not in METRICS:
                raise ValueError(f"metric={side.metric!r} must be one of {sorted(METRICS)}")
        if not isinstance(self.action_repeat, int) or self.action_repeat < 1:
            raise ValueError(f"action_repeat={self.action_repeat!r} must be an integer >= 1")

    @property
    def id(self) -> str:
        """The versioned name, e.g. ``guardians-gamma0.9-v1``."""
        return f"{self.name}-v{self.version}"

    @property
    def team(self) -> str:
        """The default learner's team."""
        return self.sides[0].team

    @property
    def metric(self) -> str:
        """The default learner's metric."""
        return self.sides[0].metric

    @property
    def teams(self) -> tuple[str, ...]:
        """Every team that can learn in this task."""
        return tuple(side.team for side in self.sides)

    def side(self, team: str | None = None) -> Side:
        """The side of ``team`` (the default learner's for None)."""
        if team is None:
            return self.sides[0]
        for side in self.sides:
            if side.team == team:
                return side
        raise ValueError(f"team={team!r} must be one of {self.teams} for task {self.id}")

    def with_config(self, **changes: Any) -> Task:
        """A copy with configuration fields changed (for experiments; no longer the task)."""
        config = type(self.config).from_kwargs(self.config, **changes)
        return dataclasses.replace(self, config=config)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly description (written beside every result)."""
        return {"id": self.id, "name": self.name, "version": self.version,
                "family": self.family, "description": self.description,
                "config": _config_dict(self.config),
                "sides": [dataclasses.asdict(s) for s in self.sides],
                "episodes": self.episodes, "quick_episodes": self.quick_episodes,
                "seed": self.seed, "action_repeat": self.action_repeat}


def _config_dict(config: PursuitConfig | GuardiansConfig) -> dict[str, Any]:
    to_dict = getattr(config, "to_dict", None)
    if callable(to_dict):
        return to_dict()
    return {name: _plain(getattr(config, name)) for name in config.field_names()}


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, float) and value == float("inf"):
        return "inf"
    return value


#: Why each version superseded the one before (quoted in the stale-version error).
STALE_REASONS = {
    1: "v1 changed the protocol: a perceived but unrecognised intruder is no swarm mate "
       "(5.16), Γ is set through v_T with Table 5.1's guardians fixed (§5.3.3), the guardians "
       "start spread over a disc (the steady-state swarm), b_a = 10 s⁻¹, c = ū_P/ρ_s, latency "
       "in whole steps, 'hold' capture against accelerating intruders, and the scripted "
       "baselines are tuned on the validation seeds. ",
}

# ------------------------------------------------------------------------------------ the suite
PURSUIT_BASELINES = ("BioInspired", "PartialStability", "SlidingMode", "Naive:mu_star=0.4",
                     "PurePursuit", "ProportionalNavigation")
#: Orbiting and Circling fly to their formation from the task's start during the warm-up.
GUARDIAN_BASELINES = ("Static", "RandomSwarming:k_r=0.0", "RandomSwarming:k_r=0.2",
                      "VelocityAlignment", "Orbiting", "Circling")
INTRUDER_BASELINES = ("Straight", "BreakAway")
#: Guardian tasks: Table 5.1 with α = 0.5 (Figs. 5.9/5.11) and the alert channel on, so that
#: velocity alignment works and a learner has the same one-bit channel.
GUARDIAN_ALPHA = 0.5
#: The guardians' learning reward (the metric, P_cap, does not depend on it): 1 per capture,
#: 0.1 per first close encounter, a station-keeping cost of 0.1 (‖r‖/ρ_s)² per second, without
#: which PPO's first random swarms drift away and never meet an intruder, and the
#: potential-based capture-certificate shaping (Prop. 5.2's V), a signal before any capture.
GUARDIAN_REWARD = {"capture_reward": 1.0, "encounter_reward": 0.1, "station_cost": 0.1,
                   "certificate_shaping": 1.0}
#: Learned guardians decide every 5 steps (0.1 s at dt = 0.02 s; twice as many steps at the
#: latency task's dt = 0.01 s): deciding every 0.02 s step, PPO cannot tell one action's effect
#: from the exploration noise of the next ones.
GUARDIAN_ACTION_REPEAT = 5
#: Learned males decide every 5 steps too (0.1 s at dt = 0.02 s).
MATING_ACTION_REPEAT = 5


def _pursuit(**changes: Any) -> PursuitConfig:
    return PursuitConfig(**changes)


def _guardians(gamma: float, **changes: Any) -> GuardiansConfig:
    return GuardiansConfig.from_nondimensional(gamma, GUARDIAN_ALPHA, 10, alert=True,
                                               **{**GUARDIAN_REWARD, **changes})


def _pursuit_side(metric: str) -> tuple[Side, ...]:
    return (Side(team="pursuer", metric=metric, baselines=PURSUIT_BASELINES),)


def _guardian_side() -> tuple[Side, ...]:
    return (Side(team="guardians", metric="p_cap", baselines=GUARDIAN_BASELINES),)


def tuned_baselines_file() -> Path:
    """The tuned-baselines file the tasks read: ``$MOZZIE_TUNED_BASELINES`` when set (it must
    exist: a mistyped override is an error, not silently the shipped file), else the shipped
    :data:`TUNED_BASELINES_FILE`."""
    override = os.environ.get(TUNED_BASELINES_ENV, "").strip()
    if not override:
        return TUNED_BASELINES_FILE
    path = Path(override).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"{TUNED_BASELINES_ENV}={override}: no such file (write it with "
                                "mozzie-tune --write-task-baselines --out DIR, or unset the "
                                "variable to use the shipped tuned baselines)")
    return path


def tuned_entries(task_id: str, path: str | Path | None = None) -> tuple[dict, ...]:
    """The tuned-baseline entries (``{"spec": ..., "strategy": ..., ...}``) of the task
    ``task_id`` (``name-vN``) in ``path`` (default: the file :data:`TASKS` was built from,
    :func:`tuned_baselines_file` at import: the ``MOZZIE_TUNED_BASELINES`` override or the
    shipped file).

    The file maps task names to ``{"id": <task id>, "baselines": [{"spec": ...}, ...]}``;
    entries tuned for another version of the task give nothing (they solved another problem).
    """
    path = _TUNED_FILE if path is None else Path(path)
    if not path.is_file():
        return ()
    name = task_id.rsplit("-v", 1)[0]
    entry = json.loads(path.read_text(encoding="utf-8")).get("tasks", {}).get(name)
    if not entry or entry.get("id") != task_id:
        return ()
    return tuple(entry["baselines"])


def _spec_name(spec: str) -> str:
    return str(spec).partition(":")[0].strip()


def _for_side(entry: dict, side: Side) -> bool:
    """Whether a tuned entry belongs to ``side``: its ``team`` when it names one, else (entries
    written before they named it) whether the side's own baselines include its strategy."""
    if entry.get("team") is not None:
        return entry["team"] == side.team
    strategy = entry.get("strategy") or _spec_name(entry["spec"])
    return strategy in {_spec_name(spec) for spec in side.baselines}


def tuned_baselines(task_id: str, path: str | Path | None = None,
                    side: Side | None = None) -> tuple[str, ...]:
    """The tuned baseline specs of the task ``task_id`` (``name-vN``) in ``path``
    (:func:`tuned_entries`); with ``side``, only those tuned for that side."""
    return tuple(str(e["spec"]) for e in tuned_entries(task_id, path)
                 if side is None or _for_side(e, side))


def _with_tuned(task: Task, path: str | Path | None = None) -> Task:
    """``task`` with the tuned baselines of each of its sides (guardian strategies, pursuit
    laws, …; in ``path``, default :func:`tuned_entries`'s) appended to that side's
    baselines."""
    entries = tuned_entries(task.id, path)
    sides = tuple(dataclasses.replace(side, baselines=side.baselines + tuple(dict.fromkeys(
                      str(e["spec"]) for e in entries
                      if _for_side(e, side) and str(e["spec"]) not in side.baselines)))
                  for side in task.sides)
    return dataclasses.replace(task, sides=sides)


_SUITE = (
    Task("pursuit-intercept", 1, "pursuit",
         "Fig. 4.6 conditions (ideal actuation and sensing, the §4.2.4 sinusoidal target with "
         "ū_T = 0.5 m/s²) from random initial states: target 1–3 m away at any bearing, up to "
         "1 m/s. Ends at the first close encounter r < 0.1 m or after 10 s. Metric: the "
         "pursuer's return (−0.1∫‖u‖²dt − 0.1∫r²dt + 10 at capture), which rewards quick, "
         "economical interception.",
         _pursuit(), _pursuit_side("return"), episodes=500, quick_episodes=50),
    Task("pursuit-noisy", 1, "pursuit",
         "As pursuit-intercept with the hovercraft of §4.3: a 1 m/s² motor limit (norm "
         "saturation) and Table 4.1's measurement noise on [r, ṙ, rθ̇]. Metric: the pursuer's "
         "return, as in pursuit-intercept (P_cap within 10 s is reported beside it).",
         _pursuit(accel_limit=1.0, noise="hovercraft"), _pursuit_side("return"),
         episodes=500, quick_episodes=50),
    Task("pursuit-tracking", 1, "pursuit",
         "Near-miss continuation (Fig. 4.7): the saturated, noisy pursuer keeps tracking the "
         "target for the whole 10 s instead of stopping at the first encounter. Metric: "
         "J = ∫r²dt (lower is better).",
         _pursuit(accel_limit=1.0, noise="hovercraft", mode="tracking"), _pursuit_side("J"),
         episodes=500, quick_episodes=50),
    Task("guardians-gamma0.9", 1, "guardians",
         "Ten guardians (Table 5.1, α = 0.5) against one straight-line intruder at Γ = 0.9 "
         "(5.2), inside the region where one guardian cannot capture head-on (Prop. 5.1); "
         "alert channel on. Metric: P_cap.",
         _guardians(0.9), _guardian_side(), episodes=1000,
         quick_episodes=100, action_repeat=GUARDIAN_ACTION_REPEAT),
    Task("guardians-gamma0.5", 1, "guardians",
         "As guardians-gamma0.9 at Γ = 0.5, far below the static limit, where the scripted "
         "strategies struggle (Figs. 5.9, 5.11): the same guardians against a faster intruder, "
         "v_T ≈ 4.02 m/s (§5.3.3). Metric: P_cap.",
         _guardians(0.5), _guardian_side(), episodes=1000,
         quick_episodes=100, action_repeat=GUARDIAN_ACTION_REPEAT),
    Task("guardians-latency", 1, "guardians",
         "As guardians-gamma0.9 with the actuation latency τ = 0.17 s of §5.4.1 (Γ′ of (5.28) "
         "below Γ), at dt = 0.01 s so that the delay is 17 whole steps. Metric: P_cap.",
         _guardians(0.9, latency=0.17, dt=0.01), _guardian_side(), episodes=1000,
         quick_episodes=100, action_repeat=2 * GUARDIAN_ACTION_REPEAT),
    Task("guardians-strategy-gamma0.9", 1, "guardians",
         "guardians-gamma0.9 in the strategy track: the dissertation's switching (5.9) is the "
         "environment's (control=\"strategy\"), so the action is the swarming force and the "
         "alert bit, and a guardian that has recognised the intruder runs the pursuit law (5.5) "
         "at every step, as the scripted strategies do. Metric: P_cap.",
         _guardians(0.9, control="strategy"), _guardian_side(), episodes=1000,
         quick_episodes=100, action_repeat=GUARDIAN_ACTION_REPEAT),
    Task("guardians-strategy-gamma0.5", 1, "guardians",
         "guardians-gamma0.5 in the strategy track (see guardians-strategy-gamma0.9). "
         "Metric: P_cap.",
         _guardians(0.5, control="strategy"), _guardian_side(), episodes=1000,
         quick_episodes=100, action_repeat=GUARDIAN_ACTION_REPEAT),
    Task("guardians-strategy-latency", 1, "guardians",
         "guardians-latency in the strategy track (see guardians-strategy-gamma0.9): the "
         "pursuit law's commands go through the same 0.17 s latency. Metric: P_cap.",
         _guardians(0.9, latency=0.17, dt=0.01, control="strategy"), _guardian_side(),
         episodes=1000, quick_episodes=100, action_repeat=2 * GUARDIAN_ACTION_REPEAT),
    Task("guardians-vs-intruders", 1, "game",
         "The payoff game of §6.2.3: ten guardians against three learning intruders (Γ = 0.9, "
         "α = 0.5, random arrivals), η = 0.5, τ = ∞ (the 'intermediate' preset). Both teams "
         "learn. Metric: J_G = −Σ J_i (6.1) for the guardians, J_I for the intruders.",
         _guardians(0.9, n_intruders=3, intruders="agents", reward="payoff", eta=0.5),
         (Side(team="guardians", metric="J_G",
               baselines=("Static", "RandomSwarming:k_r=0.2", "VelocityAlignment"),
               opponent="BreakAway", opponents=INTRUDER_BASELINES),
          Side(team="intruders", metric="J_I", baselines=INTRUDER_BASELINES,
               opponent="VelocityAlignment",
               opponents=("Static", "RandomSwarming:k_r=0.2", "VelocityAlignment"))),
         episodes=300, quick_episodes=30, action_repeat=GUARDIAN_ACTION_REPEAT),
    Task("mating-swarm", 0, "mating",
         "The mating swarm of §3.4 (mozzie/mating_swarm-v0): one learning male among ten "
         "males, the other nine flying the Chapter 3 model (swarming, alignment and pursuit "
         "switching, Table 3.1), and one female crossing the swarm. The male that keeps a "
         "pursuit longer than T_dur = 2 s couples (Definition 3.1). Metric: p_couple, the "
         "learner couples within 30 s (a scripted male's fair share is about 1 in 10).",
         MatingModelConfig(n_learners=1),
         (Side(team="males", metric="p_couple",
               baselines=("Chapter3Male", "Chapter3Male:alignment=False")),),
         episodes=1000, quick_episodes=100, action_repeat=MATING_ACTION_REPEAT),
)

#: The tuned-baselines file of this process (read once, so that TASKS and tuned_entries agree).
_TUNED_FILE = tuned_baselines_file()
#: Every task by name (unversioned), with its tuned baselines.
TASKS: dict[str, Task] = {task.name: _with_tuned(task) for task in _SUITE}


def get_task(name: str) -> Task:
    """The task called ``name`` (``"pursuit-noisy"``) or with that id (``"pursuit-noisy-v1"``).

    A versioned id must match the suite's current version, so that a result is never quoted
    against a task that has changed.
    """
    if name in TASKS:
        return TASKS[name]
    match = re.fullmatch(r"(.+)-v(\d+)", str(name))
    if match and match.group(1) in TASKS:
        task = TASKS[match.group(1)]
        if int(match.group(2)) == task.version:
            return task
        if int(match.group(2)) < task.version:
            raise ValueError(
                f"task {name!r} is a stale version: this version of mozzie_envs has {task.id}. "
                f"{STALE_REASONS.get(task.version, '')}Results quoted for {name} are not "
                f"comparable with {task.id}; re-evaluate on {task.id}.")
        raise ValueError(f"task {name!r}: this version of mozzie_envs has {task.id}")
    raise ValueError(f"task={name!r} must be one of {sorted(TASKS)}")


__all__ = ["FAMILIES", "METRICS", "STALE_REASONS", "TUNED_BASELINES_ENV", "TUNED_BASELINES_FILE",
           "VALIDATION_OFFSET", "Side", "TASKS", "Task", "get_task", "tuned_baselines",
           "tuned_baselines_file", "tuned_entries"]
