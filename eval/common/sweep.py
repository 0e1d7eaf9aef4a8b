"""Probability of target capture P_cap of a guardian strategy, estimated from batched trials.

:func:`capture_probability` runs ``trials`` independent episodes of one configuration with one
scripted (or learned) guardian policy and counts, per episode (§5.3.1, §5.3.3):

- P_cap: some intruder was captured (for N_T = 1, the intruder);
- P_enctr: some intruder came within ρ_p of a guardian (a close encounter);
- P_align: at its first close encounter, some intruder's relative speed was ≤ v0 of (5.6), the
  sufficient condition of Prop. 5.2 (the ``aligned`` record of the environment), reported both as
  a fraction of all trials and as a fraction of the trials with an encounter;

each with a 95 % Wilson score interval, plus the mean capture time.

Trials are split into chunks of ``chunk`` episodes; each chunk is one ``GuardiansBatch`` stepped
in time (no Python loop over environments or agents) until every episode of the chunk is done.
Chunk c holds trials ``c·chunk … c·chunk + chunk − 1``; its batch is reset with ``seed + c·chunk``
(so trial t's environment has seed ``seed + t``), and its own copy of the policy is bound to the
configuration and reset with a seed derived from ``(seed, c)``. A chunk's outcome therefore depends
only on ``(config, policy, seed, chunk, c)``, and chunks may run in any order on any number of
worker processes: the result is the same for every ``workers``.
"""

from __future__ import annotations

import concurrent.futures
import copy
import ctypes
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.config import GuardiansConfig

#: Two-sided 95 % normal quantile, Φ⁻¹(0.975).
Z_95 = 1.959963984540054

#: Per-trial outcomes a chunk returns, each (trials,).
OUTCOMES = ("captured", "encounter", "aligned", "capture_time", "encounter_time",
            "encounter_speed", "steps")


# ------------------------------------------------------------------------------------ intervals
def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default).

    Unlike the normal (Wald) interval it stays inside [0, 1] and is not degenerate at 0 or n
    successes, which matters here: P_cap is often exactly 0 or 1 (Fig. 5.11). With no trials the
    interval is the uninformative (0, 1).
    """
    if trials < 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials, got successes={successes}, "
                         f"trials={trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    z2n = z * z / trials
    centre = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * math.sqrt(p * (1 - p) / trials + z2n / (4 * trials))
    # At 0 or n successes one endpoint is exactly 0 or 1; keep it exact rather than 1 − 1e-16.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class Proportion:
    """k successes of n trials, with the estimate and its 95 % Wilson interval."""

    successes: int
    trials: int
    estimate: float
    ci: tuple[float, float]

    @classmethod
    def of(cls, successes: int, trials: int) -> Proportion:
        est = successes / trials if trials else math.nan
        return cls(int(successes), int(trials), est, wilson_interval(int(successes), int(trials)))


# --------------------------------------------------------------------------------------- result
@dataclass
class CaptureResult:
    """What :func:`capture_probability` returns.

    ``p_cap``, ``p_enctr``, ``p_align`` are over all trials; ``p_align_given_enctr`` over the
    trials with a close encounter. Times are seconds from the episode start (the intruder reaches
    O at ``warmup`` … ``warmup + arrival_spread``); ``mean_capture_delay`` is capture time minus
    first-encounter time, over captured trials. ``outcomes`` holds the per-trial arrays
    (:data:`OUTCOMES`), in trial order. ``seconds`` is wall-clock time and is the only field that
    differs between identical runs.
    """

    trials: int
    p_cap: Proportion
    p_enctr: Proportion
    p_align: Proportion
    p_align_given_enctr: Proportion
    mean_capture_time: float
    mean_capture_delay: float
    env_steps: int
    seed: int
    chunk: int
    workers: int
    seconds: float
    outcomes: dict[str, np.ndarray] = field(repr=False)

    def to_dict(self, outcomes: bool = False) -> dict[str, Any]:
        """JSON-friendly summary (per-trial arrays only with ``outcomes=True``)."""
        out = asdict(self)
        out.pop("outcomes")
        if outcomes:
            out["outcomes"] = {k: v.tolist() for k, v in self.outcomes.items()}
        return out


# ---------------------------------------------------------------------------------------- chunks
def chunk_policy_seed(seed: int, chunk_index: int) -> int:
    """The policy seed of chunk c: a 32-bit word from SeedSequence([seed, c]).

    Deriving it (instead of seed + c) keeps the policy's streams unrelated to the environments'
    seeds ``seed + t`` and to other chunks.
    """
    return int(np.random.SeedSequence([int(seed), int(chunk_index)]).generate_state(1)[0])


def play_chunk(config: GuardiansConfig, policy: Any, seed: int, chunk: int, index: int,
               size: int, intruder_policy: Any = None, observe: Any = None
               ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Play episodes ``index·chunk … index·chunk + size − 1`` of ``config`` in one batch.

    Environments are seeded ``seed + index·chunk + b`` and the policy copy
    ``chunk_policy_seed(seed, index)``, so results do not depend on how chunks are spread over
    workers. With learning intruders (``intruders="agents"``) ``intruder_policy`` flies them
    (intruder observations (B, N_T, D) → actions (B, N_T, 2)); it is copied, bound and reset
    like ``policy``. Each environment's records (``batch.metrics()``, (size, N_T)) are read at
    the step where it is first done; the batch keeps stepping the others until all are done. (The
    environment stops booking an intruder once it is captured or gone, so the records would not
    change later either; freezing them makes the result independent of that.) Returns the
    records, the steps and whether each episode was truncated. ``observe(batch, playing)``, if
    given, is called after every step with the mask of the episodes that were still being played
    (e.g. to sample the state, as :mod:`mozzie_eval.figures.swarm_behaviour` does).
    """
    if (intruder_policy is None) != (config.intruders != "agents"):
        raise ValueError(f"intruder_policy={intruder_policy!r}: needed exactly when "
                         f"intruders='agents' (the config has intruders={config.intruders!r})")
    batch = GuardiansBatch(config, size)
    obs = batch.reset(seed=seed + index * chunk)
    pol = prepare_policy(policy, config, chunk_policy_seed(seed, index))
    intruders = (None if intruder_policy is None else
                 prepare_policy(intruder_policy, config, chunk_policy_seed(seed + 1, index)))
    done = np.zeros(size, bool)
    truncated = np.zeros(size, bool)
    steps = np.zeros(size, np.int64)
    frozen = {name: values.copy() for name, values in batch.metrics().items()}
    while not done.all():
        res = batch.step(pol(obs), None if intruders is None
                         else intruders(batch.intruder_observations()))
        obs = res.obs
        if observe is not None:
            observe(batch, ~done)
        newly = (res.terminated | res.truncated) & ~done
        if newly.any():
            metrics = batch.metrics()
            for name, values in metrics.items():
                frozen[name][newly] = values[newly]
            steps[newly] = batch.steps[newly]
            truncated[newly] = res.truncated[newly]
            done |= newly
    return frozen, steps, truncated


