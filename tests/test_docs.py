"""The documentation site builds with Sphinx, warnings as errors (the ``docs`` extra, part of
``dev``), and its generated pages cover every environment and every console script."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("sphinx", reason="Sphinx is not installed (the docs extra)")
    out = tmp_path_factory.mktemp("site")
    result = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                             "-b", "html", str(ROOT / "docs"), str(out)],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-5000:]
    return out


def test_site_builds_without_warnings(site):
    assert (site / "index.html").exists()
    for page in ("install", "tasks", "cli", "api", "layout", "benchmark/report",
                 "tutorials/index", "envs/index"):
        assert (site / f"{page}.html").exists(), page


def test_every_environment_and_command_has_a_page(site):
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import mozzie_docs
    finally:
        sys.path.pop(0)
    from mozzie_envs.registration import PETTINGZOO_IDS
    from mozzie_eval.cli import COMMANDS

    assert set(mozzie_docs.ENVIRONMENTS) == set(PETTINGZOO_IDS)
    for env_id in PETTINGZOO_IDS:
        html = (site / "envs" / f"{mozzie_docs.slug(env_id)}.html").read_text(encoding="utf-8")
        assert "Observation space" in html and "Version History" in html, env_id
    cli = (site / "cli.html").read_text(encoding="utf-8")
    for command in COMMANDS:
        assert f'id="{command}"' in cli, command
