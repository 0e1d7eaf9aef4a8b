"""The README and the documentation pages.

Every ```python block of README.md, of the pages docs/*.md (not the generated docs/benchmark/) and
of the tutorials docs/tutorials/*.md runs as a script, outside the checkout; and the README states
no figure about a run: those come from generated files, which it links or which fill its marked
sections.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The tutorials that need Ray (the ``rllib`` extra, an environment of its own): they run in
#: tests/test_ray.py, in that environment.
RAY_TUTORIALS = [ROOT / "docs" / "tutorials" / name for name in ("rllib.md", "ray_sweep.md")]
#: The Markdown files whose ```python blocks run: the README, the documentation pages and the
#: tutorials (but those of RAY_TUTORIALS).
PAGES = [README, *sorted((ROOT / "docs").glob("*.md")),
         *sorted(set((ROOT / "docs" / "tutorials").glob("*.md")) - set(RAY_TUTORIALS))]
#: Seconds a block may take (each is a short example; the slowest trains one PPO rollout).
TIME_LIMIT = 240


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"),
                      flags=re.DOTALL | re.MULTILINE)


BLOCKS = [pytest.param(page, index, code, id=f"{page.relative_to(ROOT).as_posix()}-{index}")
          for page in PAGES for index, code in enumerate(python_blocks(page))]


def test_readme_has_python_blocks():
    assert len(python_blocks(README)) >= 2
    # The README keeps a few short examples; the pages hold the rest.
    assert len(BLOCKS) >= 6


def run_block(page: Path, index: int, code: str, tmp_path: Path) -> None:
    """Run one ```python block as a user's script, from an empty folder; fail with its stderr."""
    script = tmp_path / f"block_{index}.py"
    script.write_text(code, encoding="utf-8")
    # Run from an empty folder, as a user's script: only the installed packages are importable.
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    env.pop("PYTHONPATH", None)
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=TIME_LIMIT)
    name = page.relative_to(ROOT).as_posix()
    assert result.returncode == 0, f"{name} block {index}:\n{code}\n{result.stderr}"


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS)
def test_block_runs_as_a_script(page, index, code, tmp_path):
    run_block(page, index, code, tmp_path)


# ------------------------------------------------------------------------ no run figures
#: Words after which a duration is how long something took, not a setting ("about 130 s",
#: "took 45 s", "in 2 min"); a duration after "=" or in a condition ("τ = 0.17 s",
#: "10 s episodes") is configuration.
_TOOK = r"(?:about|around|roughly|approximately|nearly|almost|under|over|takes?|took|taking|" \
        r"lasts?|lasted|ran|runs|in|~|≈)"
_NUMBER = r"\d[\d,]*(?:\.\d+)?"
_DURATION_UNIT = r"(?:ms|s|sec|secs|seconds?|min|mins|minutes?|h|hrs?|hours?)"
_SPELLED = (r"(?:(?:two|three|four|five|six|seven|eight|nine|ten|a few|several)\s+"
            r"(?:seconds|minutes|hours)|a minute|an hour|half a minute|half an hour)")
RUN_FIGURES = {
    "a duration": re.compile(rf"(?<![\w=]){_TOOK}\s*{_NUMBER}\s*{_DURATION_UNIT}\b", re.I),
    "a spelled-out duration": re.compile(
        rf"\b{_TOOK}\s+{_SPELLED}\b|\b{_SPELLED}\s+(?:old|here|later|long)\b", re.I),
    "a duration measured here": re.compile(
        rf"{_NUMBER}\s*{_DURATION_UNIT}\s+(?:here|on this|of (?:install|tests))\b", re.I),
    "minutes and seconds": re.compile(rf"{_NUMBER}\s*min\s+{_NUMBER}\s*s\b", re.I),
    "a percentage": re.compile(r"\d(?:[\d.,]*)\s*%"),
    "a count of tests": re.compile(
        r"\b\d[\d,]*\s+(?:tests?\s+)?(?:passed|failed|skipped|errors?|xfailed)\b", re.I),
    "a rate": re.compile(
        r"\d[\d.,]*\s*[kMG]?\s*(?:agent-steps|env-steps|steps|samples|timesteps|episodes|"
        r"trials|frames|it)\s*/\s*s\b"),
    "a speed-up": re.compile(r"\d[\d.,]*\s*(?:×|x)\s*(?:faster|slower|speed-?up|MPE)\b", re.I),
    "a score": re.compile(
        r"\b(?:P_cap|p_couple|return|returns|J_G|J_I|T_cap|E_tot|E_μ|μ_max|score[sd]?)"
        r"\s*(?:=|≈|:|of|is|was|at)?\s*\(?[−-]?\d+\.\d+", re.I),
    "an interval": re.compile(r"\[\s*[−+-]?\d+(?:\.\d+)?\s*,\s*[−+-]?\d+(?:\.\d+)?\s*\]"),
    "a measured value": re.compile(r"(?<![\w.])\d+\.\d{3,}\b"),
}


def prose(markdown: str) -> str:
    """The Markdown without its generated sections (<!-- X:begin --> … <!-- X:end -->) and
    without its fenced code blocks, which hold commands and examples, not measurements."""
    text = re.sub(r"<!--\s*([\w.-]+):begin\s*-->.*?<!--\s*\1:end\s*-->", "", markdown,
                  flags=re.DOTALL)
    return re.sub(r"^(```|~~~).*?^\1[ \t]*$", "", text, flags=re.DOTALL | re.MULTILINE)


