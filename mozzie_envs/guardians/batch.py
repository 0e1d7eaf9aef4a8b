"""The batched guardians task: B environments of N_P guardians and N_T intruders in arrays.

Particles are stored guardians first: ``pos``/``vel`` are (B, N_P + N_T, 2). The faces add names
and spaces; this module holds all the physics, sensing, alert channel and bookkeeping once.

One step k → k+1 (time t = k·dt):
1. each guardian's action is clipped to [−1, 1], its acceleration part scaled by ū_P and
   saturated to ‖a‖ ≤ ū_P keeping direction (5.19); it enters the latency buffer and the one
   commanded d steps ago is applied, plus the guardian's constant bias (§5.4.2);
2. alert bits (if the channel is on) are sent over the links that exist now: range, directional
   cones (5.29)–(5.30) read as in MODEL.md, random drops; they arrive ``alert_delay`` steps later
   (0: in the next observation);
3. guardians are integrated exactly (zero-order hold); intruders move on their straight lines;
4. perception (A2, A3), locks, close encounters, capture and departures are booked on the new
   state, and the observations are built.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mozzie_envs.core.dynamics import integrate_zoh, saturate_norm
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.core.streams import ChunkedStream
from mozzie_envs.core.vectors import unit
from mozzie_envs.guardians import intruders, layout
from mozzie_envs.guardians.config import GuardiansConfig

#: Per-intruder episode records, each (B, N_T): see :meth:`GuardiansBatch.metrics`.
METRICS = ("captured", "capture_time", "capturer", "gone", "encounter", "encounter_time",
           "encounter_speed", "encounters", "aligned")


@dataclass
class StepResult:
    """Arrays returned by a batched step."""

    obs: np.ndarray  # (B, N_P, obs_size)
    reward: np.ndarray  # (B,) shared by the guardians
    terminated: np.ndarray  # (B,) bool
    truncated: np.ndarray  # (B,) bool


class GuardiansBatch:
    """B guardian-swarm environments stepped in array operations."""

    def __init__(self, config: GuardiansConfig, num_envs: int):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} must be an integer >= 1")
        self.config = cfg = config
        self.num_envs = B = int(num_envs)
        self.n_guardians = NP = cfg.n_guardians
        self.n_intruders = NT = cfg.n_intruders
        N = NP + NT
        self.obs_size = layout.observation_size(cfg.k_neighbors)
        self.act_size = layout.action_size(cfg.alert)
        self.pos = np.zeros((B, N, 2))
        self.vel = np.zeros((B, N, 2))
        self.steps = np.zeros(B, dtype=np.int64)
        self.bias = np.zeros((B, NP, 2))
        self.intruder_start = np.zeros((B, NT, 2))
        self.intruder_velocity = np.zeros((B, NT, 2))
        self.appear_time = np.zeros((B, NT))
        self.arrival_time = np.zeros((B, NT))
        self.azimuth = np.zeros((B, NT))
        self.lock = np.zeros((B, NP, NT), bool)  # guardian i has intruder j recognised (A3)
        self.alert_sent = np.zeros((B, NP), bool)
        self.received = np.zeros((B, NP, NP), bool)  # [sender, receiver] bits arriving now
        self._hold_since = np.full((B, NP, NT), np.nan)
        self._met = np.zeros((B, NP, NT), bool)  # guardian i has had its close encounter with j
        self._records = {name: np.zeros((B, NT)) for name in METRICS}
        self._latency = LatencyBuffer(cfg.delay, (B, NP, 2))
        self._alert_queue = np.zeros((cfg.alert_delay, B, NP, NP), bool)
        self._alert_head = 0
        self._drops = (ChunkedStream(B, (NP, NP), "uniform")
                       if cfg.alert and cfg.alert_drop > 0 else None)
        self._init_rng: list[np.random.Generator | None] = [None] * B
        self._not_self = ~np.eye(NP, N, dtype=bool)
        self._was_reset = False
        self._sense()

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | Sequence[int | None] | None = None,
              envs: np.ndarray | None = None) -> np.ndarray:
        """Start new episodes in all environments, or in those where the mask ``envs`` is True.

        Seeding follows the pursuit task: environment b gets ``seed + b`` (or ``seed[b]`` from a
        sequence); without a seed each environment continues its own streams.
        Returns the observations (B, N_P, obs_size).
        """
        mask = np.ones(self.num_envs, bool) if envs is None else np.asarray(envs, bool)
        idx = np.flatnonzero(mask)
        self._seed(seed, idx)
        self._draw_initial_states(idx)
        self.steps[idx] = 0
        self.lock[idx] = False
        self.alert_sent[idx] = False
        self.received[idx] = False
        self._alert_queue[:, idx] = False
        self._hold_since[idx] = np.nan
        self._met[idx] = False
        for name, values in self._records.items():
            values[idx] = np.nan if name.endswith(("_time", "_speed")) else 0.0
        self._records["capturer"][idx] = -1
        self._latency.reset(mask)
        self._move_intruders()
        self._sense()
        self._was_reset = True
        return self.observations()

    def _seed(self, seed, idx: np.ndarray) -> None:
        if seed is None or isinstance(seed, (int, np.integer)):
            per_env = {int(b): None if seed is None else int(seed) + int(b) for b in idx}
        else:
            if len(seed) != self.num_envs:
                raise ValueError(f"seed has {len(seed)} entries but there are {self.num_envs} envs")
            per_env = {int(b): seed[b] for b in idx}
        todo = [b for b, s in per_env.items() if s is not None or self._init_rng[b] is None]
        if not todo:
            return
        children = [np.random.SeedSequence(per_env[b]).spawn(2) for b in todo]
        for b, (init, _) in zip(todo, children, strict=True):
            self._init_rng[b] = np.random.default_rng(init)
        if self._drops is not None:
            self._drops.seed([np.random.default_rng(c[1]) for c in children], np.array(todo))

    def _draw_initial_states(self, idx: np.ndarray) -> None:
        cfg, NP, NT = self.config, self.n_guardians, self.n_intruders
        if cfg.guardian_init is not None:
            self.pos[idx, :NP] = cfg.guardian_init.positions
            self.vel[idx, :NP] = cfg.guardian_init.velocities
        else:
            radius = cfg.rho_p if cfg.ring_radius is None else cfg.ring_radius
            angle = 2 * np.pi * np.arange(NP) / NP
            self.pos[idx, :NP] = radius * np.stack([np.cos(angle), np.sin(angle)], -1)
            self.vel[idx, :NP] = 0.0
        # Per environment: N_T azimuths, N_T arrival draws, N_P bias headings (always drawn,
        # so the streams do not depend on which options are set).
        width = 2 * NT + NP
        draws = np.array([self._init_rng[b].random(width) for b in idx]).reshape(-1, width)
        azimuth = (2 * np.pi * draws[:, :NT] if cfg.intruder_azimuth is None
                   else np.full((idx.size, NT), float(cfg.intruder_azimuth)))
        arrival = cfg.warmup + cfg.arrival_spread * draws[:, NT:2 * NT]
        start, velocity = intruders.intruder_paths(azimuth, cfg.intruder_offset,
                                                   cfg.intruder_distance, cfg.intruder_speed)
        self.azimuth[idx], self.arrival_time[idx] = azimuth, arrival
        self.intruder_start[idx], self.intruder_velocity[idx] = start, velocity
        self.appear_time[idx] = intruders.appear_times(arrival, cfg.intruder_offset,
                                                       cfg.intruder_distance, cfg.intruder_speed)
        self.bias[idx] = self._bias(draws[:, 2 * NT:])

    def _bias(self, headings: np.ndarray) -> np.ndarray:
        bias = self.config.accel_bias
        if bias is None:
            return np.zeros(headings.shape + (2,))
        if np.ndim(bias) == 0:
            angle = 2 * np.pi * headings
            return float(bias) * np.stack([np.cos(angle), np.sin(angle)], -1)
        return np.broadcast_to(np.asarray(bias), headings.shape + (2,))

    # ------------------------------------------------------------------- step
    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> StepResult:
        """Advance every environment one step with guardian actions (B, N_P, act_size).

        ``active`` marks the environments whose random streams advance (see the pursuit task).
        """
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        cfg, NP = self.config, self.n_guardians
        active = np.ones(self.num_envs, bool) if active is None else np.asarray(active, bool)
        actions = np.clip(actions, -1.0, 1.0)
        command = saturate_norm(actions[..., :2] * cfg.accel_limit, cfg.accel_limit)  # (5.19)
        applied = self._latency.push(command) + self.bias
        if cfg.alert:
            self._send_alerts(actions[..., 2] > 0, active)
        integrate_zoh(self.pos[:, :NP], self.vel[:, :NP], applied, cfg.dt)
        self.steps += 1
        self._move_intruders()
        self._sense()
        reward = self._book()
        resolved = (self._records["captured"] + self._records["gone"]) > 0
        terminated = resolved.all(axis=1)
        truncated = (self.steps >= cfg.max_steps) & ~terminated
        return StepResult(self.observations(), reward, terminated, truncated)

    def _send_alerts(self, bits: np.ndarray, active: np.ndarray) -> None:
        cfg, NP = self.config, self.n_guardians
        self.alert_sent = bits
        gvel = self.vel[:, :NP]
        # The geometry of this step is the one last sensed: [b, i(sender), j(receiver)] = r_j − r_i.
        rel, dist = self.rel_pos[:, :, :NP], self.dist[:, :, :NP]
        link = bits[:, :, None] & (dist <= cfg.channel_range) & ~np.eye(NP, dtype=bool)
        if cfg.phi1 is not None or cfg.phi2 is not None:
            heading = unit(gvel)  # a guardian at rest has no heading: its dot products are 0
            if cfg.phi1 is not None:  # (5.29), read as a cone: v̂_i · r̂_j/i > cos φ1
                toward = np.einsum("bid,bijd->bij", heading, unit(rel))
                link &= toward > np.cos(np.radians(cfg.phi1))
            if cfg.phi2 is not None:  # (5.30), read as a cone: v̂_i · v̂_j > cos φ2
                link &= np.einsum("bid,bjd->bij", heading, heading) > np.cos(np.radians(cfg.phi2))
        if self._drops is not None:
            link &= self._drops.draw(active) >= cfg.alert_drop
        if cfg.alert_delay == 0:
            self.received = link
        else:
            self.received = self._alert_queue[self._alert_head].copy()
            self._alert_queue[self._alert_head] = link
            self._alert_head = (self._alert_head + 1) % cfg.alert_delay

    def _move_intruders(self) -> None:
        t = self.time[:, None]
        appeared = t >= self.appear_time
        elapsed = np.where(appeared, t - self.appear_time, 0.0)[..., None]
        NP = self.n_guardians
        self.pos[:, NP:] = self.intruder_start + self.intruder_velocity * elapsed
        self.vel[:, NP:] = np.where(appeared[..., None], self.intruder_velocity, 0.0)

    # ---------------------------------------------------------------- sensing
    def _sense(self) -> None:
        """Relative states seen by each guardian, perception masks and locks (A2, A3)."""
        cfg, NP = self.config, self.n_guardians
        gpos, gvel = self.pos[:, :NP], self.vel[:, :NP]
        self.rel_pos = self.pos[:, None, :, :] - gpos[:, :, None, :]  # (B, N_P, N, 2): r_j − r_i
        self.rel_vel = self.vel[:, None, :, :] - gvel[:, :, None, :]
        self.dist = np.sqrt(np.einsum("bijd,bijd->bij", self.rel_pos, self.rel_pos))
        present = self.present
        exists = np.concatenate([np.ones((self.num_envs, NP), bool), present], axis=1)
        in_range = True if cfg.full_observation else self.dist <= cfg.rho_s
        self.visible = in_range & exists[:, None, :] & self._not_self
        to_intruder = self.dist[:, :, NP:]
        if cfg.full_observation:
            lock = np.broadcast_to(present[:, None, :], self.lock.shape)
        else:
            lock = (self.lock & (to_intruder <= cfg.rho_s)) | (to_intruder < cfg.rho_p)
        self.lock = lock & present[:, None, :]

    @property
    def present(self) -> np.ndarray:
        """(B, N_T): the intruder has appeared and is neither captured nor gone."""
        resolved = (self._records["captured"] + self._records["gone"]) > 0
        return (self.time[:, None] >= self.appear_time) & ~resolved

    # ------------------------------------------------------------- bookkeeping
    def _book(self) -> np.ndarray:
        cfg, NP, rec = self.config, self.n_guardians, self._records
        present = self.present
        t = self.time[:, None]
        dist = self.dist[:, :, NP:]  # (B, N_P, N_T)
        rel_speed = np.linalg.norm(self.rel_vel[:, :, NP:], axis=-1)

        close = dist < cfg.rho_p
        new_encounter = present & (rec["encounter"] == 0) & close.any(axis=1)
        nearest = np.argmin(np.where(close, dist, np.inf), axis=1)  # (B, N_T)
        speed_at = np.take_along_axis(rel_speed, nearest[:, None, :], axis=1)[:, 0]
        rec["encounter_speed"] = np.where(new_encounter, speed_at, rec["encounter_speed"])
        rec["encounter_time"] = np.where(new_encounter, t, rec["encounter_time"])
        rec["encounter"] = np.where(new_encounter, 1.0, rec["encounter"])
        # §5.3.1: each guardian's own close encounter may come aligned, ‖v_T/i‖ ≤ v0 (5.6).
        first_meeting = close & ~self._met & present[:, None, :]
        self._met |= first_meeting
        rec["encounters"] += first_meeting.sum(axis=1)
        aligned_now = (first_meeting & (rel_speed <= cfg.v0)).any(axis=1)
        rec["aligned"] = np.where(aligned_now, 1.0, rec["aligned"])

        if cfg.capture == "energy":  # certificate of Prop. 5.2's proof, used in §5.3.3
            score = 0.5 * dist**2 + rel_speed**2 / (2 * cfg.certificate_gain)
            holds = self.lock & (score < 0.5 * cfg.rho_s**2)
        else:  # Definition 5.1: stay within ρ_s (a lock is kept only within ρ_s)
            self._hold_since = np.where(self.lock, np.fmin(self._hold_since, t[:, None]), np.nan)
            score = self._hold_since
            holds = self.lock & (t[:, None] - self._hold_since >= cfg.hold_time - 1e-9)
        new_capture = present & holds.any(axis=1)
        capturer = np.argmin(np.where(holds, score, np.inf), axis=1)
        rec["capturer"] = np.where(new_capture, capturer, rec["capturer"])
        rec["capture_time"] = np.where(new_capture, t, rec["capture_time"])
        rec["captured"] = np.where(new_capture, 1.0, rec["captured"])

        # An intruder no guardian holds has left once it is past O and beyond the area.
        radius = np.linalg.norm(self.pos[:, NP:], axis=-1)
        left = (present & ~new_capture & ~self.lock.any(axis=1) & (t > self.arrival_time)
                & (radius > cfg.intruder_distance))
        rec["gone"] = np.where(left, 1.0, rec["gone"])
        self.lock &= ~(new_capture | left)[:, None, :]
        return (cfg.capture_reward * new_capture.sum(axis=1)
                + cfg.encounter_reward * new_encounter.sum(axis=1))

    def metrics(self) -> dict[str, np.ndarray]:
        """Per-intruder records (B, N_T): captured, capture_time (s), capturer (guardian index,
        −1 if none), gone (left uncaptured), encounter (came within ρ_p of a guardian: the
        P_enctr part), encounter_time, encounter_speed (‖v_T/i‖ at the first close encounter),
        encounters (how many guardians had a close encounter), aligned (some guardian's own
        first close encounter had ‖v_T/i‖ ≤ v0 of (5.6): the P_align part)."""
        out = {name: values.copy() for name, values in self._records.items()}
        for name in ("captured", "gone", "encounter", "aligned"):
            out[name] = out[name] > 0
        out["capturer"] = out["capturer"].astype(np.int64)
        out["encounters"] = out["encounters"].astype(np.int64)
        return out

    # ------------------------------------------------------------ observations
    def observations(self) -> np.ndarray:
        """Egocentric observations (B, N_P, 4 + 7K); see :mod:`mozzie_envs.guardians.layout`."""
        NP, K, B = self.n_guardians, self.config.k_neighbors, self.num_envs
        N = self.pos.shape[1]
        # Every (guardian, agent) pair's slot content, then one gather of the K nearest.
        pairs = np.zeros((B, NP, N, layout.SLOT_SIZE))
        pairs[..., 0:2] = self.rel_pos
        pairs[..., 2:4] = self.rel_vel
        pairs[:, :, :NP, 4] = self.received.transpose(0, 2, 1)  # bit from sender j to i
        pairs[:, :, NP:, 5] = self.lock
        pairs[..., 6] = 1.0
        pairs *= self.visible[..., None]
        take = min(K, N)
        order = np.argsort(np.where(self.visible, self.dist, np.inf), axis=-1,
                           kind="stable")[..., :take]  # nearest first
        flat = order + (np.arange(B * NP) * N).reshape(B, NP, 1)
        out = np.zeros((B, NP, layout.OWN_SIZE + layout.SLOT_SIZE * K))
        out[..., 0:2] = self.pos[:, :NP]
        out[..., 2:4] = self.vel[:, :NP]
        slots = pairs.reshape(-1, layout.SLOT_SIZE)[flat]  # (B, N_P, take, 7)
        out[..., layout.OWN_SIZE:layout.OWN_SIZE + layout.SLOT_SIZE * take] = slots.reshape(
            B, NP, -1)
        return out

    @property
    def time(self) -> np.ndarray:
        """Elapsed time of each environment (s)."""
        return self.steps * self.config.dt

