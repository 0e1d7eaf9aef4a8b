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

from mozzie_envs.core.validation import check_seed

DEFAULT_CHUNK = 128


def env_generators(seed: int | Sequence[int | None] | None, envs: np.ndarray, num_envs: int,
                   seeded: Sequence[bool], streams: int
                   ) -> tuple[np.ndarray, list[list[np.random.Generator]]]:
    """New random generators for the environments ``envs`` of a batch at reset.

    An integer ``seed`` gives environment b the seed ``seed + b`` (Gymnasium's vector
    convention); a sequence gives one seed per environment (None: keep its streams). Without a
    seed an environment keeps its streams, and one never seeded (``seeded[b]`` False) draws fresh
    entropy. Each seeded environment's ``SeedSequence`` spawns ``streams`` independent children.
    Returns the environments that got new generators and, per stream, their generators.
    Seeds are checked by :func:`~mozzie_envs.core.validation.check_seed`.
    """
    seed = check_seed(seed, num_envs)
    if seed is None or isinstance(seed, int):
        per_env = {int(b): None if seed is None else seed + int(b) for b in envs}
    else:
        per_env = {int(b): seed[b] for b in envs}
    todo = [b for b, s in per_env.items() if s is not None or not seeded[b]]
    children = [np.random.SeedSequence(None if per_env[b] is None else int(per_env[b]))
                .spawn(streams) for b in todo]
    generators = [[np.random.default_rng(c[k]) for c in children] for k in range(streams)]
    return np.array(todo, dtype=np.int64), generators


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