def prepare_policy(policy: Any, config: GuardiansConfig, seed: int) -> Any:
    """A private copy of ``policy``, bound to ``config`` and reset with ``seed`` where it can be
    (the caller's policy is never mutated: inline runs share it)."""
    pol = copy.deepcopy(policy)
    if hasattr(pol, "bind"):
        pol = pol.bind(config) or pol
    if hasattr(pol, "reset"):
        pol.reset(seed=seed)
    return pol


def run_chunk(config: GuardiansConfig, policy: Any, seed: int, chunk: int, index: int,
              size: int) -> dict[str, np.ndarray]:
    """Run trials ``index·chunk … index·chunk + size − 1`` (see :func:`play_chunk`); returns
    :data:`OUTCOMES`."""
    frozen, steps, _ = play_chunk(config, policy, seed, chunk, index, size)
    return summarise_episodes(frozen, steps)


def summarise_episodes(metrics: dict[str, np.ndarray], steps: np.ndarray) -> dict[str, np.ndarray]:
    """Per-episode outcomes from per-intruder records (B, N_T): "any intruder" for the flags,
    the first capture/encounter for the times, the first encounter's relative speed."""
    captured = metrics["captured"].any(axis=1)
    first_encounter = np.argmin(np.where(metrics["encounter"], metrics["encounter_time"], np.inf),
                                axis=1)[:, None]
    with warnings.catch_warnings():  # all-NaN rows: the trials without capture or encounter
        warnings.simplefilter("ignore", RuntimeWarning)
        capture_time = np.where(captured, np.nanmin(np.where(metrics["captured"],
                                                             metrics["capture_time"], np.nan),
                                                    axis=1), np.nan)
        encounter_time = np.nanmin(metrics["encounter_time"], axis=1)
    speed = np.take_along_axis(metrics["encounter_speed"], first_encounter, axis=1)[:, 0]
    return {
        "captured": captured,
        "encounter": metrics["encounter"].any(axis=1),
        "aligned": metrics["aligned"].any(axis=1),
        "capture_time": capture_time,
        "encounter_time": encounter_time,
        "encounter_speed": speed,
        "steps": steps.astype(np.int64),
    }


def _run_chunk_star(args: tuple) -> dict[str, np.ndarray]:
    """Top-level (picklable) entry point for worker processes."""
    return run_chunk(*args)


#: ``PR_SET_PDEATHSIG`` of Linux's ``prctl`` (<linux/prctl.h>): a signal on the parent's death.
_PR_SET_PDEATHSIG = 1
#: Seconds between a worker's checks that its parent lives, where prctl is not available.
PARENT_POLL = 0.5


