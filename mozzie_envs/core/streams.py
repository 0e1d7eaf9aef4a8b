"""Per-environment random streams for a batch, drawn in chunks so the hot path has no loop.

Each environment owns one ``numpy.random.Generator`` per purpose (noise, target maneuver, …),
seeded from its own ``SeedSequence``. Draws are taken a chunk at a time per environment, so
environment b of a batch consumes exactly the numbers a single environment seeded the same way
would: a batch of B equals B single environments step for step. Refilling a chunk loops over the
environments once every ``chunk`` steps, which keeps the per-step cost a single gather.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

DEFAULT_CHUNK = 128


class ChunkedStream:
    """Standard-normal or uniform[0, 1) draws of shape ``dim`` for each environment of a batch."""

    def __init__(self, num_envs: int, dim: tuple[int, ...], kind: str = "normal",
                 chunk: int = DEFAULT_CHUNK):
        if kind not in ("normal", "uniform"):
            raise ValueError(f"stream kind={kind!r} must be 'normal' or 'uniform'")
        self.kind = kind
        self.dim = tuple(dim)
        self.chunk = chunk
        self._generators: list[np.random.Generator | None] = [None] * num_envs
        self._buffer = np.zeros((num_envs, chunk) + self.dim)
        self._index = np.full(num_envs, chunk, dtype=np.int64)
        self._rows = np.arange(num_envs)

    def seed(self, generators: Sequence[np.random.Generator],
             envs: np.ndarray | None = None) -> None:
        """Give environments ``envs`` (default: all) new generators and discard their buffers."""
        envs = self._rows if envs is None else np.asarray(envs)
        for b, gen in zip(envs, generators, strict=True):
            self._generators[b] = gen
        self._index[envs] = self.chunk

    def draw(self, active: np.ndarray | None = None) -> np.ndarray:
        """One draw per environment, shaped ``(B,) + dim``.

        Only environments where ``active`` is True consume their draw; the others get the value
        they will draw next (callers ignore it).
        """
        empty = np.flatnonzero(self._index >= self.chunk)
        if empty.size:
            self._refill(empty)
        out = self._buffer[self._rows, self._index]
        if active is None:
            self._index += 1
        else:
            self._index += active
        return out

    def _refill(self, envs: np.ndarray) -> None:
        shape = (self.chunk,) + self.dim
        for b in envs:
            gen = self._generators[b]
            if gen is None:
                raise RuntimeError("random stream used before reset(); call reset() first")
            normal = self.kind == "normal"
            self._buffer[b] = gen.standard_normal(shape) if normal else gen.random(shape)
        self._index[envs] = 0
