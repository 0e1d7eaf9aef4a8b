"""The benchmark task suite: named, versioned environment configurations with their protocol.

A :class:`Task` fixes everything a published number depends on: the environment configuration,
which team learns, the evaluation protocol (episodes, the seed of episode 0, the metric and its
direction) and the scripted baselines it is compared with. Results quoted as
``<task id>: <metric> = x [lo, hi]`` are comparable across papers as long as the id (name and
version) matches; a change to anything a task fixes bumps its version (:data:`STALE_REASONS`
says what changed). The version a task superseded stays loadable by its id, with a
``DeprecationWarning`` naming the current one (:data:`SUPERSEDED`), so that published numbers
can be reproduced; older ids raise a stale-version error.

Usage::

    from mozzie_envs.tasks import TASKS, get_task
    task = get_task("guardians-gamma0.9")        # or "guardians-gamma0.9-v2"
    task.config, task.team, task.metric, task.episodes
    old = get_task("guardians-gamma0.9-v1")      # the superseded definition (DeprecationWarning)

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
import warnings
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
#: --write-task-baselines`` writes under its ``--out``; :mod:`mozzie_eval.benchmark.tune`).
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
    2: "v2 put the learners of the guardian tasks and of the game on the scripted strategies' "
       "terms: they decide every step (held for 0.1 s, velocity alignment's P_cap at Γ = 0.9 "
       "drops from 1.000 to 0.681, and a hold of 2 steps already costs the best tuned strategy "
       "of Γ = 0.5 and of the latency task more than 0.01); the latency tasks' observations end "
       "with the 17 commands in flight (without them the observation is not Markov); and the "
       "guardians' reward is the capture reward with the certificate shaping made "
       "potential-based, γΦ(s′) − Φ(s) with the learner's γ and potentials that vanish at the "
       "end of an episode (the encounter reward paid close passes that end without a capture, "
       "the station cost pulled the swarm back to O against an intercept: under v1's reward the "
       "learner's discounted return ranked the scripted strategies against P_cap with Kendall "
       "τ = 0.18–0.44, under v2's as under the capture reward alone, 0.67–0.90; docs/tasks.md). "
       "The dynamics and the metric are v1's: the scripted baselines score the same. ",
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
#: Version 1's learning reward of the guardians (the metric, P_cap, does not depend on it): 1 per
#: capture, 0.1 per first close encounter, a station-keeping cost of 0.1 (‖r‖/ρ_s)² per second,
#: without which PPO's first random swarms drifted away and never met an intruder, and the
#: capture-certificate shaping (Prop. 5.2's V) as Φ(s′) − Φ(s), a signal before any capture.
GUARDIAN_REWARD_V1 = {"capture_reward": 1.0, "encounter_reward": 0.1, "station_cost": 0.1,
                      "certificate_shaping": 1.0, "formation_shaping": 0.0,
                      "shaping_gamma": 1.0, "shaping_potential": "escape"}
#: Version 1's decision interval of learned guardians: every 5 steps (0.1 s at dt = 0.02 s; 10
#: steps at the latency task's dt = 0.01 s).
GUARDIAN_ACTION_REPEAT_V1 = 5
#: The learner's discount per environment step that the v2 shaping is built with (the shipped
#: PPO recipe's gamma, ``mozzie_train/hyperparams``; a learner with another γ sets
#: ``shaping_gamma`` to it, e.g. through its ``train_config``).
GUARDIAN_GAMMA = 0.99
#: The guardians' learning reward since v2: 1 per capture, and the capture-certificate shaping
#: as potential-based shaping γΦ(s′) − Φ(s) with the learner's γ and potentials that vanish at
#: the end of an episode (Ng et al. 1999), which leaves the learner's objective that of the
#: capture reward alone. No encounter reward (it paid close passes that end without a
#: capture) and no station cost (it pulled the swarm back to O against an intercept);
#: ``formation_shaping`` is available but off (docs/tasks.md measures each term).
GUARDIAN_REWARD = {"capture_reward": 1.0, "encounter_reward": 0.0, "station_cost": 0.0,
                   "certificate_shaping": 1.0, "formation_shaping": 0.0,
                   "shaping_gamma": GUARDIAN_GAMMA, "shaping_potential": "absorbing"}
#: Learned guardians decide every step since v2, as the scripted laws do. The largest hold that
#: costs the best mosquito-inspired strategy of a full-control task at most 0.01 P_cap is 1 step
#: at Γ = 0.5 and with latency, 3 at Γ = 0.9 (``python -m mozzie_eval.benchmark.decision_interval``,
#: docs/tasks.md); every guardian task and the game take 1: one interval keeps the tasks and
#: tracks comparable, and only a learner that decides every step gets the shaping exactly
#: potential-based (it is paid per step with the learner's γ).
GUARDIAN_ACTION_REPEAT = 1
#: The configuration fields that only the learner sees (its reward, and what its observation
#: adds to the scripted strategies'): tuned baselines of a version of a task that differs from
#: another only in these (and in the action repeat) hold for both (:func:`tuned_entries`).
LEARNER_FIELDS = ("capture_reward", "encounter_reward", "station_cost", "certificate_shaping",
                  "formation_shaping", "shaping_gamma", "shaping_potential",
                  "observe_in_flight")
#: Learned males decide every 5 steps too (0.1 s at dt = 0.02 s).
MATING_ACTION_REPEAT = 5


def _pursuit(**changes: Any) -> PursuitConfig:
    return PursuitConfig(**changes)


def _guardians(gamma: float, terms: dict[str, Any], **changes: Any) -> GuardiansConfig:
    return GuardiansConfig.from_nondimensional(gamma, GUARDIAN_ALPHA, 10, alert=True,
                                               **{**terms, **changes})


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

    The file maps task names to ``{"id": <task id>, "baselines": [{"spec": ...}, ...]}``. An
    entry tuned for another version of the task gives nothing (it solved another problem),
    unless the two versions differ only in what the learner sees (:func:`same_dynamics`: the
    scripted strategies then play the same episodes in both), as the guardian tasks' v1 and v2
    do: the shipped file keeps its v1 ids, and the v2 tasks read them.
    """
    path = _TUNED_FILE if path is None else Path(path)
    if not path.is_file():
        return ()
    name = task_id.rsplit("-v", 1)[0]
    entry = json.loads(path.read_text(encoding="utf-8")).get("tasks", {}).get(name)
    if not entry or not (entry.get("id") == task_id or same_dynamics(entry.get("id"), task_id)):
        return ()
    return tuple(entry["baselines"])


