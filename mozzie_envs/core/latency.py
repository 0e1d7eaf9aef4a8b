"""Actuation latency: the acceleration applied at step k is the one commanded at step k − d."""

from __future__ import annotations

import numpy as np

#: How far τ/dt may be from a whole number of steps (floating-point error of τ and dt).
STEP_TOLERANCE = 1e-6


def delay_steps(latency: float, dt: float) -> int:
    """Whole-step delay d = τ/dt of an actuation latency τ (§5.4.1); τ must be a whole number of
    steps (within :data:`STEP_TOLERANCE`), else ValueError.

    Rounding would run another delay than the one named (0.17 s at dt = 0.02 s is 8.5 steps:
    Python's round gives 0.16 s, ceil 0.18 s), and the delay is what Γ′ (5.28) measures; a
    fractional delay would blend two commands within a step, which a whole-step command
    pipeline does not do. So choose a dt that divides τ: dt = 0.01 s for §5.4.1's 170 ms.
    """
    steps = latency / dt
    whole = round(steps)
    if abs(steps - whole) > STEP_TOLERANCE:
        raise ValueError(f"latency={latency!r} must be a whole number of steps of dt={dt!r} "
                         f"(it is {steps:.6g} steps); choose a dt that divides it")
    return int(whole)


class LatencyBuffer:
    """A ring buffer of the last ``d`` commands for a batch, shaped ``(B, N, 2)`` per entry.

    Before the first command of an episode the buffer holds zeros: a vehicle that has not yet
    received a command applies no acceleration (it coasts) for its first d steps.
    """

    def __init__(self, delay: int, shape: tuple[int, ...]):
        if delay < 0:
            raise ValueError(f"latency delay={delay} steps must be >= 0")
        self.delay = delay
        self._buffer = np.zeros((delay,) + tuple(shape))
        self._head = 0

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Clear the pending commands of all environments, or of those where ``mask`` is True."""
        if mask is None:
            self._buffer[...] = 0.0
        else:
            self._buffer[:, mask] = 0.0

    def in_flight(self, out: np.ndarray | None = None, scale: float = 1.0) -> np.ndarray:
        """The d commands stored and not yet applied, divided by ``scale``, oldest first (the
        one applied at the next step is entry 0): shaped ``shape[:-1] + (d, shape[-1])``,
        written into ``out`` (any dtype; a new float64 array if None) and returned.

        Between two steps these are the whole memory of the delay: with them the state of the
        delayed system is known (the accelerations of the next d steps are decided)."""
        d, head = self.delay, self._head
        shape = self._buffer.shape[1:-1] + (d, self._buffer.shape[-1])
        if out is None:
            out = np.empty(shape)
        elif out.shape != shape:
            raise ValueError(f"out shaped {out.shape} must be {shape} (the commands in flight)")
        if d:  # the ring from its head (the oldest) on, then from its start
            np.divide(np.moveaxis(self._buffer[head:], 0, -2), scale, out=out[..., :d - head, :])
            np.divide(np.moveaxis(self._buffer[:head], 0, -2), scale, out=out[..., d - head:, :])
        return out

    def push(self, command: np.ndarray) -> np.ndarray:
        """Store this step's command and return the one to apply now (commanded d steps ago)."""
        if self.delay == 0:
            return command
        applied = self._buffer[self._head].copy()
        self._buffer[self._head] = command
        self._head = (self._head + 1) % self.delay
        return applied
