"""Stale: version 0 of this environment; use :mod:`mozzie_envs.guardians_v1`.

Its entry points raise ``DeprecatedEnv`` (PettingZoo's stale-version error); the v1 module's
'Version History' lists what changed.
"""

from mozzie_envs.registration import stale_entry_point

env = raw_env = parallel_env = stale_entry_point("guardians", 0, 1)

__all__ = ["env", "parallel_env", "raw_env"]