def _definition(task_id: Any) -> Task | None:
    """The suite's definition (current or superseded, without tuned baselines) of ``task_id``."""
    return next((t for t in _SUITE + _SUPERSEDED_SUITE if t.id == task_id), None)


def same_dynamics(a: Task | str | None, b: Task | str | None) -> bool:
    """Whether two tasks (or task ids of the suite, current or superseded) differ in nothing
    that the scripted baselines see: the same family, protocol and configuration apart from
    :data:`LEARNER_FIELDS` (the learner's reward and the entries its observation adds) and the
    learner's action repeat. A strategy tuned for one then plays the other's episodes exactly as
    it played its own, so its tuned spec holds for both (:func:`tuned_entries` reads it for
    either)."""
    a = _definition(a) if isinstance(a, str) else a
    b = _definition(b) if isinstance(b, str) else b
    if a is None or b is None or a.name != b.name or type(a.config) is not type(b.config):
        return False
    fields = [f for f in LEARNER_FIELDS if f in a.config.field_names()]
    config = dataclasses.replace(a.config, **{f: getattr(b.config, f) for f in fields})
    return (config == b.config and a.family == b.family and a.seed == b.seed
            and a.episodes == b.episodes
            and [s.team for s in a.sides] == [s.team for s in b.sides])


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


