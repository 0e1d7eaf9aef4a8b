"""The code's layout: eval/ by job (its earlier flat module paths still import and run), and no
module above 600 lines without a stated reason."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import mozzie_eval

ROOT = Path(__file__).resolve().parents[1]
#: The source folders of the four installed packages.
PACKAGES = ("mozzie_envs", "baselines", "train", "eval")
MAX_LINES = 600
#: What a longer module's docstring says, with its reason.
LONG_REASON = "Long because"


def test_eval_is_organised_by_job():
    top = sorted(p.name for p in (ROOT / "eval").glob("*.py"))
    assert top == ["__init__.py", "cli.py"]
    jobs = sorted(p.name for p in (ROOT / "eval").iterdir() if (p / "__init__.py").exists())
    assert jobs == ["benchmark", "ceiling", "common", "figures", "speed"]


@pytest.mark.parametrize("name", sorted(mozzie_eval.MOVED))
def test_an_earlier_flat_path_is_the_moved_module(name):
    new = importlib.import_module(f"mozzie_eval.{mozzie_eval.MOVED[name]}.{name}")
    sys.modules.pop(f"mozzie_eval.{name}", None)
    with pytest.warns(DeprecationWarning, match=f"mozzie_eval.{name} moved to {new.__name__}"):
        old = importlib.import_module(f"mozzie_eval.{name}")
    assert old is new


def test_an_earlier_python_m_path_still_runs():
    result = subprocess.run([sys.executable, "-m", "mozzie_eval.readme", "--help"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout


def _modules():
    for package in PACKAGES:
        yield from sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("path", list(_modules()), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_module_is_long_without_a_reason(path):
    text = path.read_text(encoding="utf-8")
    lines = text.count("\n") + 1
    if lines <= MAX_LINES:
        return
    docstring = ast.get_docstring(ast.parse(text)) or ""
    assert LONG_REASON in docstring, (
        f"{path.relative_to(ROOT)} has {lines} lines (> {MAX_LINES}): split it, or say why it "
        f"stays long in its docstring ('{LONG_REASON} …')")


def test_the_alias_finder_leaves_other_names_alone():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module("mozzie_eval.no_such_module")
