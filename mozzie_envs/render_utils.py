"""Helpers shared by the renderers: lazy pygame import and window handling."""

from __future__ import annotations

import os

import numpy as np

RENDER_MODES = ("human", "rgb_array")


def import_pygame(render_mode: str):
    """Import pygame on first use (training never needs it); headless for "rgb_array"."""
    if render_mode == "rgb_array":
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        import pygame
    except ImportError as err:
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            'pygame is needed to render: pip install "mozzie-envs[render]"') from err
    return pygame


class Window:
    """Shows surfaces in a window ("human") or returns them as RGB arrays ("rgb_array")."""

    def __init__(self, render_mode: str, size: int, fps: int):
        self.render_mode, self.size, self.fps = render_mode, size, fps
        self._screen = None
        self._clock = None

    def show(self, pygame, surface) -> np.ndarray | None:
        """Return the frame (H, W, 3) in "rgb_array" mode; draw it in a window otherwise."""
        if self.render_mode == "rgb_array":
            return np.transpose(pygame.surfarray.array3d(surface), (1, 0, 2)).copy()
        if self._screen is None:
            pygame.display.init()
            self._screen = pygame.display.set_mode((self.size, self.size))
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