def _guardian_tasks(version: int) -> tuple[Task, ...]:
    """The guardian tasks (both tracks) and the payoff game as ``version`` defines them: 1, the
    superseded definitions (:data:`SUPERSEDED`), or 2, the current ones."""
    if version == 1:
        terms, repeat, markov, note = GUARDIAN_REWARD_V1, GUARDIAN_ACTION_REPEAT_V1, {}, ""
    else:
        terms, repeat = GUARDIAN_REWARD, GUARDIAN_ACTION_REPEAT
        markov = {"observe_in_flight": True}
        note = (" Learners decide every step; their reward is the capture reward with "
                "potential-based certificate shaping.")
    flight = ("" if version == 1 else " The observation ends with the 17 commands in flight "
              "(Markov).")

    def guardians(gamma: float, **changes: Any) -> GuardiansConfig:
        return _guardians(gamma, terms, **changes)

    # The latency tasks' dt is half the others': the same decision interval in seconds.
    return (
        Task("guardians-gamma0.9", version, "guardians",
             "Ten guardians (Table 5.1, α = 0.5) against one straight-line intruder at Γ = 0.9 "
             "(5.2), inside the region where one guardian cannot capture head-on (Prop. 5.1); "
             "alert channel on. Metric: P_cap." + note,
             guardians(0.9), _guardian_side(), episodes=1000,
             quick_episodes=100, action_repeat=repeat),
        Task("guardians-gamma0.5", version, "guardians",
             "As guardians-gamma0.9 at Γ = 0.5, far below the static limit, where the scripted "
             "strategies struggle (Figs. 5.9, 5.11): the same guardians against a faster "
             "intruder, v_T ≈ 4.02 m/s (§5.3.3). Metric: P_cap.",
             guardians(0.5), _guardian_side(), episodes=1000,
             quick_episodes=100, action_repeat=repeat),
        Task("guardians-latency", version, "guardians",
             "As guardians-gamma0.9 with the actuation latency τ = 0.17 s of §5.4.1 (Γ′ of (5.28) "
             "below Γ), at dt = 0.01 s so that the delay is 17 whole steps. Metric: P_cap."
             + flight,
             guardians(0.9, latency=0.17, dt=0.01, **markov), _guardian_side(), episodes=1000,
             quick_episodes=100, action_repeat=2 * repeat if version == 1 else repeat),
        Task("guardians-strategy-gamma0.9", version, "guardians",
             "guardians-gamma0.9 in the strategy track: the dissertation's switching (5.9) is the "
             "environment's (control=\"strategy\"), so the action is the swarming force and the "
             "alert bit, and a guardian that has recognised the intruder runs the pursuit law "
             "(5.5) at every step, as the scripted strategies do. Metric: P_cap.",
             guardians(0.9, control="strategy"), _guardian_side(), episodes=1000,
             quick_episodes=100, action_repeat=repeat),
        Task("guardians-strategy-gamma0.5", version, "guardians",
             "guardians-gamma0.5 in the strategy track (see guardians-strategy-gamma0.9). "
             "Metric: P_cap.",
             guardians(0.5, control="strategy"), _guardian_side(), episodes=1000,
             quick_episodes=100, action_repeat=repeat),
        Task("guardians-strategy-latency", version, "guardians",
             "guardians-latency in the strategy track (see guardians-strategy-gamma0.9): the "
             "pursuit law's commands go through the same 0.17 s latency. Metric: P_cap." + flight,
             guardians(0.9, latency=0.17, dt=0.01, control="strategy", **markov),
             _guardian_side(), episodes=1000, quick_episodes=100,
             action_repeat=2 * repeat if version == 1 else repeat),
        Task("guardians-vs-intruders", version, "game",
             "The payoff game of §6.2.3: ten guardians against three learning intruders (Γ = 0.9, "
             "α = 0.5, random arrivals), η = 0.5, τ = ∞ (the 'intermediate' preset). Both teams "
             "learn. Metric: J_G = −Σ J_i (6.1) for the guardians, J_I for the intruders."
             + ("" if version == 1 else " Learners decide every step."),
             guardians(0.9, n_intruders=3, intruders="agents", reward="payoff", eta=0.5),
             (Side(team="guardians", metric="J_G",
                   baselines=("Static", "RandomSwarming:k_r=0.2", "VelocityAlignment"),
                   opponent="BreakAway", opponents=INTRUDER_BASELINES),
              Side(team="intruders", metric="J_I", baselines=INTRUDER_BASELINES,
                   opponent="VelocityAlignment",
                   opponents=("Static", "RandomSwarming:k_r=0.2", "VelocityAlignment"))),
             episodes=300, quick_episodes=30, action_repeat=repeat),
    )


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
    *_guardian_tasks(2),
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

#: The definitions that the current versions superseded: the guardian tasks and the game of v1.
_SUPERSEDED_SUITE = _guardian_tasks(1)

#: The tuned-baselines file of this process (read once, so that TASKS and tuned_entries agree).
_TUNED_FILE = tuned_baselines_file()
#: Every task by name (unversioned), with its tuned baselines.
TASKS: dict[str, Task] = {task.name: _with_tuned(task) for task in _SUITE}
#: The superseded definitions by id (``guardians-gamma0.9-v1``), with their tuned baselines:
#: :func:`get_task` returns them for their ids, with a DeprecationWarning naming the current
#: version, so that results quoted for them can be reproduced.
SUPERSEDED: dict[str, Task] = {task.id: _with_tuned(task) for task in _SUPERSEDED_SUITE}


def get_task(name: str) -> Task:
    """The task called ``name`` (``"pursuit-noisy"``) or with that id (``"pursuit-noisy-v1"``).

    A versioned id names the suite's current version, or a superseded one kept in
    :data:`SUPERSEDED` (returned with a ``DeprecationWarning`` naming the current version:
    results quoted for it are not comparable with the current task's); an older version raises
    a stale-version error, so that a result is never quoted against a task that has changed.
    """
    if name in TASKS:
        return TASKS[name]
    match = re.fullmatch(r"(.+)-v(\d+)", str(name))
    if match and match.group(1) in TASKS:
        task, version = TASKS[match.group(1)], int(match.group(2))
        if version == task.version:
            return task
        reasons = "".join(STALE_REASONS.get(v, "") for v in range(version + 1, task.version + 1))
        old = SUPERSEDED.get(f"{task.name}-v{version}")
        if old is not None:
            warnings.warn(f"task {name!r} is superseded by {task.id}: {reasons}Results quoted for "
                          f"{old.id} are not comparable with {task.id}.", DeprecationWarning,
                          stacklevel=2)
            return old
        if version < task.version:
            raise ValueError(
                f"task {name!r} is a stale version: this version of mozzie_envs has {task.id}. "
                f"{reasons}Results quoted for {name} are not comparable with {task.id}; "
                f"re-evaluate on {task.id}.")
        raise ValueError(f"task {name!r}: this version of mozzie_envs has {task.id}")
    raise ValueError(f"task={name!r} must be one of {sorted(TASKS)}")


__all__ = ["FAMILIES", "METRICS", "STALE_REASONS", "SUPERSEDED", "TUNED_BASELINES_ENV",
           "TUNED_BASELINES_FILE", "VALIDATION_OFFSET", "Side", "TASKS", "Task", "get_task",
           "same_dynamics", "tuned_baselines", "tuned_baselines_file", "tuned_entries"]
