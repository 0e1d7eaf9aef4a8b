"""A model-based reference guardian: the orbiting formation plus a planned intercept.

Not a strategy of the dissertation: a yardstick of what the guardians' own observations allow,
beside the bio-inspired strategies (the ceilings of ``mozzie-ceiling`` bound it from above).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mozzie_baselines.guardians import intercept
from mozzie_baselines.guardians.orbits import Orbiting
from mozzie_envs import analysis
from mozzie_envs.core import kernels
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.core.validation import require_range
from mozzie_envs.guardians import pursuit
from mozzie_envs.guardians.layout import PERCEIVED_INTRUDER

#: The planner's solver settings: it needs a plan below its level, not a certified optimum,
#: so fewer continuation stages and Newton steps than the ceilings' (the plan is checked).
FAST = {"steps": 8, "continuation": (1e-3, 1e-5)}


def leave_time(pos: np.ndarray, vel: np.ndarray, distance: float) -> np.ndarray:
    """Time (s) until a straight-flying intruder at ``pos`` with ``vel`` (relative to O) is
    beyond ``distance`` from O on its way out (when the environment books it gone, §5.1.2)."""
    # |p + v t| = D: the larger root of |v|² t² + 2 p·v t + |p|² − D² = 0.
    a = np.einsum("...d,...d->...", vel, vel)
    b = np.einsum("...d,...d->...", pos, vel)
    c = np.einsum("...d,...d->...", pos, pos) - distance**2
    root = np.sqrt(np.maximum(b * b - a * c, 0.0))
    return np.maximum((-b + root) / np.maximum(a, 1e-12), 0.0)


class Planner(Orbiting):
    """The orbiting formation (5.10), and on its own sight of an intruder an exactly planned
    intercept.

    Until a guardian perceives an intruder (within ρ_s, A2; recognised or not) it flies the
    orbiting formation of :class:`Orbiting` (same parameters). At its first sight it plans, from
    the relative state in its observation, the commands that bring the capture certificate of
    Prop. 5.2 below a level at the earliest step: the convex problem of
    :mod:`mozzie_baselines.guardians.intercept` (the exact discrete dynamics (A1), ‖u‖ ≤ ū_P
    (5.19)), for horizons up to the intruder's leaving (it flies straight, §5.1.2). The level
    is ``margin``·ρ_p², so that at the plan's end the intruder is within ρ_p (the lock of A3)
    and the certificate below ½ρ_s²: the environment books the capture then (§5.3.3). Where
    that cannot be reached in time it plans for ``margin``·ρ_s² instead and finishes with the
    pursuit law (5.5), which keeps the certificate below its level (Prop. 5.2); where neither,
    it pursues as the dissertation's switching (5.9) does. With an actuation latency of d steps
    (§5.4.1) it plans from the state its d commands in flight lead to (read from the observation
    with ``observe_in_flight``, else from its own memory of what it sent). The alert bit is
    raised while it tracks an intruder.

    ``margin`` ∈ (0, 1]: the fraction of the level planned for (float32 observations and the
    plan's tolerance stay inside it); ``max_horizon``: the longest plan (s); ``retry_interval``
    (s): how often a guardian that found no plan tries again; ``replan_interval`` (s, 0: never):
    how often a guardian following a plan plans again from what it now sees, which makes the
    plan a feedback law (a teacher whose label in a state it did not lead to is still right);
    ``abandon_after`` (s, 0: never): how long a guardian following a plan may go without seeing
    an intruder before it drops the plan and rejoins the formation. Where several intruders come
    (the game of §6.2.3), one captured by another guardian leaves the game and so vanishes from
    sight, and the rest of its plan would carry the guardian away from O. ``chasers`` (0: all):
    how many guardians go for an intruder: one plans its intercept only while fewer than
    ``chasers`` of the guardians it sees are nearer that intruder than it is, so that the rest
    keep the formation for the intruders still to come. ``outgoing``: whether it goes for an
    intruder flying away from O (p·v > 0: past O, intruded or not); False leaves those to the
    guardians that have them locked, where a capture after the intrusion is worth less than
    the formation kept for the next intruder (Fig. 6.1: V_int − η against −η).
    """

    def __init__(self, *, margin: float = 0.9, max_horizon: float = 8.0,
                 retry_interval: float = 0.2, replan_interval: float = 0.0,
                 abandon_after: float = 0.0, chasers: int = 0, outgoing: bool = True,
                 **orbit):
        super().__init__(**orbit)
        self.outgoing = bool(outgoing)
        self.chasers = int(require_range("chasers", chasers, 0, 10_000))
        self.abandon_after = require_range("abandon_after", abandon_after, 0.0, 60.0)
        self.retry_interval = require_range("retry_interval", retry_interval, 1e-3, 60.0)
        self.replan_interval = require_range("replan_interval", replan_interval, 0.0, 60.0)
        self.margin = require_range("margin", margin, 1e-3, 1.0)
        self.max_horizon = require_range("max_horizon", max_horizon, 0.02, 60.0)

    def _on_bind(self, config):
        super()._on_bind(config)
        self.delay = int(config.delay)
        self.observed_flight = int(config.in_flight_steps) == self.delay and self.delay > 0
        self.plan_steps = max(1, int(math.floor(self.max_horizon / self.dt)))
        self.retry = max(1, int(round(self.retry_interval / self.dt)))
        self.replan = (max(1, int(round(self.replan_interval / self.dt)))
                       if self.replan_interval > 0 else 0)
        self.abandon = (max(1, int(round(self.abandon_after / self.dt)))
                        if self.abandon_after > 0 else 0)
        gain = float(config.certificate_gain)
        # (weight c′, level) of f = ‖r‖² + ‖v‖²/c′ < level: first the ellipse ‖r‖²/ρ_p² +
        # ‖v‖²/(cρ_s²) < 1, inside both the lock's disc ‖r‖ < ρ_p (A3) and the certificate's
        # ‖r‖² + ‖v‖²/c < ρ_s² (so the capture is booked at the plan's end); else the
        # certificate's level alone, which (5.5) then holds while it closes in.
        self.levels = ((gain * (self.rho_s / self.rho_p) ** 2, self.margin * self.rho_p**2),
                       (gain, self.margin * self.rho_s**2))
        self.distance = float(config.intruder_distance)

    def _new_memory(self, view):
        lead = view.own_pos.shape[:-1]
        # Full width from the start: a restarted row's fresh memory must have every row's shape.
        return {"plan": np.zeros(lead + (self.plan_steps, 2)), "step": np.zeros(lead, np.int64),
                "length": np.zeros(lead, np.int64), "planned": np.zeros(lead, bool),
                "final": np.zeros(lead, bool), "since": np.zeros(lead, np.int64),
                "unseen": np.zeros(lead, np.int64),
                "sent": np.zeros(lead + (self.delay, 2)), "head": 0}

    def command(self, obs):
        view = self._view(obs)
        memory = self._memory
        acc = saturate_norm(self._swarm(view, memory), self.accel_limit)
        targets = (view.intruder > 0.5 * PERCEIVED_INTRUDER) & (view.mask > 0.5)
        if not self.outgoing:  # intruders flying away from O are left alone
            away = np.einsum("...kd,...kd->...k", view.own_pos[..., None, :] + view.rel_pos,
                             view.own_vel[..., None, :] + view.rel_vel)
            targets &= away <= 0
        seen, r_rel, v_rel = kernels.nearest_flagged(view.rel_pos, view.rel_vel, targets)
        if self.chasers:  # only the nearest few go; the others keep the formation
            seen = seen & self._among_nearest(view, r_rel)
        # Plan at first sight; plan again for the lock where a plan ended short of it (the
        # ρ_s level), and every ``retry`` seconds where no plan reached a level yet.
        short = (seen & memory["planned"] & (memory["step"] >= memory["length"])
                 & (memory["length"] > 0) & ~memory["final"])
        retry = seen & memory["planned"] & (memory["length"] == 0) & (memory["since"]
                                                                     >= self.retry)
        new = seen & ~memory["planned"] | short | retry
        if self.replan:
            new |= (seen & memory["planned"] & (memory["step"] < memory["length"])
                    & (memory["since"] >= self.replan))
        if new.any():
            self._plan(memory, new, view, r_rel, v_rel, lock_only=short)
        memory["since"] = memory["since"] + 1
        memory["unseen"] = np.where(seen, 0, memory["unseen"] + 1)
        if self.abandon:  # out of sight too long (e.g. captured by another): drop the plan
            memory["length"] = np.where(memory["unseen"] >= self.abandon, 0, memory["length"])
        following = memory["step"] < memory["length"]
        if following.any():
            idx = np.minimum(memory["step"], self.plan_steps - 1)
            planned = np.take_along_axis(memory["plan"], idx[..., None, None], axis=-2)[..., 0, :]
            acc = np.where(following[..., None], planned, acc)
            memory["step"] = memory["step"] + following
        # Past its plan, a guardian pursues what it sees with (5.5) (it keeps the certificate
        # below its level, Prop. 5.2, until the lock of A3 books the capture); without a plan,
        # one that has the intruder locked pursues it, as the switching (5.9) does.
        locked, r_lock, v_lock = pursuit.nearest_recognised(view)
        done = seen & (memory["length"] > 0) & ~following
        r_lock = np.where(done[..., None], r_rel, r_lock)
        v_lock = np.where(done[..., None], v_rel, v_lock)
        chase = (locked | done) & ~following
        if chase.any():
            acc[chase] = analysis.pursuit_force(r_lock[chase], v_lock[chase], self.c,
                                                self.b, self.accel_limit)
        memory["planned"] &= seen | following  # out of sight and past its plan: plan anew
        self._remember(memory, acc)
        return acc, seen | locked

    def _among_nearest(self, view, r_rel) -> np.ndarray:
        """Whether fewer than ``chasers`` of the guardians a guardian sees are nearer the
        intruder at ``r_rel`` (relative to it) than it is; a guardian within ρ_p of another
        intruder it sees is busy with that one and not counted."""
        neighbours = view.swarm_mates
        intruders = (view.intruder > 0.5 * PERCEIVED_INTRUDER) & (view.mask > 0.5)
        other = intruders & (np.linalg.norm(view.rel_pos - r_rel[..., None, :], axis=-1) > 1e-6)
        gap = np.linalg.norm(view.rel_pos[..., :, None, :] - view.rel_pos[..., None, :, :],
                             axis=-1)  # (..., K guardians, K intruders)
        neighbours = neighbours & ~((gap < self.rho_p) & other[..., None, :]).any(axis=-1)
        theirs = np.linalg.norm(view.rel_pos - r_rel[..., None, :], axis=-1)
        nearer = neighbours & (theirs < np.linalg.norm(r_rel, axis=-1)[..., None])
        return nearer.sum(axis=-1) < self.chasers

    # ------------------------------------------------------------------------------ planning
    def commands_in_flight(self, view, memory) -> np.ndarray:
        """(…, d, 2) the accelerations commanded but not yet applied, in the order they act."""
        if self.delay == 0:
            return np.zeros(view.own_pos.shape[:-1] + (0, 2))
        if self.observed_flight:
            return np.asarray(view.in_flight, float) * self.accel_limit
        return np.roll(memory["sent"], -memory["head"], axis=-2)

    def _remember(self, memory, acc) -> None:
        if self.delay:
            memory["sent"][..., memory["head"], :] = acc
            memory["head"] = (memory["head"] + 1) % self.delay

    def _plan(self, memory, new, view, r_rel, v_rel, lock_only) -> None:
        """Plan the intercepts of the guardians in ``new`` (a mask of the leading shape); those
        in ``lock_only`` for the lock's level only."""
        flight = self.commands_in_flight(view, memory)[new]
        r0, v0 = intercept.predict(r_rel[new], v_rel[new], flight, self.dt)
        intruder_pos = (view.own_pos + r_rel)[new] + self.delay * self.dt * (view.own_vel
                                                                              + v_rel)[new]
        intruder_vel = (view.own_vel + v_rel)[new]
        window = np.floor(leave_time(intruder_pos, intruder_vel, self.distance) / self.dt)
        window = np.clip(window.astype(np.int64), 1, self.plan_steps)
        commands = np.zeros((len(r0), self.plan_steps, 2))
        length = np.zeros(len(r0), np.int64)
        final = np.zeros(len(r0), bool)
        todo = np.ones(len(r0), bool)
        for stage, (weight, level) in enumerate(self.levels):
            rows = np.flatnonzero(todo & ~(lock_only[new] & (stage > 0)))
            if rows.size == 0:
                break
            k, plan = earliest_horizon(r0[rows], v0[rows], window[rows], level, self.dt,
                                       weight, self.accel_limit)
            ok = k > 0
            commands[rows[ok], :plan.shape[1]] = plan[ok]
            length[rows[ok]] = k[ok]
            final[rows[ok]] = stage == 0
            todo[rows[ok]] = False
        # A retry that found nothing keeps the plan it had (it is past its end: (5.5) pursues).
        keep = lock_only[new] & (length == 0)
        length = np.where(keep, memory["length"][new], length)
        final = np.where(keep, memory["final"][new], final)
        memory["plan"][new] = np.where(keep[:, None, None], memory["plan"][new], commands)
        memory["step"][new] = np.where(keep, memory["step"][new], 0)
        memory["length"][new], memory["final"][new] = length, final
        memory["since"][new] = 0
        memory["planned"] |= new

    def __repr__(self) -> str:
        return f"Planner(margin={self.margin:g})"


def earliest_horizon(r: np.ndarray, v: np.ndarray, window: np.ndarray, level: float,
                     dt: float, c: float, u_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The earliest horizon K ≤ ``window`` (P,) at which f_K = ‖r_K‖² + ‖v_K‖²/c < ``level``
    is reachable, and its commands (P, max K, 2); K = 0 where it is not reachable in the window.

    Bisection on K: once the certificate is below its level the pursuit law keeps it there
    (Prop. 5.2), so reachability is (to the discretisation) monotone in K; the answer is checked
    at the K returned, so a plan is always one that reaches the level.
    """
    window = np.asarray(window, np.int64)
    width = int(window.max(initial=1))
    solve = functools.partial(intercept.solve, dt=dt, c=c, u_max=u_max, level=level,
                              width=width, **FAST)
    reach = solve(r, v, window)
    lo = np.zeros(len(r), np.int64)  # not reachable at lo (or lo = 0)
    hi = np.where(reach.upper < level, window, 0)  # reachable at hi
    while True:
        open_ = (hi - lo > 1) & (hi > 0)
        if not open_.any():
            break
        mid = (lo + hi) // 2
        rows = np.flatnonzero(open_)
        sol = solve(r[rows], v[rows], mid[rows])
        yes = sol.upper < level
        hi[rows[yes]], lo[rows[~yes]] = mid[rows[yes]], mid[rows[~yes]]
    final = solve(r, v, hi)
    found = (hi > 0) & (final.upper < level)
    return np.where(found, hi, 0), final.commands
