"""Atomic result writers: a reader never sees a half-written file.

Each writer puts the content in a temporary file in the destination's directory (so the final
``os.replace`` is a same-filesystem rename, which POSIX makes atomic) and then renames it over the
destination. On any error the temporary file is removed and the destination is left untouched.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

#: Mode of new result files: mkstemp creates 0600, which would hide results from other users.
_NEW_FILE_MODE = 0o644


@contextlib.contextmanager
def _atomic_target(path: str | os.PathLike, mode: str) -> Iterator[IO]:
    """Yield an open temporary file next to ``path``; rename it over ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        # Keep the permissions of a file being replaced; new files get the usual 0644.
        os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else _NEW_FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with _atomic_target(path, "w") as handle:
        handle.write(text)
    return Path(path)


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with _atomic_target(path, "wb") as handle:
        handle.write(data)
    return Path(path)


def write_with_atomic(path: str | os.PathLike, writer: Callable[[IO[bytes]], Any]) -> Path:
    """Let ``writer(binary_file)`` fill ``path`` atomically (e.g. ``fig.savefig``)."""
    with _atomic_target(path, "wb") as handle:
        writer(handle)
    return Path(path)


def new_figure(**kwargs: Any) -> Any:
    """A matplotlib Figure on an Agg canvas: no pyplot, no display, no global backend switch."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_figure_atomic(fig: Any, path: str | os.PathLike, **savefig_kwargs: Any) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix of ``path``."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return write_with_atomic(path, lambda handle: fig.savefig(handle, format=fmt,
                                                              **savefig_kwargs))


def to_jsonable(value: Any) -> Any:
    """Turn numpy values, tuples and paths into JSON types; non-finite floats become ``None``.

    Strict JSON has no NaN (e.g. the capture time of an episode without capture), so NaN and ±inf
    are written as ``null`` rather than as the non-standard tokens ``json`` would emit.
    """
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def write_json_atomic(path: str | os.PathLike, obj: Any, indent: int = 2) -> Path:
    """Write ``obj`` as strict JSON (see :func:`to_jsonable`) to ``path`` atomically."""
    text = json.dumps(to_jsonable(obj), indent=indent, allow_nan=False, sort_keys=False)
    return write_text_atomic(path, text + "\n")
