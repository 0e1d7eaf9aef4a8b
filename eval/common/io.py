"""Atomic result writers: a reader never sees a half-written file.

Each writer puts the content in a temporary file in the destination's directory (so the final
``os.replace`` is a same-filesystem rename, which POSIX makes atomic) and then renames it over the
destination. On any error the temporary file is removed and the destination is left untouched;
a process killed mid-write leaves its ``.<name>.<random>.tmp`` behind, which
:func:`remove_stale_temps` clears when a run starts or resumes.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

#: Mode of new result files: mkstemp creates 0600, which would hide results from other users.
_NEW_FILE_MODE = 0o644


#: Name pattern of the temporary files of :func:`_atomic_target` (``.<name>.<random>.tmp``).
_TEMP_GLOB = ".?*.*.tmp"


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
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError) and err.filename is None:
            # e.g. ENOSPC from write or fsync, which name no file: say which one it was.
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise


#: Free space below which :func:`check_output_dir` calls a file system full: a command would
#: compute for minutes and then fail to write its first result.
MIN_FREE_BYTES = 2**20


def check_output_dir(path: str | os.PathLike, name: str = "--out") -> Path:
    """Refuse, before any work, an output folder that cannot be written; returns it as a Path.

    ``path`` need not exist (the writers create it), but it must not be a file, nor lie under
    one, and the folder it is (or its nearest existing parent) must be writable, not on a
    read-only file system, and have at least :data:`MIN_FREE_BYTES` free. Creates nothing; a
    refusal is a ValueError naming ``name`` and the path (one line from the console scripts).
    """
    path = Path(path)
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        where = "is a file" if existing == path else f"lies under the file {existing}"
        raise ValueError(f"{name}={str(path)!r} {where}, not a folder")
    problem = None
    try:
        stats = os.statvfs(existing)
    except (AttributeError, OSError):  # pragma: no cover - non-POSIX: no such check
        stats = None
    if stats is not None and stats.f_flag & os.ST_RDONLY:
        problem = f"{existing} is on a read-only file system"
    elif not os.access(existing, os.W_OK | os.X_OK):
        problem = f"{existing} is not writable by this user (permission denied)"
    elif stats is not None and stats.f_bavail * stats.f_frsize < MIN_FREE_BYTES:
        problem = (f"the file system of {existing} is full "
                   f"({stats.f_bavail * stats.f_frsize:,} bytes free)")
    if problem:
        raise ValueError(f"{name}={str(path)!r} cannot be written: {problem}")
    return path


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


def remove_stale_temps(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporary files a killed writer left in ``folder`` (not in subfolders);
    returns them. Call it only where no other process is writing into ``folder``."""
    folder = Path(folder)
    stale = sorted(p for p in folder.glob(_TEMP_GLOB) if p.is_file()) if folder.is_dir() else []
    for path in stale:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    return stale


def read_json(path: str | os.PathLike, expect: type = dict) -> Any:
    """The JSON content of ``path``, which must be an ``expect`` (a dict by default).

    A truncated or malformed file, or one of the wrong shape, raises ``ValueError`` naming the
    file (never a bare ``JSONDecodeError``); a missing file raises ``FileNotFoundError``.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is truncated or damaged: not valid JSON ({err})") from err
    if not isinstance(data, expect):
        raise ValueError(f"{path} holds a {type(data).__name__} where a {expect.__name__} is "
                         "expected: not a file this program wrote")
    return data


def read_json_cache(path: str | os.PathLike) -> dict[str, Any]:
    """A JSON cache file (a dict), or ``{}`` if it is missing; a damaged one is warned about
    (naming the file) and read as empty, so that its entries are recomputed."""
    path = Path(path)
    if not path.is_file():
        return {}
    try:
        return read_json(path)
    except ValueError as err:
        warnings.warn(f"{err}; ignoring it: its entries will be recomputed", stacklevel=2)
        return {}
