"""Observation and action layouts of a guardian, shared by the environment and the policies.

Observation (egocentric, fixed size 4 + 7K + 2D), every quantity in the inertial frame:

=============  ==========================================================  ======
index          meaning                                                     units
=============  ==========================================================  ======
0–1            own position relative to O                                  m
2–3            own velocity                                                m/s
4 + 7k + 0–1   slot k: relative position r_j − r_i of the k-th nearest     m
               perceived agent (within ρ_s, A2)
4 + 7k + 2–3   slot k: relative velocity v_j − v_i                         m/s
4 + 7k + 4     slot k: alert bit received from that agent (§5.3.5)         0/1
4 + 7k + 5     slot k: intruder flag — 0 a guardian (a member of the       0/½/1
               swarm), ½ an intruder perceived but not recognised, 1 an
               intruder recognised: it came within ρ_p (A3), and the flag
               is kept while it stays within ρ_s
4 + 7k + 6     slot k: mask (1 = a perceived agent fills the slot)         0/1
4 + 7K + 2m    in flight m (``observe_in_flight``, D = d = τ/dt of the     ū_P
+ 0–1          latency, else D = 0): the command the guardian sent that
               is applied m + 1 steps from now (m = 0 the oldest), a/ū_P
=============  ==========================================================  ======

Slots are ordered nearest first; empty slots are all zeros. An intruder that is perceived but
not yet recognised (flag ½) is not a member of the swarm: the swarming forces range over the
guardians only (docs/model.md's reading of (5.16)), and only a recognised one (flag 1) is pursued
(A3). It stays in the observation, so that a learner may use what it perceives. Agents out of
the game fill no slot, already in the observations of the step they leave: a guardian that
captured (it left with its intruder), that intruder, an intruder that has gone. The
capturer's own last observation has no slot filled.

With an actuation latency of d steps (§5.4.1) the accelerations of the next d steps were
commanded already: they are part of the state, and an observation without them is not Markov.
``observe_in_flight`` appends them (zeros before an episode's first d commands, as the latency
buffer holds); the first 4 + 7K entries are the same as without, so a policy that reads them
through :func:`unpack` (told D) acts the same on either layout. The length alone does not say
K and D apart: :func:`unpack` takes D (``in_flight``, a config's ``in_flight_steps``).

Action: [a_x, a_y] in [−1, 1]², scaled by ū_P and saturated to ‖a‖ ≤ ū_P keeping its direction
(5.19); with the alert channel on, a third entry whose sign is the alert bit (> 0: alerted).

Intruder observation (size 6 + 7K_T), inertial frame:

=============  ==========================================================  ======
index          meaning                                                     units
=============  ==========================================================  ======
0–1            position of O relative to the intruder (direction × range)  m
2–3            own velocity                                                m/s
4              active: in the game (appeared, not captured, not gone)      0/1
5              intruded: has reached O                                     0/1
6 + 7k + 0–1   slot k: relative position of the k-th nearest agent within  m
               the intruder's sensing range (guardians and teammates)
6 + 7k + 2–3   slot k: relative velocity                                   m/s
6 + 7k + 4     slot k: guardian flag                                       0/1
6 + 7k + 5     slot k: teammate flag                                       0/1
6 + 7k + 6     slot k: mask                                                0/1
=============  ==========================================================  ======

Intruder action: [a_x, a_y] in [−1, 1]², scaled by ū_T and saturated to ‖a‖ ≤ ū_T; the speed
is then limited to v_T.

Both observations are float32 (:data:`OBS_DTYPE`) from the core on, as the faces' spaces declare:
every policy, scripted or learned, through the core or a face, reads the same numbers. The state
itself (positions, velocities, the integration) stays float64.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

OWN_SIZE = 4
SLOT_SIZE = 7
#: Entries per command in flight (a planar acceleration).
IN_FLIGHT_SIZE = 2
#: dtype of the guardian and intruder observations, the faces' spaces' own. Half the bytes of
#: float64: at B = 8,192 the guardians' buffer is 24 MB a step instead of 48 MB.
OBS_DTYPE = np.float32
INTRUDER_OWN_SIZE = 6
INTRUDER_ACT_SIZE = 2
#: Values of a guardian slot's intruder flag.
PERCEIVED_INTRUDER = 0.5
RECOGNISED_INTRUDER = 1.0


class GuardianObservation(NamedTuple):
    """Named views into observations shaped (..., 4 + 7K + 2D)."""

    own_pos: np.ndarray  # (..., 2)
    own_vel: np.ndarray  # (..., 2)
    rel_pos: np.ndarray  # (..., K, 2)
    rel_vel: np.ndarray  # (..., K, 2)
    alert: np.ndarray  # (..., K)
    intruder: np.ndarray  # (..., K)
    mask: np.ndarray  # (..., K)
    in_flight: np.ndarray  # (..., D, 2): commands a/ū_P not yet applied, oldest first

    @property
    def recognised(self) -> np.ndarray:
        """(..., K) bool: the slot holds a recognised intruder (A3), the one to pursue."""
        return (self.intruder > 0.75) & (self.mask > 0.5)

    @property
    def swarm_mates(self) -> np.ndarray:
        """(..., K) bool: the slot holds a guardian, a neighbour in the swarming forces."""
        return (self.intruder < 0.25) & (self.mask > 0.5)


def observation_size(k_neighbors: int, in_flight: int = 0) -> int:
    """Length of a guardian's observation with K neighbour slots and D commands in flight."""
    return OWN_SIZE + SLOT_SIZE * k_neighbors + IN_FLIGHT_SIZE * in_flight


