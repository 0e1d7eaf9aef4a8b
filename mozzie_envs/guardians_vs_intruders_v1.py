"""Guardians vs intruders, version 1: the two-team payoff game of §6.2.3.

The guardians environment (:mod:`mozzie_envs.guardians_v1`, whose docstring is the full
specification) with learning intruders ``intruder_0 … intruder_{N_T−1}`` beside the guardians
and the zero-sum payoff as rewards: defaults ``intruders="agents"``, ``reward="payoff"``,
``n_intruders=3``. Intruders are point masses with speed ≤ v_T and ‖a‖ ≤ ū_T
(``intruder_accel_limit``); they appear on their schedule (``intruder_schedule``, or drawn) and
then steer themselves. Their observation (:mod:`mozzie_envs.guardians.layout`): O's direction
and distance, own velocity, whether they are in the game and have intruded, and the guardians and
teammates within ``intruder_sense_range``.

Per team, paid as events happen: an intrusion earns the intruders V_int(t) (6.2), a capture costs
them η (Fig. 6.1); the guardians get the negative, so the returns are J_I and J_G = −J_I (6.1).
Every intruder in the game is paid the team's reward (``intruder_credit="team"``); with
``intruder_credit="own"`` each is paid its own events only, so its return is its J_i (6.1)
(a learner's credit: a shared reward pays an intruder that lingers for its teammates'
intrusions). The guardians' rewards and the metrics are the same under both.
Capture: these intruders accelerate, which the certificate of Prop. 5.2 (5.6) assumes they do
not, so the default criterion is "hold" (Definition 5.1): a guardian that keeps its intruder
within ρ_s for ``hold_time`` captures it, dated at the start of the hold. It is paid (−η) when
confirmed; an intrusion during a hold so confirmed came after the capture, so it was no
successful intrusion (Fig. 6.1: J_i = −η) and the V_int paid for it is taken back with the −η.
``capture="robust"`` (V < ½(ρ_s − ū_T/c)², valid for ū_T < cρ_s) is the certificate form.
A guardian that captures leaves the swarm with its intruder (§5.3.4); leaving agents are removed
from ``agents`` with ``terminated=True``; actions still given for them are ignored. The
horizon is ``max_time`` (s) or, PettingZoo's way, ``max_cycles`` (steps). The scripted
strategies of :mod:`mozzie_envs.guardians.intruders` act through the same observations and
actions.

Version History
    v0: initial release.
    v1: the guardian model of :mod:`mozzie_envs.guardians_v1` v1 (see its Version History);
    ``guardians_vs_intruders_v0`` now raises DeprecatedEnv.
"""

from __future__ import annotations

from typing import Any

from mozzie_envs.faces import aec_factories
from mozzie_envs.guardians.parallel import GuardiansParallelEnv

DEFAULTS = {"intruders": "agents", "reward": "payoff", "n_intruders": 3}


def parallel_env(**kwargs: Any) -> GuardiansParallelEnv:
    """Both teams as agents; keywords are :class:`GuardiansConfig` fields (defaults above)."""
    if kwargs.get("config") is None:
        kwargs = {**DEFAULTS, **kwargs}
    return GuardiansParallelEnv(**kwargs)


raw_env, env = aec_factories(parallel_env)

__all__ = ["DEFAULTS", "env", "parallel_env", "raw_env"]
