"""The modelling notes, docs/model.md, and the citations that point at them.

Every source file that cites the notes names them by their path, ``docs/model.md`` (from a page of
docs/, the relative ``model.md`` of a link also works), and the file cited exists; no file cites
the notes by an upper-case name. Every module path, test and fidelity claim the notes name as
evidence exists, so that a rename cannot leave a reading pointing at nothing.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTES = ROOT / "docs" / "model.md"
#: Files that may cite the notes: source, documentation and configuration.
SUFFIXES = {".py", ".md", ".toml", ".yml", ".yaml", ".cfg", ".txt", ".rst"}
#: Folders that are not the project's source (environments, caches, build and run outputs).
SKIP_DIRS = {".git", ".venv", ".venv-rllib", "__pycache__", "build", "dist", "results", "runs",
             ".pytest_cache", ".ruff_cache", ".mypy_cache", "node_modules"}
#: A citation: a path whose last part is model.md in any case, not inside a longer name.
CITATION = re.compile(r"(?<![\w./-])((?:[\w.-]+/)*)(model\.md)(?![\w-])", re.IGNORECASE)


def source_files() -> list[Path]:
    """The project's text files under the repository root, outside :data:`SKIP_DIRS`, but
    this one."""
    found = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info")]
        found += [Path(folder) / f for f in files if Path(f).suffix in SUFFIXES]
    # This file names the notes' file name in its patterns and examples, not as citations.
    return sorted(path for path in found if path != Path(__file__).resolve())


def citations() -> list[tuple[Path, int, str, Path]]:
    """(file, line, text cited, the file it resolves to) for every citation of the notes."""
    out = []
    for path in source_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for number, line in enumerate(text.splitlines(), 1):
            for match in CITATION.finditer(line):
                cited = match.group(0)
                # docs/… is from the repository root; a page of docs/ may link relatively.
                base = (path.parent if path.is_relative_to(ROOT / "docs")
                        and not cited.startswith("docs/") else ROOT)
                out.append((path, number, cited, (base / cited).resolve()))
    return out


def test_the_notes_exist_and_are_cited_from_the_code():
    assert NOTES.is_file()
    cited_from = {path.suffix for path, *_ in citations()}
    assert ".py" in cited_from and ".md" in cited_from


def test_every_citation_names_the_notes_by_an_existing_lower_case_path():
    bad = [f"{path.relative_to(ROOT)}:{line}: {cited!r}"
           for path, line, cited, target in citations()
           if not cited.endswith("model.md") or not target.is_file()]
    assert not bad, ("citations of the modelling notes must read docs/model.md (a link from "
                     "docs/ may read model.md) and point at an existing file:\n" + "\n".join(bad))


def test_a_bare_upper_case_citation_is_caught():
    # The check above catches the old name and a path that does not resolve.
    old = "MODEL" + ".md"  # in two parts, so that this file does not cite it
    assert [m.group(0) for m in CITATION.finditer(f"see {old}; ({old})")] == [old, old]
    assert [m.group(0) for m in CITATION.finditer("docs/model.md, swarm_model.md")] == [
        "docs/model.md"]


NOTES_TEXT = NOTES.read_text(encoding="utf-8")
#: `path/to/file.ext` in the notes (module paths and test files), and `tests/x.py::test_y`.
PATHS = sorted(set(re.findall(r"`((?:[\w.-]+/)+[\w.-]+\.(?:py|json|yml|md))(?:::\w+)?`",
                              NOTES_TEXT)))
TESTS = sorted(set(re.findall(r"`(tests/[\w.-]+\.py)::(\w+)`", NOTES_TEXT)))


@pytest.mark.parametrize("path", PATHS)
def test_every_path_in_the_notes_exists(path):
    assert (ROOT / path).exists(), f"docs/model.md names {path}, which is not in the repository"


def test_every_test_the_notes_cite_exists():
    assert len(TESTS) > 50  # the readings cite their evidence
    missing = [f"{path}::{name}" for path, name in TESTS
               if not re.search(rf"^def {name}\(", (ROOT / path).read_text(encoding="utf-8"),
                                re.MULTILINE)]
    assert not missing, "docs/model.md cites tests that do not exist:\n" + "\n".join(missing)


def test_every_fidelity_claim_the_notes_cite_exists():
    from mozzie_eval.figures.fidelity import CLAIMS

    cited = set(re.findall(r"mozzie-fidelity --only ([\w.-]+)`", NOTES_TEXT))
    assert cited and not cited - {claim.id for claim in CLAIMS}, cited - {c.id for c in CLAIMS}