def _die_with_parent(parent: int) -> None:
    """Worker initializer: end this worker when ``parent`` (the pool's owner) dies, even by
    ``kill -9``, which gives the parent no chance to stop its pool.

    On Linux the kernel sends the worker SIGKILL (``prctl(PR_SET_PDEATHSIG)``; it fires when the
    thread that started the worker ends, and :func:`make_executor`'s pools are started and used
    by the thread that made them). Elsewhere a daemon thread polls ``os.getppid()``: the worker
    is re-parented once its parent is gone.
    """
    armed = False
    if sys.platform.startswith("linux"):
        try:
            armed = ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG,
                                                            signal.SIGKILL) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent,), name="watch-parent",
                         daemon=True).start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)


def make_executor(workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A process pool for :func:`capture_probability`; reuse it across calls to avoid start-up.

    'fork' is used where available (fast, no re-import); elsewhere 'spawn', which works because
    the worker function is top-level and the configuration and policies pickle. The workers die
    with this process, however it ends (:func:`_die_with_parent`), so that an interrupted sweep
    leaves no orphans computing on.
    """
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                                  initializer=_die_with_parent,
                                                  initargs=(os.getpid(),))


def default_workers() -> int:
    """The usable cores of this process."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


# ---------------------------------------------------------------------------------------- public
def capture_probability(config: GuardiansConfig, policy: Any, trials: int, seed: int = 0,
                        workers: int = 1, chunk: int = 100,
                        executor: concurrent.futures.Executor | None = None,
                        progress: Callable[[int, int], None] | None = None) -> CaptureResult:
    """Estimate P_cap (and P_enctr, P_align) of ``policy`` over ``trials`` episodes of ``config``.

    ``policy`` follows the baselines' interface: ``bind(config)`` (optional), ``reset(seed=...)``
    (optional) and ``policy(obs (B, N_P, D)) -> actions (B, N_P, A)``. It is deep-copied for each
    chunk. ``workers`` > 1 spreads chunks over that many processes (or over ``executor`` if given,
    e.g. one pool reused for a whole sweep); ``workers=1`` without an executor runs inline.
    ``progress(done_chunks, total_chunks)`` is called as chunks finish. The result does not depend
    on ``workers`` or ``executor``.
    """
    if not isinstance(trials, (int, np.integer)) or trials < 1:
        raise ValueError(f"trials={trials!r} must be an integer >= 1")
    if not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk={chunk!r} must be an integer >= 1")
    if not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers={workers!r} must be an integer >= 1")
    start = time.perf_counter()
    n_chunks = -(-int(trials) // int(chunk))
    jobs = [(config, policy, int(seed), int(chunk), c, min(chunk, trials - c * chunk))
            for c in range(n_chunks)]
    parts: list[dict[str, np.ndarray] | None] = [None] * n_chunks
    if executor is None and (workers == 1 or n_chunks == 1):
        for c, job in enumerate(jobs):
            parts[c] = _run_chunk_star(job)
            if progress:
                progress(c + 1, n_chunks)
    else:
        own = executor is None
        pool = make_executor(min(workers, n_chunks)) if own else executor
        try:
            futures = {pool.submit(_run_chunk_star, job): c for c, job in enumerate(jobs)}
            for finished, future in enumerate(concurrent.futures.as_completed(futures), 1):
                parts[futures[future]] = future.result()
                if progress:
                    progress(finished, n_chunks)
        finally:
            if own:
                pool.shutdown()
    outcomes = {name: np.concatenate([p[name] for p in parts]) for name in OUTCOMES}
    return summarise(outcomes, seed=int(seed), chunk=int(chunk), workers=int(workers),
                     seconds=time.perf_counter() - start)


def summarise(outcomes: dict[str, np.ndarray], seed: int, chunk: int, workers: int,
              seconds: float) -> CaptureResult:
    """Counts, proportions with Wilson intervals, and mean times from per-trial outcomes."""
    n = int(outcomes["captured"].size)
    captured, encounter = outcomes["captured"], outcomes["encounter"]
    aligned = outcomes["aligned"]
    n_enc = int(encounter.sum())
    delay = outcomes["capture_time"] - outcomes["encounter_time"]
    return CaptureResult(
        trials=n,
        p_cap=Proportion.of(int(captured.sum()), n),
        p_enctr=Proportion.of(n_enc, n),
        p_align=Proportion.of(int(aligned.sum()), n),
        p_align_given_enctr=Proportion.of(int((aligned & encounter).sum()), n_enc),
        mean_capture_time=_mean(outcomes["capture_time"][captured]),
        mean_capture_delay=_mean(delay[captured]),
        env_steps=int(outcomes["steps"].sum()),
        seed=seed, chunk=chunk, workers=workers, seconds=seconds, outcomes=outcomes)


def _mean(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else math.nan
