"""Drawing a pursuit episode with pygame from a snapshot of positions (imported lazily)."""

from __future__ import annotations

import os
from collections import deque

import numpy as np

from mozzie_envs.core.validation import require_choice

RENDER_MODES = ("human", "rgb_array")
SIZE = 480
TRAIL = 400


class PursuitRenderer:
    """Keeps a trail of positions and draws pursuer (blue), target (red) and the range r0."""

    def __init__(self, render_mode: str, capture_radius: float, fps: int):
        require_choice("render_mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode
        self.capture_radius = capture_radius
        self.fps = fps
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL)
        self._screen = None
        self._clock = None

    def reset(self) -> None:
        """Forget the trail (a new episode)."""
        self.trail.clear()

    def record(self, positions: np.ndarray) -> None:
        """Remember the positions (2, 2) of [pursuer, target] for the trail."""
        self.trail.append(np.array(positions, dtype=float))

    def render(self) -> np.ndarray | None:
        """Draw the last recorded frame: an RGB array (H, W, 3), or a window in "human" mode."""
        pygame = _import_pygame(self.render_mode)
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
        if self.render_mode == "rgb_array":
            return np.transpose(pygame.surfarray.array3d(surface), (1, 0, 2)).copy()
        if self._screen is None:
            pygame.display.init()
            self._screen = pygame.display.set_mode((SIZE, SIZE))
            self._clock = pygame.time.Clock()
        self._screen.blit(surface, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.fps)
        return None

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._screen is not None:
            import pygame

            pygame.display.quit()
            self._screen = None


def _import_pygame(render_mode: str):
    if render_mode == "rgb_array":
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        import pygame
    except ImportError as err:
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            'pygame is needed to render: pip install "mozzie-envs[render]"') from err
    return pygame
