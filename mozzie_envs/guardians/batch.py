"""The batched guardians task: B environments of N_P guardians and N_T intruders in arrays.

Long because it is one class, :class:`GuardiansBatch`, whose step, alert channel, sensing and
bookkeeping work in place on the same arrays and belong together.

Particles are stored guardians first: ``pos``/``vel`` are (B, N_P + N_T, 2). The faces add names
and spaces; this module holds all the physics, sensing, alert channel and bookkeeping once.

One step k → k+1 (time t = k·dt):
1. each guardian's action is clipped to [−1, 1], its acceleration part scaled by ū_P and
   saturated to ‖a‖ ≤ ū_P keeping direction (5.19) (with ``control="strategy"``, a guardian
   that has an intruder recognised in its observation gets the pursuit law (5.5) instead,
   :mod:`pursuit`); it enters the latency buffer and the one
   commanded d steps ago is applied, plus the guardian's constant bias (§5.4.2);
2. alert bits (if the channel is on) are sent over the links that exist now: range, directional
   cones (5.29)–(5.30) read as in docs/model.md, random drops; they arrive ``alert_delay`` steps
   later (0: in the next observation);
3. intruders in the game accelerate (‖a‖ ≤ ū_T, from their actions or their scripted flight
   policy), with speed ≤ v_T; each appears on schedule, flying at v_T toward O;
4. everything is integrated exactly (zero-order hold);
5. perception (A2, A3), locks, close encounters, intrusions, captures and departures are booked
   on the new state. A guardian that captures leaves the swarm with its intruder (§5.3.4):
   both are out of the game from then on (no longer acting, and not perceived already in the
   observations of the step of the capture; the capturer perceives nothing either). Likewise
   an intruder that has gone is not perceived from the step it leaves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mozzie_envs.core import kernels
from mozzie_envs.core.dynamics import integrate_zoh, saturate_norm
from mozzie_envs.core.latency import LatencyBuffer
from mozzie_envs.core.streams import DEFAULT_CHUNK, ChunkedStream, env_generators
from mozzie_envs.core.validation import check_memory, require_int
from mozzie_envs.core.vectors import norm, unit
from mozzie_envs.guardians import intruders, layout, payoff, pursuit, sensing
from mozzie_envs.guardians.config import GuardiansConfig

#: Per-intruder episode records, each (B, N_T): see :meth:`GuardiansBatch.metrics`.
METRICS = ("captured", "capture_time", "capturer", "gone", "encounter", "encounter_time",
           "encounter_speed", "encounters", "aligned", "intruded", "intrusion_time",
           "captured_before", "captured_after", "payoff_intrusion", "payoff_capture", "payoff")
#: ``certificate_shaping``: the potential of an intruder no guardian perceives (V/(½ρ_s²) cap).
POTENTIAL_CAP = 10.0
#: The terms of the guardians' "capture" reward (:attr:`GuardiansBatch.reward_terms`).
REWARD_TERMS = ("capture", "encounter", "station", "certificate", "formation")
_NAN_RECORDS = ("capture_time", "encounter_time", "encounter_speed", "intrusion_time")
_BOOL_RECORDS = ("captured", "gone", "encounter", "aligned", "intruded", "captured_before",
                 "captured_after")


class _Records(dict):
    """The per-intruder records, name -> (B, N_T) array, all rows of one (names, B, N_T)
    table: assigning a name writes into its row, so the table always holds every record."""

    def __init__(self, names: Sequence[str], num_envs: int, n_intruders: int):
        self.table = np.zeros((len(names), num_envs, n_intruders))
        super().__init__(zip(names, self.table, strict=True))

    def __setitem__(self, name: str, values: np.ndarray) -> None:
        self[name][...] = values

    def __reduce__(self):
        # Pickled (or deep-copied) as its table, so that the copy's rows are views of its own.
        return _Records._from_table, (tuple(self), self.table.copy())

    @classmethod
    def _from_table(cls, names: tuple[str, ...], table: np.ndarray) -> _Records:
        records = cls.__new__(cls)
        records.table = table
        dict.update(records, zip(names, table, strict=True))
        return records


@dataclass
class StepResult:
    """Arrays returned by a batched step."""

    obs: np.ndarray  # (B, N_P, obs_size) float32
    reward: np.ndarray  # (B,) shared by the guardians
    terminated: np.ndarray  # (B,) bool: every intruder captured or gone
    truncated: np.ndarray  # (B,) bool
    intruder_reward: np.ndarray  # (B,) the intruders' team reward (zero-sum with the guardians)
    # (B, N_T) what each intruder is paid: the team reward, or with intruder_credit="own" its
    # own part of it (payoff.intruder_rewards)
    intruder_rewards: np.ndarray


def plain_channel(cfg: GuardiansConfig) -> bool:
    """Whether the alert channel has no cones, drops or delay (it then keeps no (N_P, N_P)
    array of bits in flight)."""
    return (cfg.phi1 is None and cfg.phi2 is None and cfg.alert_delay == 0
            and not (cfg.alert and cfg.alert_drop > 0))


def bytes_per_env(cfg: GuardiansConfig) -> int:
    """A rough count of one environment's array bytes, to refuse what cannot fit.

    Sensing keeps, per guardian and intruder, distances, locks and the bookkeeping's
    temporaries (at most about 64 bytes; what each guardian perceives among the guardians is
    worked out with its observation, no (N_P, N) array is kept); observations 4 bytes per
    entry, twice (the buffer and a copy), intruder observations 8 (with their temporaries,
    and their distances to every agent); an alert channel with cones, drops or delay a bit
    per guardian pair per step of delay (and random-drop chunks); the latency buffer 16
    bytes per guardian per step of delay.
    """
    NP, NT = cfg.n_guardians, cfg.n_intruders
    N = NP + NT
    drops = 8 * DEFAULT_CHUNK if cfg.alert and cfg.alert_drop > 0 else 0
    channel = 0 if plain_channel(cfg) else NP * NP * (2 + cfg.alert_delay + drops)
    return (64 * NP * NT + 40 * NT * N
            + 8 * NP * layout.observation_size(cfg.k_neighbors, cfg.in_flight_steps)
            + 8 * NT * layout.intruder_observation_size(cfg.intruder_k_neighbors) + channel
            + 16 * NP * cfg.delay + 64 * N)


def check_batch_memory(cfg: GuardiansConfig, num_envs: int) -> None:
    """Refuse (ValueError naming the sizes) ``num_envs`` environments of ``cfg`` whose arrays
    would not fit in this machine's memory. Called before anything of their size is built
    (the faces call it before their per-agent names and spaces)."""
    check_memory(num_envs * bytes_per_env(cfg),
                 f"num_envs={num_envs} with n_guardians={cfg.n_guardians}, n_intruders="
                 f"{cfg.n_intruders}, k_neighbors={cfg.k_neighbors}, intruder_k_neighbors="
                 f"{cfg.intruder_k_neighbors}, latency={cfg.latency:g} s ({cfg.delay} steps), "
                 f"alert_delay={cfg.alert_delay}")


class GuardiansBatch:
    """B guardian-swarm environments stepped in array operations.

    Observations are float32 (:data:`~mozzie_envs.guardians.layout.OBS_DTYPE`, the faces'
    spaces) and written into one buffer (B, N_P, obs_size) that every :meth:`step`,
    :meth:`reset` and :meth:`observations` overwrites in place (a fresh ~24 MB array per step
    at B = 8,192 cost more, in page faults and cache misses, than building it; empty slots that
    were empty already are not even rewritten). What they return follows Gymnasium's vector-env
    convention (``SyncVectorEnv(copy=True)``): with ``copy=True`` (the default) a copy of the
    buffer, which no later step changes; with ``copy=False`` a read-only view of the buffer
    itself, whose values the next ``step``/``reset``/``observations`` call replaces, for callers
    that read the observations before stepping again (the faces, which copy them into their
    own arrays anyway, and the throughput benchmark). Rewards, flags, :meth:`metrics` and
    :meth:`intruder_observations` are fresh arrays either way.
    """

    def __init__(self, config: GuardiansConfig, num_envs: int, copy: bool = True):
        self.config = cfg = config
        self.num_envs = B = require_int("num_envs", num_envs, 1)
        if not isinstance(copy, (bool, np.bool_)):
            raise ValueError(f"copy={copy!r} must be True (return copies of the observations) "
                             "or False (return the buffer the next step overwrites)")
        self.copy = bool(copy)
        self.n_guardians = NP = cfg.n_guardians
        self.n_intruders = NT = cfg.n_intruders
        N = NP + NT
        self.obs_size = layout.observation_size(cfg.k_neighbors, cfg.in_flight_steps)
        self.act_size = layout.action_size(cfg.alert)
        self.intruder_obs_size = layout.intruder_observation_size(cfg.intruder_k_neighbors)
        # The plain channel (no cones, drops or delay) keeps what its bits were sent from (the
        # link is worked out for the slots only, in kernels.guardian_slots); the others keep
        # the bits arriving now, (B, N_P, N_P) [sender, receiver].
        self._plain_channel = plain_channel(cfg)
        check_batch_memory(cfg, B)
        self.pos = np.zeros((B, N, 2))
        self.vel = np.zeros((B, N, 2))
        self.steps = np.zeros(B, dtype=np.int64)
        self.bias = np.zeros((B, NP, 2))
        self.intruder_start = np.zeros((B, NT, 2))
        self.intruder_velocity = np.zeros((B, NT, 2))  # at appearance
        self.appear_time = np.zeros((B, NT))
        self.arrival_time = np.zeros((B, NT))
        self.azimuth = np.zeros((B, NT))
        self.lock = np.zeros((B, NP, NT), bool)  # guardian i has intruder j recognised (A3)
        self.retired = np.zeros((B, NP), bool)  # left the swarm after a capture (§5.3.4)
        self.intruded = np.zeros((B, NT), bool)
        self.alert_sent = np.zeros((B, NP), bool)
        self._link_retired = np.zeros((B, NP), bool)
        self._link_pos = np.zeros((B, NP, 2))
        self._received = None if self._plain_channel else np.zeros((B, NP, NP), bool)
        self._hold_since = np.full((B, NP, NT), np.nan)
        self._met = np.zeros((B, NP, NT), bool)  # guardian i has had its close encounter with j
        self._records = _Records(METRICS, B, NT)
        self._resolved = np.zeros((B, NT), bool)  # captured or gone, kept beside the records
        self._potential = np.zeros(B)  # Φ of certificate_shaping after the last step
        self._formation = np.zeros(B)  # Φ_f of formation_shaping after the last step
        self._last_terms: tuple = ()  # what the last step's reward terms were made of
        self._events = (np.zeros((B, NT), bool),) * 2  # the last step's captures, encounters
        self._latency = LatencyBuffer(cfg.delay, (B, NP, 2))
        self._alert_queue = np.zeros((cfg.alert_delay, B, NP, NP), bool)
        self._alert_head = 0
        self._drops = (ChunkedStream(B, (NP, NP), "uniform")
                       if cfg.alert and cfg.alert_drop > 0 else None)
        self._flight = (None if cfg.intruders == "agents"
                        else intruders.FLIGHT_POLICIES[cfg.intruders]().bind(cfg))
        self._init_rng: list[np.random.Generator | None] = [None] * B
        # Written in place by every sensing pass and observation (see the class doc).
        self._to_intruders = np.zeros((B, NP, NT))  # [b, i, j] = ‖r_j − r_i‖, intruder j
        self._obs = np.zeros((B, NP, self.obs_size), layout.OBS_DTYPE)
        # How many slots of each observation in _obs may be non-zero (small ints: it is read and
        # written with every observation, so its size counts at large B).
        self._filled = np.zeros((B, NP), np.int16 if cfg.k_neighbors < 2**15 else np.int64)
        self._pursuit_gains = pursuit.pursuit_gains(cfg.certificate_gain, cfg.pursuit_c,
                                                    cfg.pursuit_b)
        self._was_reset = False
        self._sense()

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | Sequence[int | None] | None = None,
              envs: np.ndarray | None = None) -> np.ndarray:
        """Start new episodes in all environments, or in those where the mask ``envs`` is True.

        Seeding follows the pursuit task: environment b gets ``seed + b`` (or ``seed[b]`` from a
        sequence); without a seed each environment continues its own streams.
        Returns the guardians' observations (B, N_P, obs_size): a copy, or with ``copy=False``
        the buffer the next step overwrites (see the class doc).
        """
        mask = np.ones(self.num_envs, bool) if envs is None else np.asarray(envs, bool)
        idx = np.flatnonzero(mask)
        self._seed(seed, idx)
        self._draw_initial_states(idx)
        self.steps[idx] = 0
        for array in (self.lock, self.retired, self.intruded, self.alert_sent, self._met,
                      self._resolved):
            array[idx] = False
        if self._received is not None:
            self._received[idx] = False
        self._alert_queue[:, idx] = False
        self._hold_since[idx] = np.nan
        for name, values in self._records.items():
            values[idx] = np.nan if name in _NAN_RECORDS else 0.0
        self._records["capturer"][idx] = -1
        self._latency.reset(mask)
        self._spawn(np.zeros(self.num_envs), mask)
        self._sense()
        if self.config.certificate_shaping:
            self._potential[idx] = self._certificate_potential(self.present)[idx]
        if self.config.formation_shaping:
            self._formation[idx] = self._formation_potential()[idx]
        self._was_reset = True
        return self.observations()

    def _seed(self, seed, idx: np.ndarray) -> None:
        seeded = [rng is not None for rng in self._init_rng]
        todo, (init, drops) = env_generators(seed, idx, self.num_envs, seeded, 2)
        for b, rng in zip(todo, init, strict=True):
            self._init_rng[b] = rng
        if todo.size and self._drops is not None:
            self._drops.seed(drops, todo)

    def _draw_initial_states(self, idx: np.ndarray) -> None:
        cfg, NP, NT = self.config, self.n_guardians, self.n_intruders
        # Per environment: N_T azimuths, N_T arrival draws, N_P bias headings, 2N_P disc draws
        # (always drawn, so the streams do not depend on which options are set).
        width = 2 * NT + 3 * NP
        draws = np.array([self._init_rng[b].random(width) for b in idx]).reshape(-1, width)
        arrival, azimuth = intruders.draw_schedule(cfg, draws[:, :2 * NT])
        start, velocity = intruders.intruder_paths(azimuth, cfg.intruder_offset,
                                                   cfg.intruder_distance, cfg.intruder_speed)
        self.azimuth[idx], self.arrival_time[idx] = azimuth, arrival
        self.intruder_start[idx], self.intruder_velocity[idx] = start, velocity
        self.appear_time[idx] = intruders.appear_times(arrival, cfg.intruder_offset,
                                                       cfg.intruder_distance, cfg.intruder_speed)
        self.pos[idx, NP:], self.vel[idx, NP:] = start, 0.0
        self.bias[idx] = self._bias(draws[:, 2 * NT:2 * NT + NP])
        self.pos[idx, :NP], self.vel[idx, :NP] = self._guardian_start(draws[:, 2 * NT + NP:])

    def _guardian_start(self, draws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Initial guardian positions and velocities (E, N_P, 2) from uniform draws (E, 2N_P)."""
        cfg, NP = self.config, self.n_guardians
        if cfg.guardian_init is not None:
            return np.asarray(cfg.guardian_init.positions), np.asarray(cfg.guardian_init.velocities)
        if cfg.initial_layout == "ring":
            radius, angle = np.full(NP, cfg.start_radius), 2 * np.pi * np.arange(NP) / NP
        else:  # uniform in the disc: r = R√u
            radius, angle = cfg.start_radius * np.sqrt(draws[:, :NP]), 2 * np.pi * draws[:, NP:]
        pos = radius[..., None] * np.stack([np.cos(angle), np.sin(angle)], -1)
        return pos, np.zeros_like(pos)

    def _bias(self, headings: np.ndarray) -> np.ndarray:
        bias = self.config.accel_bias
        if bias is None:
            return np.zeros(headings.shape + (2,))
        if np.ndim(bias) == 0:
            angle = 2 * np.pi * headings
            return float(bias) * np.stack([np.cos(angle), np.sin(angle)], -1)
        return np.broadcast_to(np.asarray(bias), headings.shape + (2,))

    # ------------------------------------------------------------------- step
    def step(self, actions: np.ndarray, intruder_actions: np.ndarray | None = None,
             active: np.ndarray | None = None) -> StepResult:
        """Advance every environment one step with guardian actions (B, N_P, act_size).

        ``intruder_actions`` (B, N_T, 2) are needed when ``intruders="agents"``; otherwise the
        scripted flight policy acts. ``active`` marks the environments whose random streams
        advance (see the pursuit task). ``StepResult.obs`` is a copy of the observation buffer,
        or with ``copy=False`` the buffer itself (see the class doc).
        """
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        cfg, NP = self.config, self.n_guardians
        active = np.ones(self.num_envs, bool) if active is None else np.asarray(active, bool)
        actions = np.asarray(actions)
        if cfg.control == "strategy":
            actions = self._pursue_recognised(actions)
        command = kernels.commanded_accelerations(actions, cfg.accel_limit)  # (5.19)
        if command is None:  # the same operations in NumPy
            clipped = np.clip(actions[..., :2], -1.0, 1.0)
            command = saturate_norm(clipped * cfg.accel_limit, cfg.accel_limit)
        applied = (self._latency.push(command) + self.bias) * ~self.retired[..., None]
        if cfg.alert:  # clipping keeps the sign (and NaN > 0 is False either way)
            self._send_alerts((actions[..., 2] > 0) & ~self.retired, active)
        intruder_accel = self._intruder_acceleration(intruder_actions)
        previous = self.pos[:, NP:].copy()
        moving = self.present  # intruders in the game before this step
        integrate_zoh(self.pos[:, :NP], self.vel[:, :NP], applied, cfg.dt)
        self._fly_intruders(intruder_accel, moving)
        t_before = self.time.copy()
        self.steps += 1
        self._spawn(t_before, np.ones(self.num_envs, bool))
        present = self.present
        self._sense(present)
        own = self._book(previous, t_before, present)
        reward, intruder_reward = payoff.team_rewards(own)
        paid = (own if cfg.intruder_credit == "own"
                else np.broadcast_to(intruder_reward[:, None], own.shape))
        # The observations are made from the state after booking: who left in this step is no
        # longer perceived.
        resolved = self.resolved
        terminated = resolved.all(axis=1)
        station = certificate = formation = None
        if cfg.station_cost and cfg.reward == "capture":
            station = -self._station_cost()
            reward = reward + station
        if cfg.certificate_shaping and cfg.reward == "capture":
            potential = self._certificate_potential(present)
            certificate = cfg.certificate_shaping * self._shaping(potential, self._potential)
            reward = reward + certificate
            self._potential = potential
        if cfg.formation_shaping and cfg.reward == "capture":
            potential = self._formation_potential()
            formation = cfg.formation_shaping * self._shaping(potential, self._formation)
            reward = reward + formation
            self._formation = potential
        self._last_terms = (self._events, station, certificate, formation)
        truncated = (self.steps >= cfg.max_steps) & ~terminated
        return StepResult(self.observations(), reward, terminated, truncated, intruder_reward,
                          paid)

    def _pursue_recognised(self, actions: np.ndarray) -> np.ndarray:
        """The "strategy" control (5.9): where a guardian's observation (the one it acts on,
        read as the scripted strategies read it) shows a recognised intruder, its acceleration
        entries become the pursuit law (5.5) as a normalised action; the rest is the action's."""
        cfg = self.config
        d = cfg.in_flight_steps
        if not layout.unpack(self._obs, d).recognised.any():  # the usual step: nobody pursues
            return actions
        view = layout.unpack(self._obs.astype(float), d)
        acc = np.zeros(view.own_pos.shape)
        locked = pursuit.pursue_locked(acc, view, *self._pursuit_gains, cfg.accel_limit)
        if not locked.any():
            return actions
        out = np.array(actions, dtype=float)  # a copy: the caller's actions stay as they were
        out[..., :2] = np.where(locked[..., None], pursuit.normalised(acc, cfg.accel_limit),
                                out[..., :2])
        return out

    def _intruder_acceleration(self, intruder_actions: np.ndarray | None) -> np.ndarray | None:
        """The intruders' accelerations (B, N_T, 2), or None when they all fly straight."""
        cfg = self.config
        if self._flight is None:
            if intruder_actions is None:
                raise ValueError("intruders='agents' needs intruder actions every step")
            act = np.asarray(intruder_actions, dtype=float)
        elif getattr(self._flight, "blind", False):
            return None
        else:
            act = np.asarray(self._flight(self.intruder_observations()), dtype=float)
        scaled = np.clip(act, -1.0, 1.0) * cfg.intruder_accel_limit
        return saturate_norm(scaled, cfg.intruder_accel_limit)

    def _fly_intruders(self, accel: np.ndarray | None, moving: np.ndarray) -> None:
        """Integrate the intruders in the game; their speed is limited to v_T.

        ``accel=None`` means none accelerates (straight flight): positions advance by v·dt.
        """
        NP, v_max = self.n_guardians, self.config.intruder_speed
        if accel is None:
            self.pos[:, NP:] += self.vel[:, NP:] * (self.config.dt * moving[..., None])
            return
        pos, vel = self.pos[:, NP:].copy(), self.vel[:, NP:].copy()
        integrate_zoh(pos, vel, accel, self.config.dt)
        speed = norm(vel)[..., None]
        vel *= np.minimum(1.0, v_max / np.maximum(speed, 1e-300))
        self.pos[:, NP:] = np.where(moving[..., None], pos, self.pos[:, NP:])
        self.vel[:, NP:] = np.where(moving[..., None], vel, self.vel[:, NP:])

    def _spawn(self, t_before: np.ndarray, envs: np.ndarray) -> None:
        """Intruders whose appearance falls in (t_before, t] appear on their path at v_T."""
        NP, t = self.n_guardians, self.time[:, None]
        due = (envs[:, None] & (self.appear_time <= t)
               & ((self.appear_time > t_before[:, None]) | (t_before[:, None] == 0)
                  & (self.steps[:, None] == 0)))
        if not due.any():
            return
        elapsed = (t - self.appear_time)[..., None]
        self.pos[:, NP:] = np.where(due[..., None], self.intruder_start
                                    + self.intruder_velocity * elapsed, self.pos[:, NP:])
        self.vel[:, NP:] = np.where(due[..., None], self.intruder_velocity, self.vel[:, NP:])

    def _send_alerts(self, bits: np.ndarray, active: np.ndarray) -> None:
        cfg, NP = self.config, self.n_guardians
        self.alert_sent = bits
        # The geometry of this step is the one last sensed: [b, i(sender), j(receiver)] = r_j − r_i.
        if self._plain_channel:
            self._link_retired[...] = self.retired
            self._link_pos[...] = self.pos[:, :NP]
            return
        gvel = self.vel[:, :NP]
        link = kernels.alert_links(bits, self.retired, self.pos, cfg.channel_range)
        if cfg.phi1 is not None or cfg.phi2 is not None:
            heading = unit(gvel)  # a guardian at rest has no heading: its dot products are 0
            if cfg.phi1 is not None:  # (5.29), read as a cone: v̂_i · r̂_j/i > cos φ1
                rel = self.pos[:, None, :NP] - self.pos[:, :NP, None]  # r_j − r_i
                toward = np.einsum("bid,bijd->bij", heading, unit(rel))
                link &= toward > np.cos(np.radians(cfg.phi1))
            if cfg.phi2 is not None:  # (5.30), read as a cone: v̂_i · v̂_j > cos φ2
                link &= np.einsum("bid,bjd->bij", heading, heading) > np.cos(np.radians(cfg.phi2))
        if self._drops is not None:
            link &= self._drops.draw(active) >= cfg.alert_drop
        if cfg.alert_delay == 0:
            self._received = link
        else:
            self._received = self._alert_queue[self._alert_head].copy()
            self._alert_queue[self._alert_head] = link
            self._alert_head = (self._alert_head + 1) % cfg.alert_delay

    # ---------------------------------------------------------------- sensing
    def _sense(self, present: np.ndarray | None = None) -> None:
        """Distances from the guardians to the intruders and the locks (A3), in place; what each
        guardian perceives (A2) is worked out with its observation (:meth:`observations`)."""
        cfg = self.config
        present = self.present if present is None else present
        kernels.perceive(self.lock, self._to_intruders, self.pos, self.retired, present,
                         cfg.rho_s, cfg.rho_p, cfg.full_observation)

    @property
    def alert_link(self) -> np.ndarray | kernels.AlertLink:
        """The alert bits arriving now, as the observations read them: an
        :class:`~mozzie_envs.core.kernels.AlertLink` on the plain channel, else (B, N_P, N_P)
        [sender, receiver]."""
        if self._received is not None:
            return self._received
        return kernels.AlertLink(self.alert_sent, self._link_retired, self._link_pos,
                                 self.config.channel_range)

    @property
    def received(self) -> np.ndarray:
        """(B, N_P, N_P) [sender, receiver]: the alert bits arriving now (a new array on the
        plain channel)."""
        link = self.alert_link
        return link.dense() if isinstance(link, kernels.AlertLink) else link

    @property
    def dist(self) -> np.ndarray:
        """(B, N_P, N): [b, i, j] = ‖r_j − r_i‖ for every guardian i and agent j (a new array,
        computed from the positions, the geometry of the last sensing)."""
        return kernels.pair_distances(self.pos, 0, self.n_guardians)

    @property
    def visible(self) -> np.ndarray:
        """(B, N_P, N): guardian i perceives agent j (A2: within ρ_s, or any distance with
        ``full_observation``, and in the game; a new array, as the observations see it)."""
        cfg = self.config
        return kernels.guardian_visibility_numpy(self.dist, self.retired, self.present,
                                                 cfg.rho_s, cfg.full_observation)

    def _intruder_rel_speed(self, where: np.ndarray) -> np.ndarray:
        """(B, N_P, N_T): ‖v_j − v_i‖ of guardian i and intruder j where ``where`` (B, N_P, N_T)
        holds, NaN elsewhere (worked out for those pairs only: in a large swarm the pairs that
        are read are a few of the N_P·N_T)."""
        NP = self.n_guardians
        b, i, j = np.nonzero(where)
        speed = np.full(where.shape, np.nan)
        speed[b, i, j] = norm(self.vel[b, NP + j] - self.vel[b, i])
        return speed

    @property
    def resolved(self) -> np.ndarray:
        """(B, N_T): the intruder is out of the game (captured or gone)."""
        return self._resolved

    @property
    def present(self) -> np.ndarray:
        """(B, N_T): the intruder has appeared and is in the game."""
        return (self.time[:, None] >= self.appear_time) & ~self.resolved

    # ------------------------------------------------------------- bookkeeping
    def _certificate_potential(self, present: np.ndarray) -> np.ndarray:
        """Φ (B,) of ``certificate_shaping``: Σ_j −min(V_j/(½ρ_s²), CAP), 0 for captured j
        ("escape"); Σ_j CAP − min(V_j/(½ρ_s²), CAP) over the j in the game ("absorbing")."""
        cfg = self.config
        absorbing = cfg.shaping_potential == "absorbing"
        if absorbing:  # an intruder captured or gone at this step is out of the game already
            present = present & ~self._resolved
        dist = self._to_intruders  # (B, N_P, N_T)
        seen = (dist < cfg.rho_s) & ~self.retired[..., None] & present[:, None, :]
        speed = self._intruder_rel_speed(seen)  # NaN where unseen, which the CAP replaces
        scaled = (0.5 * dist**2 + speed**2 / (2 * cfg.certificate_gain)) / (0.5 * cfg.rho_s**2)
        phi = -np.minimum(np.where(seen, scaled, POTENTIAL_CAP).min(axis=1), POTENTIAL_CAP)
        if absorbing:  # zero out of the game, so at the end of the episode too
            return np.where(present, POTENTIAL_CAP + phi, 0.0).sum(axis=1)
        return np.where(self._records["captured"] > 0, 0.0, phi).sum(axis=1)

    def _mean_square_range(self) -> np.ndarray:
        """mean_i (‖r_i‖/ρ_s)² (B,) over the guardians still in the swarm (a retired one has
        left with its intruder)."""
        cfg, NP = self.config, self.n_guardians
        in_swarm = ~self.retired
        r2 = np.einsum("bij,bij->bi", self.pos[:, :NP], self.pos[:, :NP]) / cfg.rho_s**2
        return (r2 * in_swarm).sum(axis=1) / np.maximum(in_swarm.sum(axis=1), 1)

    def _station_cost(self) -> np.ndarray:
        """This step's shaping cost (B,): station_cost · mean_i (‖r_i‖/ρ_s)² · dt over the
        guardians still in the swarm."""
        cfg = self.config
        return cfg.station_cost * cfg.dt * self._mean_square_range()

    def _formation_potential(self) -> np.ndarray:
        """Φ_f (B,) of ``formation_shaping``: −mean_i (‖r_i‖/ρ_s)² over the swarm; with
        ``shaping_potential="absorbing"`` 0 once the episode has ended (every intruder captured
        or gone: a truncation is no end of the task, its state keeps its potential)."""
        phi = -self._mean_square_range()
        if self.config.shaping_potential == "absorbing":
            phi = np.where(self.resolved.all(axis=1), 0.0, phi)
        return phi

    def _shaping(self, potential: np.ndarray, before: np.ndarray) -> np.ndarray:
        """Potential-based shaping γΦ(s′) − Φ(s) (Ng et al. 1999) of one step (B,)."""
        return self.config.shaping_gamma * potential - before

    @property
    def reward_terms(self) -> dict[str, np.ndarray]:
        """What each term of the guardians' "capture" reward paid at the last step, (B,) each,
        weighted as the config weighs them: "capture" (``capture_reward`` per capture),
        "encounter" (``encounter_reward`` per first close encounter), "station" (−the
        ``station_cost``), "certificate" and "formation" (the shaping terms); a term that is off
        is zeros. Their sum is the step's reward (up to rounding) with ``reward="capture"``
        (with "payoff" the reward is the game's, not these). Zeros before the first step."""
        cfg, zero = self.config, np.zeros(self.num_envs)
        if not self._last_terms:
            return {name: zero.copy() for name in REWARD_TERMS}
        (captures, encounters), *shaping = self._last_terms
        out = {"capture": cfg.capture_reward * captures.sum(axis=1),
               "encounter": cfg.encounter_reward * encounters.sum(axis=1)}
        for name, values in zip(REWARD_TERMS[2:], shaping, strict=True):
            out[name] = zero.copy() if values is None else values
        return out

    def _book(self, previous: np.ndarray, t_before: np.ndarray, present: np.ndarray
              ) -> np.ndarray:
        """Book this step's events and return each intruder's reward for them (B, N_T)
        (:func:`payoff.intruder_rewards`).

        Each kind of event is looked at only where it can happen (a guardian close, an intruder
        near O, a lock, an intruder past O): the updates are masked by the same conditions, so
        skipping an empty case changes nothing but the time it takes.
        """
        cfg = self.config
        none = np.zeros((self.num_envs, self.n_intruders), bool)
        self._events = (none, none)
        if not present.any():  # e.g. the warm-up
            return np.zeros((self.num_envs, self.n_intruders))
        t = self.time[:, None]
        dist = self._to_intruders  # (B, N_P, N_T)
        close = (dist < cfg.rho_p) & ~self.retired[..., None]
        # Only the close (encounters) and locked (captures) pairs' relative speeds are read.
        needed = close | self.lock
        rel_speed = self._intruder_rel_speed(needed) if needed.any() else None
        new_encounter = (self._book_encounters(present, close, dist, rel_speed, t)
                         if close.any() else none)
        new_intrusion, value = self._book_intrusions(present, previous, t_before)
        voided = np.zeros((self.num_envs, self.n_intruders))
        if self.lock.any():
            new_capture = self._book_captures(present, dist, rel_speed, t, voided)
        else:
            new_capture = none
            if cfg.capture_rule == "hold":
                self._hold_since.fill(np.nan)
        self._book_departures(present, new_capture, t)
        self._events = (new_capture, new_encounter)
        return payoff.intruder_rewards(cfg, new_capture, new_encounter, new_intrusion, value,
                                       voided)

    def _book_encounters(self, present, close, dist, rel_speed, t) -> np.ndarray:
        """First close encounters (< ρ_p): P_enctr, and P_align from each guardian's own.

        Worked out on the close pairs only (a few of the N_P·N_T in a large swarm), with the
        values the dense form gives: the nearest close guardian of an intruder is the first of
        the nearest (``argmin``'s), an encounter is counted once per guardian."""
        rec, v0 = self._records, self.config.v0
        b, i, j = np.nonzero(close)
        shape = (self.num_envs, self.n_intruders)
        any_close = np.zeros(shape, bool)
        any_close[b, j] = True
        new_encounter = present & (rec["encounter"] == 0) & any_close
        # The nearest close guardian of each intruder: by distance, then guardian index.
        d = dist[b, i, j]
        order = np.lexsort((i, d, j, b))
        first = order[np.r_[True, (b[order][1:] != b[order][:-1])
                            | (j[order][1:] != j[order][:-1])]]
        speed_at = np.full(shape, np.nan)
        speed_at[b[first], j[first]] = rel_speed[b[first], i[first], j[first]]
        rec["encounter_speed"] = np.where(new_encounter, speed_at, rec["encounter_speed"])
        rec["encounter_time"] = np.where(new_encounter, t, rec["encounter_time"])
        rec["encounter"] = np.where(new_encounter, 1.0, rec["encounter"])
        # §5.3.1: each guardian's own close encounter may come aligned, ‖v_T/i‖ ≤ v0 (5.6).
        meeting = ~self._met[b, i, j] & present[b, j]
        b, i, j = b[meeting], i[meeting], j[meeting]
        self._met[b, i, j] = True
        np.add.at(rec["encounters"], (b, j), 1.0)
        aligned = rel_speed[b, i, j] <= v0
        aligned_now = np.zeros(shape, bool)
        aligned_now[b[aligned], j[aligned]] = True
        rec["aligned"] = np.where(aligned_now, 1.0, rec["aligned"])
        return new_encounter

    def _book_intrusions(self, present, previous, t_before) -> tuple[np.ndarray, np.ndarray]:
        """Intrusion: the path over this step entered the disc of intrusion_radius around O."""
        cfg, NP, rec = self.config, self.n_guardians, self._records
        value = np.zeros((self.num_envs, self.n_intruders))
        reach = cfg.intrusion_radius + cfg.intruder_speed * cfg.dt  # farthest start that can hit
        candidates = present & ~self.intruded & (norm(previous) <= reach)
        if not candidates.any():
            return candidates, value
        hits, fraction = payoff.disc_entry(previous, self.pos[:, NP:], cfg.intrusion_radius)
        new_intrusion = candidates & hits
        when = t_before[:, None] + fraction * cfg.dt
        value = payoff.intrusion_value(when, cfg.warmup, cfg.payoff_tau)  # (6.2)
        self.intruded |= new_intrusion
        rec["intruded"] = np.where(new_intrusion, 1.0, rec["intruded"])
        rec["intrusion_time"] = np.where(new_intrusion, when, rec["intrusion_time"])
        rec["payoff_intrusion"] = np.where(new_intrusion, value, rec["payoff_intrusion"])
        rec["payoff"] = rec["payoff_intrusion"] + rec["payoff_capture"]  # Fig. 6.1
        return new_intrusion, value

    def _book_captures(self, present, dist, rel_speed, t, voided) -> np.ndarray:
        """Capture by a guardian that has the intruder locked; the capturer leaves the swarm.

        "hold" captures are confirmed ``hold_time`` after the hold began and dated at its start
        (Definition 5.1: from then on the intruder stays within ρ_s). An intrusion during the
        hold came after the capture, so it was no successful intrusion (Fig. 6.1, §6.2.3): its
        records are cleared, and the V_int paid for it is taken back (``voided``, paid with −η
        at the confirmation), so J_i = −η.
        """
        cfg, rec = self.config, self._records
        if cfg.capture_rule == "hold":  # Definition 5.1 (a lock is kept only within ρ_s)
            self._hold_since = np.where(self.lock, np.fmin(self._hold_since, t[:, None]), np.nan)
            score = self._hold_since
            holds = self.lock & (t[:, None] - self._hold_since >= cfg.hold_time - 1e-9)
        else:  # the certificate of Prop. 5.2's proof (§5.3.3), or its "robust" form
            score = 0.5 * dist**2 + rel_speed**2 / (2 * cfg.certificate_gain)
            holds = self.lock & (score < cfg.certificate_level)
        new_capture = present & holds.any(axis=1)
        if not new_capture.any():
            return new_capture
        capturer = np.argmin(np.where(holds, score, np.inf), axis=1)
        when = (np.take_along_axis(score, capturer[:, None], axis=1)[:, 0]
                if cfg.capture_rule == "hold" else np.broadcast_to(t, capturer.shape))
        rec["capturer"] = np.where(new_capture, capturer, rec["capturer"])
        rec["capture_time"] = np.where(new_capture, when, rec["capture_time"])
        rec["captured"] = np.where(new_capture, 1.0, rec["captured"])
        self._resolved |= new_capture
        # An intrusion up to the capture's time (within its step, too) came first.
        after = new_capture & (rec["intruded"] > 0) & (rec["intrusion_time"] <= when + 1e-9)
        void = new_capture & (rec["intruded"] > 0) & ~after
        voided[...] = np.where(void, rec["payoff_intrusion"], 0.0)
        for name, cleared in (("intruded", 0.0), ("intrusion_time", np.nan),
                              ("payoff_intrusion", 0.0)):
            rec[name] = np.where(void, cleared, rec[name])
        rec["captured_after"] = np.where(after, 1.0, rec["captured_after"])
        rec["captured_before"] = np.where(new_capture & ~after, 1.0, rec["captured_before"])
        rec["payoff_capture"] = np.where(new_capture, -cfg.eta, rec["payoff_capture"])
        rec["payoff"] = rec["payoff_intrusion"] + rec["payoff_capture"]  # Fig. 6.1
        # The capturer leaves the swarm to keep tracking its intruder (§5.3.4).
        b_idx, j_idx = np.nonzero(new_capture)
        self.retired[b_idx, capturer[b_idx, j_idx]] = True
        self.lock &= ~new_capture[:, None, :]
        self.lock &= ~self.retired[..., None]
        return new_capture

    def _book_departures(self, present, new_capture, t) -> None:
        """An intruder no guardian holds has left once it is past O and beyond the area."""
        cfg, NP = self.config, self.n_guardians
        past = present & ~new_capture & (t > self.arrival_time)
        if not past.any():
            return
        left = (past & ~self.lock.any(axis=1)
                & (norm(self.pos[:, NP:]) > cfg.intruder_distance))
        self._records["gone"] = np.where(left, 1.0, self._records["gone"])
        self._resolved |= left
        self.lock &= ~left[:, None, :]

    def records_stamp(self, env: int) -> bytes:
        """Every record of environment ``env`` as bytes: they change exactly when one of the
        records does (at events, a few times an episode), so a face can cache on them."""
        return self._records.table[:, env].tobytes()

    def metrics(self) -> dict[str, np.ndarray]:
        """Per-intruder records (B, N_T).

        captured, capture_time (s), capturer (guardian index, −1 if none), gone (left
        uncaptured), encounter (came within ρ_p of a guardian: the P_enctr part), encounter_time,
        encounter_speed (‖v_T/i‖ at the first close encounter), encounters (how many guardians
        had a close encounter), aligned (some guardian's own first close encounter had
        ‖v_T/i‖ ≤ v0 of (5.6): the P_align part); intruded (reached O), intrusion_time,
        captured_before / captured_after (the intrusion), and the payoff of Fig. 6.1 with its
        parts: payoff_intrusion (V_int at the intrusion, (6.2)), payoff_capture (−η if captured),
        payoff (their sum, J_i).
        """
        out = {name: values.copy() for name, values in self._records.items()}
        for name in _BOOL_RECORDS:
            out[name] = out[name] > 0
        for name in ("capturer", "encounters"):
            out[name] = out[name].astype(np.int64)
        return out

    # ------------------------------------------------------------ observations
    def observations(self) -> np.ndarray:
        """Egocentric guardian observations (B, N_P, 4 + 7K), built into the buffer; a copy with
        ``copy=True``, else the buffer (see the class doc); :mod:`layout` has the entries."""
        sensing.guardian_observations(self, self._obs, self._filled)
        if self.copy:
            return self._obs.copy()
        view = self._obs.view()  # read-only: the kernel relies on the zeros it wrote
        view.flags.writeable = False
        return view

    def intruder_observations(self) -> np.ndarray:
        """Intruder observations (B, N_T, 6 + 7K_T); see :mod:`layout`."""
        return sensing.intruder_observations(self)

    def in_flight(self, out: np.ndarray | None = None) -> np.ndarray:
        """The guardians' commands in flight (B, N_P, d, 2), a/ū_P oldest first (entry 0 is
        applied at the next step): what ``observe_in_flight`` appends to the observations
        (:meth:`~mozzie_envs.core.latency.LatencyBuffer.in_flight`), into ``out`` if given."""
        return self._latency.in_flight(out, self.config.accel_limit)

    @property
    def time(self) -> np.ndarray:
        """Elapsed time of each environment (s)."""
        return self.steps * self.config.dt
