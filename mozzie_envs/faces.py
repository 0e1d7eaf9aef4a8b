"""What the single-environment faces share: rendering hooks and the global state."""

from __future__ import annotations

import numpy as np
from gymnasium import logger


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