def slots_end(k_neighbors: int) -> int:
    """Index where the neighbour slots end (and the commands in flight, if any, begin)."""
    return OWN_SIZE + SLOT_SIZE * k_neighbors


def action_size(alert: bool) -> int:
    """2 (acceleration) or 3 (acceleration and the alert bit)."""
    return 3 if alert else 2


def num_slots(obs: np.ndarray, in_flight: int = 0) -> int:
    """K, read from an observation's length given its D = ``in_flight`` commands in flight."""
    if isinstance(in_flight, (bool, np.bool_)) or int(in_flight) != in_flight or in_flight < 0:
        raise ValueError(f"in_flight={in_flight!r} must be an integer >= 0 (the commands in "
                         "flight, a config's in_flight_steps)")
    k, rest = divmod(obs.shape[-1] - OWN_SIZE - IN_FLIGHT_SIZE * int(in_flight), SLOT_SIZE)
    if rest or k < 0:
        raise ValueError(f"observation length {obs.shape[-1]} is not 4 + 7K + 2D with "
                         f"in_flight=D={in_flight}")
    return k


def unpack(obs: np.ndarray, in_flight: int = 0) -> GuardianObservation:
    """Split observations (..., 4 + 7K + 2D) into named arrays (views, no copy); D =
    ``in_flight``, the config's ``in_flight_steps`` (0: the layout without them)."""
    obs = np.asarray(obs)
    k = num_slots(obs, in_flight)
    end = slots_end(k)
    slots = obs[..., OWN_SIZE:end].reshape(obs.shape[:-1] + (k, SLOT_SIZE))
    flight = obs[..., end:].reshape(obs.shape[:-1] + (int(in_flight), IN_FLIGHT_SIZE))
    return GuardianObservation(
        own_pos=obs[..., 0:2], own_vel=obs[..., 2:4], rel_pos=slots[..., 0:2],
        rel_vel=slots[..., 2:4], alert=slots[..., 4], intruder=slots[..., 5], mask=slots[..., 6],
        in_flight=flight)


def pack(own_pos: np.ndarray, own_vel: np.ndarray, rel_pos: np.ndarray, rel_vel: np.ndarray,
         alert: np.ndarray, intruder: np.ndarray, mask: np.ndarray,
         in_flight: np.ndarray | None = None) -> np.ndarray:
    """Inverse of :func:`unpack`: build observations (..., 4 + 7K + 2D) (``in_flight``
    (..., D, 2), None for D = 0)."""
    slots = np.concatenate([rel_pos, rel_vel, alert[..., None], intruder[..., None],
                            mask[..., None]], axis=-1)
    flat = slots.reshape(slots.shape[:-2] + (-1,))
    parts = [own_pos, own_vel, flat]
    if in_flight is not None:
        parts.append(in_flight.reshape(in_flight.shape[:-2] + (-1,)))
    return np.concatenate(parts, axis=-1)


class IntruderObservation(NamedTuple):
    """Named views into intruder observations shaped (..., 6 + 7K_T)."""

    to_origin: np.ndarray  # (..., 2)
    own_vel: np.ndarray  # (..., 2)
    active: np.ndarray  # (...)
    intruded: np.ndarray  # (...)
    rel_pos: np.ndarray  # (..., K, 2)
    rel_vel: np.ndarray  # (..., K, 2)
    guardian: np.ndarray  # (..., K)
    teammate: np.ndarray  # (..., K)
    mask: np.ndarray  # (..., K)


def intruder_observation_size(k_neighbors: int) -> int:
    """Length of an intruder's observation with K_T neighbour slots."""
    return INTRUDER_OWN_SIZE + SLOT_SIZE * k_neighbors


def unpack_intruder(obs: np.ndarray) -> IntruderObservation:
    """Split intruder observations (..., 6 + 7K_T) into named arrays (views, no copy)."""
    obs = np.asarray(obs)
    k, rest = divmod(obs.shape[-1] - INTRUDER_OWN_SIZE, SLOT_SIZE)
    if rest or k < 0:
        raise ValueError(f"intruder observation length {obs.shape[-1]} is not 6 + 7K")
    slots = obs[..., INTRUDER_OWN_SIZE:].reshape(obs.shape[:-1] + (k, SLOT_SIZE))
    return IntruderObservation(
        to_origin=obs[..., 0:2], own_vel=obs[..., 2:4], active=obs[..., 4], intruded=obs[..., 5],
        rel_pos=slots[..., 0:2], rel_vel=slots[..., 2:4], guardian=slots[..., 4],
        teammate=slots[..., 5], mask=slots[..., 6])