def run_figures(markdown: str) -> list[str]:
    """Each line of the prose that states a figure about a run, with what it matched."""
    found = []
    for line in prose(markdown).splitlines():
        for kind, pattern in RUN_FIGURES.items():
            match = pattern.search(line)
            if match:
                found.append(f"{kind} {match.group(0)!r}: {line.strip()}")
    return found


def test_readme_states_no_run_figures():
    """Scores, times, speeds and test counts come from generated files, never by hand."""
    found = run_figures(README.read_text(encoding="utf-8"))
    assert not found, ("README.md states figures about runs; put them in a generated file or "
                       "a generated section:\n" + "\n".join(found))


@pytest.mark.parametrize("text", [
    "the report took about 130 s here", "(about six minutes here on 2 cores)",
    "about an hour", "half a minute old", "took 45 s",
    "9 min 30 s", "P_cap = 0.972", "its return (8.59) and 0.972 [0.960, 0.981]",
    "5.91 M agent-steps/s", "1,234 passed", "13–27 % faster", "37.7 k samples/s",
])
def test_run_figures_are_found(text):
    assert run_figures(text), text


@pytest.mark.parametrize("text", [
    "| `guardians-latency-v1` | guardians | 10 guardians | P_cap ↑ | Γ = 0.9, τ = 0.17 s |",
    "dt = 0.02 s, 10 s episodes", "CI runs them in a second environment",
    "N_T = 3, η = 0.5, τ = ∞", "ray 2.61: `gymnasium==1.2.2`",
    "the pursuit law (5.5), Cor. 5.1–5.2",
    "<!-- results:begin -->\n0.972 [0.96, 0.98]\n<!-- results:end -->",
    "```bash\nsleep 130 s\n```",
])
def test_configuration_is_no_run_figure(text):
    assert not run_figures(text), run_figures(text)


def test_readme_generated_sections_match_the_published_reports():
    """The README's figures are generated (python -m mozzie_eval.benchmark.readme) from the
    committed
    reports' report.json; a report regenerated without rerunning it fails here."""
    from mozzie_eval.benchmark.readme import render, sections

    root = README.parent
    text = README.read_text(encoding="utf-8")
    assert render(text, sections(root)) == text, "run: python -m mozzie_eval.benchmark.readme"


def test_the_game_line_compares_worst_cases_over_the_scripted_opponents():
    """The guardians' best scripted swarm is the one with the best worst case over the scripted
    intruders; the intruders' best scripted strategy the one held to the lowest J_G by the
    scripted swarms; the planner and learned entries are listed beside them, not chosen."""
    from mozzie_eval.benchmark.readme import game_line

    def cell(j_g):
        return {"score": {"estimate": j_g, "ci": [j_g - 0.1, j_g + 0.1]}, "episodes": 300}

    table = {"Static": {"Straight": -2.0, "BreakAway": -2.5, "PPO (i)": 0.5},
             "Circling": {"Straight": 0.0, "BreakAway": -0.3, "PPO (i)": 0.7},
             "Planner:chasers=1": {"Straight": 0.3, "BreakAway": -0.2, "PPO (i)": 0.9},
             "PPO (g)": {"Straight": 0.1, "BreakAway": -0.1, "PPO (i)": 0.2}}
    matrix = {"guardians": list(table), "intruders": ["Straight", "BreakAway", "PPO (i)"],
              "cells": {g: {i: cell(v) for i, v in row.items()} for g, row in table.items()}}
    line = game_line("game-v0", matrix)
    assert "best scripted swarm Circling -0.300 [-0.400, -0.200]" in line
    assert "Planner -0.200" in line and "PPO (g) -0.100" in line
    assert "best scripted intruder BreakAway -0.300" in line and "PPO (i) 0.700" in line
