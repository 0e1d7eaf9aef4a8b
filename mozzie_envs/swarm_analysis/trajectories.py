"""Trajectories of a swarm: N agents × T frames × 2 or 3 dimensions at a frame interval.

The toolkit's functions take :class:`Trajectories` (or plain arrays). Missing data (an agent out of
the cameras' view) is NaN; everything computed from a NaN frame is NaN, never a silent number.

CSV layout (:func:`read_csv`, :func:`write_csv`): one row per agent and frame, a header naming the
columns, ``agent,frame,x,y,vx,vy`` in 2-D or ``agent,frame,x,y,z,vx,vy,vz`` in 3-D (extra columns
are ignored); ``agent`` any label, ``frame`` an integer frame index (frames may start anywhere and
have gaps: a frame no agent has is NaN for all). The frame interval is not in the file: pass it.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Trajectories", "read_csv", "write_csv", "csv_text", "unit_vectors",
           "central_difference"]

_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Trajectories:
    """Positions and velocities (N, T, D), D = 2 or 3, sampled every ``dt`` seconds.

    ``agents``: a label per agent (default 0..N−1). Raises ValueError naming the field for a bad
    shape, a dimension other than 2 or 3, ``dt`` not positive and finite, or infinite values.
    """

    positions: np.ndarray
    velocities: np.ndarray
    dt: float
    agents: tuple = field(default=())

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=float)
        vel = np.asarray(self.velocities, dtype=float)
        for name, value in (("positions", pos), ("velocities", vel)):
            if value.ndim != 3 or value.shape[-1] not in (2, 3):
                raise ValueError(f"{name} has shape {value.shape}; it must be (N, T, 2) or "
                                 "(N, T, 3)")
            if np.isinf(value).any():
                raise ValueError(f"{name} holds infinite values; missing data must be NaN")
        if pos.shape != vel.shape:
            raise ValueError(f"positions {pos.shape} and velocities {vel.shape} must have the "
                             "same shape")
        if not (isinstance(self.dt, (int, float, np.floating)) and np.isfinite(self.dt)
                and self.dt > 0):
            raise ValueError(f"dt={self.dt!r} must be a positive, finite frame interval (s)")
        agents = tuple(self.agents) if len(self.agents) else tuple(range(pos.shape[0]))
        if len(agents) != pos.shape[0]:
            raise ValueError(f"agents has {len(agents)} labels for {pos.shape[0]} agents")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "velocities", vel)
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "agents", agents)

    @property
    def n_agents(self) -> int:
        """N."""
        return self.positions.shape[0]

    @property
    def n_frames(self) -> int:
        """T."""
        return self.positions.shape[1]

    @property
    def present(self) -> np.ndarray:
        """(N, T) bool: the agent's position and velocity are known at that frame."""
        return (np.isfinite(self.positions).all(-1) & np.isfinite(self.velocities).all(-1))

    @classmethod
    def from_positions(cls, positions: np.ndarray, dt: float, agents: tuple = ()
                       ) -> Trajectories:
        """Velocities from positions by central differences (one-sided at the ends), as the
        tracking data's velocities are (3.2)'s differences of its positions."""
        pos = np.asarray(positions, dtype=float)
        return cls(pos, central_difference(pos, dt), dt, agents)


def central_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """d x / dt along axis 1 (frames): (x(n+1) − x(n−1)) / 2Δt inside (3.2), one-sided at the
    two ends (NaN where a neighbour frame is NaN)."""
    x = np.asarray(x, dtype=float)
    if x.shape[1] < 2:
        raise ValueError(f"central_difference needs at least 2 frames, not {x.shape[1]}")
    return np.gradient(x, dt, axis=1)


def unit_vectors(v: np.ndarray) -> np.ndarray:
    """v / ‖v‖ along the last axis; NaN where v is NaN or zero (no direction of motion)."""
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, v / norm, np.nan)


def read_csv(path: str | Path, dt: float) -> Trajectories:
    """Trajectories from a CSV file in the module's layout (see the module docstring).

    Raises ValueError naming the file and line for a missing column, a non-numeric value or a
    repeated (agent, frame) row."""
    path = Path(path)
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        dims = 3 if {"z", "vz"} <= set(header) else 2
        needed = ["agent", "frame", *_AXES[:dims], *(f"v{a}" for a in _AXES[:dims])]
        missing = [c for c in needed if c not in header]
        if missing:
            raise ValueError(f"{path}: columns {missing} are missing; the layout is "
                             f"{','.join(needed)}")
        rows = []
        for line, row in enumerate(reader, start=2):
            try:
                frame = int(row["frame"])
                values = [float(row[c]) for c in needed[2:]]
            except (TypeError, ValueError) as err:
                raise ValueError(f"{path}:{line}: {err}") from err
            rows.append((row["agent"], frame, values))
    if not rows:
        raise ValueError(f"{path}: no data rows")
    agents = sorted({r[0] for r in rows}, key=_label_order)
    index = {a: i for i, a in enumerate(agents)}
    first = min(r[1] for r in rows)
    n_frames = max(r[1] for r in rows) - first + 1
    data = np.full((len(agents), n_frames, 2 * dims), np.nan)
    seen = np.zeros((len(agents), n_frames), bool)
    for agent, frame, values in rows:
        i, t = index[agent], frame - first
        if seen[i, t]:
            raise ValueError(f"{path}: agent {agent!r} has frame {frame} twice")
        seen[i, t] = True
        data[i, t] = values
    return Trajectories(data[..., :dims], data[..., dims:], dt, tuple(agents))


def _label_order(label: str) -> tuple:
    """Numeric labels in numeric order, then the others alphabetically."""
    try:
        return (0, float(label), "")
    except ValueError:
        return (1, 0.0, label)


def csv_text(trajectories: Trajectories) -> str:
    """``trajectories`` in the module's CSV layout (frames with NaN are left out)."""
    dims = trajectories.positions.shape[-1]
    header = ["agent", "frame", *_AXES[:dims], *(f"v{a}" for a in _AXES[:dims])]
    lines = [",".join(header)]
    present = trajectories.present
    for i, agent in enumerate(trajectories.agents):
        for t in np.flatnonzero(present[i]):
            values = np.concatenate([trajectories.positions[i, t], trajectories.velocities[i, t]])
            lines.append(",".join([str(agent), str(int(t)), *(repr(float(v)) for v in values)]))
    return "\n".join(lines) + "\n"


def write_csv(trajectories: Trajectories, path: str | Path) -> Path:
    """Write :func:`csv_text` to ``path`` atomically (temporary file, then rename)."""
    from mozzie_eval.common.io import write_text_atomic  # the project's one atomic writer

    return write_text_atomic(Path(path), csv_text(trajectories))
