"""Optional extras: a command that needs one says which to install, before it does any work.

Each console script that needs a module of an optional extra (``pip install
"mozzie-envs[<extra>]"``) calls :func:`require_extra` first thing in its ``main``, so that a
missing package is one line on stderr with exit status 2 (a :class:`MissingExtraError` is a
``ValueError``, which :func:`mozzie_eval.cli.run` reports so), not a traceback after minutes of
work.
"""

from __future__ import annotations

import importlib

#: What each extra of pyproject.toml is for, as the error says it.
EXTRAS = {"render": "rendering (pygame-ce)", "plot": "figures (matplotlib)",
          "tune": "CMA-ES (cma)", "rllib": "Ray and RLlib (ray[rllib])",
          "train": "training (stable-baselines3, torch)"}


class MissingExtraError(ValueError):
    """A module of an optional extra is not installed; the message names the extra."""


def install_hint(extra: str) -> str:
    """The pip command that installs ``extra``."""
    return f'pip install "mozzie-envs[{extra}]"'


def require_extra(module: str, extra: str, feature: str, otherwise: str = "") -> None:
    """Raise :class:`MissingExtraError` unless ``module`` imports.

    ``feature`` names what needs it (``"mozzie-record"``, ``"--ray"``), ``otherwise`` how to do
    without it (``"pass --no-plot"``); the message is one line: ``mozzie-record needs rendering
    (pygame-ce), which is not installed (No module named 'pygame'): pip install
    "mozzie-envs[render]"``. Importing (not just finding) the module also catches a broken
    installation, and it is the import the command is about to do anyway.
    """
    try:
        importlib.import_module(module)
    except ImportError as err:
        what = EXTRAS.get(extra, f"the {extra} extra")
        alternative = f", or {otherwise}" if otherwise else ""
        raise MissingExtraError(f"{feature} needs {what}, which is not installed ({err}): "
                                f"{install_hint(extra)}{alternative}") from err
