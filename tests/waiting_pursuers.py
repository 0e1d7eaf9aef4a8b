"""A minimal guardian policy for the tests: wait, then pursue the recognised intruder."""

import collections

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.core import saturate_norm
from mozzie_envs.guardians import layout

B_GAIN = 8.0  # an over-damped pursuit gain b (§5.2.2)


def pursuit_policy(cfg, law="pursuit"):
    """Guardians that wait at rest and, once one recognises an intruder, use (5.5) with β*
    (A.3) — or, for ``law="bang"``, full acceleration toward the intruder's velocity until it
    is matched, the easiest case of Prop. 5.1's proof (and of Γ′, (5.28)). With the alert
    channel on, they stay silent.

    Under an actuation latency of d steps the bang law counts the d commands still on their
    way (a Smith predictor): matching the velocity seen now would keep accelerating for τ
    past the match, overshoot v_T by ū_Pτ and catch up again an intruder that had escaped."""
    c = cfg.certificate_gain
    pending = collections.deque(maxlen=cfg.delay)  # commands sent, not yet applied

    def act(obs):
        view = layout.unpack(obs)
        flagged = view.recognised
        slot = np.argmax(flagged, axis=-1)[..., None, None]
        r = np.take_along_axis(view.rel_pos, slot, axis=-2)[..., 0, :]
        v = np.take_along_axis(view.rel_vel, slot, axis=-2)[..., 0, :]
        if law == "pursuit":
            force = analysis.pursuit_force(r, v, c, B_GAIN, cfg.accel_limit)
        else:  # match the intruder's velocity as fast as the bound allows (dead-beat)
            coming = cfg.dt * sum(pending) if pending else 0.0
            force = saturate_norm((v - coming) / cfg.dt, cfg.accel_limit)
        action = np.where(flagged.any(-1)[..., None], force / cfg.accel_limit, 0.0)
        if cfg.delay:
            pending.append(action * cfg.accel_limit)
        if cfg.alert:
            action = np.concatenate([action, -np.ones(action.shape[:-1] + (1,))], axis=-1)
        return action

    return act
