"""What the faces share: the AEC factories, rendering hooks and the global state."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import logger
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from mozzie_envs.core.validation import require_action_dict

Factory = Callable[..., Any]

#: Frames per second of the "human" render mode of every face.
RENDER_FPS = 25

#: The value an info reports for the time (or speed) of an event that has not happened (yet),
#: such as T_cap before a capture: infos hold finite numbers only, so that clients that turn
#: them into tensors (TorchRL, Tianshou, RLlib) accept them; read it with its flag (captured, …).
NOT_YET = -1.0


def finite(values: np.ndarray) -> np.ndarray:
    """``values`` with NaN (the cores' "not yet") replaced by :data:`NOT_YET`."""
    return np.where(np.isnan(values), NOT_YET, values)


def check_step_actions(agents: list[str], possible_agents: list[str], actions: Any,
                       agent_names: str) -> None:
    """What a parallel face's ``step`` checks first: an episode under way (RuntimeError), a
    mapping of actions (TypeError), no name outside ``possible_agents`` (ValueError, listing
    ``agent_names``) and an action for every live agent (ValueError naming the first without).
    Actions of agents that have left are ignored, as in PettingZoo's reference environments."""
    if not agents:
        raise RuntimeError("step() called before reset() or after the episode ended; "
                           "call reset() first")
    require_action_dict(actions)
    unknown = set(actions) - set(possible_agents)
    if unknown:
        raise ValueError(f"actions given for unknown agents {sorted(unknown)}; "
                         f"the agents are {agent_names}")
    missing = [a for a in agents if a not in actions]
    if missing:
        raise ValueError(f"no action given for agent {missing[0]!r}")


def parallel_metadata(name: str) -> dict[str, Any]:
    """PettingZoo ``metadata`` of a parallel-native face (a fresh dict, never shared)."""
    return {"name": name, "render_modes": ["human", "rgb_array"], "render_fps": RENDER_FPS,
            "is_parallelizable": True}


def aec_factories(parallel_env: Factory) -> tuple[Factory, Factory]:
    """PettingZoo's ``raw_env`` and ``env`` for a parallel-native environment factory.

    ``raw_env(**kw)`` is the AEC form without wrappers (agents act in turn; the simultaneous step
    happens after the last); ``env(**kw)`` adds the order enforcing that ``env()`` functions have.
    """

    def raw_env(**kwargs: Any) -> parallel_to_aec_wrapper:
        """The AEC form without wrappers; keywords as for ``parallel_env``."""
        return parallel_to_aec_wrapper(parallel_env(**kwargs))

    def env(**kwargs: Any) -> OrderEnforcingWrapper:
        """The AEC form, order-enforced; keywords as for ``parallel_env``."""
        return OrderEnforcingWrapper(raw_env(**kwargs))

    return raw_env, env


class RenderedFace:
    """``render()``/``close()`` of a face that keeps an optional renderer in ``self._renderer``
    and its batched core (B = 1) in ``self._batch``."""

    def render(self):
        """An RGB frame in "rgb_array" mode, a window in "human" mode."""
        if self._renderer is None:
            logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        return self._renderer.render(self._batch)

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()


class StatefulFace(RenderedFace):
    """Adds PettingZoo's global ``state()``: positions then velocities of every particle."""

    def state(self) -> np.ndarray:
        """Global state: positions then velocities of every particle (m, m/s), float32."""
        b = self._batch
        return np.concatenate([b.pos[0].ravel(), b.vel[0].ravel()]).astype(np.float32)
