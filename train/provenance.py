"""Where a run came from: the time, the library versions and the git state, for ``run.json``.

Kept apart from :mod:`mozzie_train.runs` (which needs Stable-Baselines3) so that the RLlib
trainer records the same provenance in an environment without it.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import platform
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: The checkout this code lives in (its git revision is recorded, whatever the cwd).
REPO_ROOT = Path(__file__).resolve().parents[1]


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def versions(packages: Sequence[str]) -> dict[str, str | None]:
    """Python's and ``packages``' versions (None for a package that is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = importlib.metadata.version(name.replace("_", "-"))
        except importlib.metadata.PackageNotFoundError:
            # A checkout used without installing it still knows its own version.
            module = sys.modules.get(name)
            out[name] = getattr(module, "__version__", None)
    return out


def git_state(root: Path = REPO_ROOT) -> dict[str, Any]:
    """``{"revision": HEAD's sha, "dirty": uncommitted changes?}``; both None outside a checkout.

    ``--no-optional-locks`` keeps ``git status`` from rewriting the index, so that recording a
    run never races with the user's own git commands.
    """
    def git(*args: str) -> str:
        return subprocess.run(["git", "--no-optional-locks", *args], cwd=root, check=True,
                              capture_output=True, text=True, timeout=30).stdout

    try:
        revision = git("rev-parse", "HEAD").strip()
        dirty = bool(git("status", "--porcelain").strip())
    except (OSError, subprocess.SubprocessError):
        return {"revision": None, "dirty": None}
    return {"revision": revision, "dirty": dirty}
