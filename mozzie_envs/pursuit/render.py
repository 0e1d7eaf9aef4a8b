"""Drawing a pursuit episode with pygame from a snapshot of positions (imported lazily)."""

from __future__ import annotations

from collections import deque

import numpy as np

from mozzie_envs.core.validation import require_choice
from mozzie_envs.render_utils import RENDER_MODES, Window, import_pygame

SIZE = 480
TRAIL = 400


class PursuitRenderer:
    """Keeps a trail of positions and draws pursuer (blue), target (red) and the range r0."""

    def __init__(self, render_mode: str, capture_radius: float, fps: int):
        require_choice("render_mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode
        self.capture_radius = capture_radius
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL)
        self._window = Window(render_mode, SIZE, fps)

    def reset(self) -> None:
        """Forget the trail (a new episode)."""
        self.trail.clear()

    def record(self, positions: np.ndarray) -> None:
        """Remember the positions (2, 2) of [pursuer, target] for the trail."""
        self.trail.append(np.array(positions, dtype=float))

    def render(self, batch=None) -> np.ndarray | None:
        """Draw the last recorded frame: an RGB array (H, W, 3), or a window in "human" mode.

        (``batch`` is accepted for the faces' common interface; the trail is what is drawn.)"""
        pygame = import_pygame(self.render_mode)
        surface = pygame.Surface((SIZE, SIZE))
        surface.fill((250, 250, 250))
        if self.trail:
            points = np.array(self.trail)
            centre = points[-1].mean(axis=0)
            extent = max(2.0, 1.2 * float(np.max(np.abs(points - centre))))
            scale = SIZE / (2 * extent)

            def to_px(p):
                q = (np.asarray(p) - centre) * scale
                return int(SIZE / 2 + q[0]), int(SIZE / 2 - q[1])

            for agent, colour in ((0, (40, 90, 200)), (1, (200, 50, 50))):
                path = [to_px(p[agent]) for p in points]
                if len(path) > 1:
                    pygame.draw.lines(surface, colour, False, path, 2)
                pygame.draw.circle(surface, colour, to_px(points[-1][agent]), 6)
            radius = max(1, int(self.capture_radius * scale))
            pygame.draw.circle(surface, (120, 120, 120), to_px(points[-1][0]), radius, 1)
        return self._window.show(pygame, surface)

    def close(self) -> None:
        """Close the window, if one was opened."""
        self._window.close()
