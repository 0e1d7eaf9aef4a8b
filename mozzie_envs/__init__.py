"""mozzie: mosquito-inspired pursuit and guardian-swarm environments for RL.

Importing the package registers its environments with Gymnasium (``mozzie/Pursuit-v0``) and
PettingZoo (``mozzie/pursuit-v0``, ``mozzie/guardians-v1``,
``mozzie/guardians_vs_intruders-v1``).
"""

__version__ = "0.1.0"

from mozzie_envs.registration import register_all  # noqa: E402

register_all()

__all__ = ["__version__"]
