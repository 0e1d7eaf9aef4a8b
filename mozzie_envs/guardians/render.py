"""Drawing the guardians task with pygame from the batch's state (imported lazily).

Guardians are blue (orange while alerted, with a line to the intruder they have locked), each
with its ranges ρ_s (thin) and ρ_p (dashed look: lighter); intruders are red with their path;
O is the black cross.
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.validation import require_choice
from mozzie_envs.render_utils import RENDER_MODES, Window, import_pygame

SIZE = 560


class GuardiansRenderer:
    """Renders environment 0 of a :class:`GuardiansBatch`."""

    def __init__(self, render_mode: str, config, fps: int):
        require_choice("render_mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode
        self.config = config
        self._window = Window(render_mode, SIZE, fps)

    def render(self, batch, env: int = 0) -> np.ndarray | None:
        """Draw the current state: an RGB array (H, W, 3), or a window in "human" mode."""
        pygame = import_pygame(self.render_mode)
        cfg, NP = self.config, batch.n_guardians
        extent = max(3.0, 1.1 * float(np.max(np.abs(batch.pos[env, :NP]))) + cfg.rho_s)
        scale = SIZE / (2 * extent)

        def px(p):
            return int(SIZE / 2 + p[0] * scale), int(SIZE / 2 - p[1] * scale)

        surface = pygame.Surface((SIZE, SIZE))
        surface.fill((250, 250, 250))
        for start, velocity in zip(batch.intruder_start[env], batch.intruder_velocity[env],
                                   strict=True):
            far = start + velocity / max(np.linalg.norm(velocity), 1e-9) * 4 * extent
            pygame.draw.line(surface, (240, 190, 190), px(start), px(far), 1)
        o = px((0.0, 0.0))
        pygame.draw.line(surface, (0, 0, 0), (o[0] - 6, o[1]), (o[0] + 6, o[1]), 2)
        pygame.draw.line(surface, (0, 0, 0), (o[0], o[1] - 6), (o[0], o[1] + 6), 2)
        present = batch.present[env]
        for i in range(NP):
            p = batch.pos[env, i]
            alerted = bool(batch.alert_sent[env, i])
            colour = (230, 140, 30) if alerted else (40, 90, 200)
            pygame.draw.circle(surface, (200, 210, 235), px(p), max(1, int(cfg.rho_s * scale)), 1)
            pygame.draw.circle(surface, (150, 170, 225), px(p), max(1, int(cfg.rho_p * scale)), 1)
            pygame.draw.circle(surface, colour, px(p), 5)
            for j in np.flatnonzero(batch.lock[env, i]):
                pygame.draw.line(surface, (200, 50, 50), px(p), px(batch.pos[env, NP + j]), 2)
        for j in np.flatnonzero(present):
            pygame.draw.circle(surface, (200, 50, 50), px(batch.pos[env, NP + j]), 6)
        return self._window.show(pygame, surface)

    def close(self) -> None:
        """Close the window, if one was opened."""
        self._window.close()
