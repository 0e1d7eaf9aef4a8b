"""Pages of the documentation site generated at build time (a local Sphinx extension).

- ``envs/<name>.md``: one page per registered environment, in the manner of Gymnasium's and
  PettingZoo's environment pages: a summary table read off a default instance (import, agents,
  action and observation spaces), its picture, then the module's spec docstring (description,
  agents, spaces, rewards, episode end, infos, arguments with units and equation numbers, bad
  input, version history).
- ``cli.md``: the reference of every console script, from its own argparse parser
  (``sphinx-argparse``): :func:`parser_of` captures the parser a command's ``parse_args`` builds.

The generated files are not committed (``.gitignore``); they are rewritten on every build.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import re
from pathlib import Path
from typing import Any

DOCS = Path(__file__).resolve().parents[1]

#: Environment id -> its picture under _static/envs/ (the module comes from the registration).
ENVIRONMENTS = {
    "mozzie/pursuit-v0": "pursuit.gif",
    "mozzie/guardians-v1": "guardians.gif",
    "mozzie/guardians_vs_intruders-v1": "game.gif",
    "mozzie/mating_swarm-v0": "mating.png",
}
#: Gymnasium ids, each the single-agent face of a PettingZoo environment above.
GYMNASIUM = {"mozzie/Pursuit-v0": "mozzie/pursuit-v0"}


def module_of(env_id: str) -> str:
    """The module of a registered PettingZoo id, read off its entry point."""
    from mozzie_envs.registration import PETTINGZOO_IDS

    return PETTINGZOO_IDS[env_id][0].split(":")[0]


def slug(env_id: str) -> str:
    """``mozzie/guardians-v1`` → ``guardians-v1`` (the page's file name)."""
    return env_id.split("/", 1)[1].replace("_", "-")


def _agents(names: list[str]) -> str:
    """Agent names, runs of ``prefix_<i>`` shortened to ``prefix_0 … prefix_{n-1}`` (n)."""
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(re.sub(r"_\d+$", "", name), []).append(name)
    parts = [f"`{g[0]}` … `{g[-1]}` ({len(g)})" if len(g) > 1 else f"`{g[0]}`"
             for g in groups.values()]
    return ", ".join(parts)


def _spaces(spaces: dict[str, Any]) -> str:
    """One entry per distinct space among the agents (agent kinds share theirs)."""
    seen: dict[str, list[str]] = {}
    for agent, space in spaces.items():
        seen.setdefault(repr(space), []).append(re.sub(r"_\d+$", "", agent))
    return "; ".join(f"{sorted(set(kinds))[0]}: `{text}`" for text, kinds in seen.items())


def environment_page(env_id: str) -> str:
    """The Markdown of one environment's page."""
    module_name, picture = module_of(env_id), ENVIRONMENTS[env_id]
    module = importlib.import_module(module_name)
    env = module.parallel_env()
    agents = list(env.possible_agents)
    actions = {a: env.action_space(a) for a in agents}
    observations = {a: env.observation_space(a) for a in agents}
    env.close()
    gym_ids = [g for g, p in GYMNASIUM.items() if p == env_id]
    name = module_name.rsplit(".", 1)[1]
    rows = [("Import", f"`from mozzie_envs import {name}`"),
            ("PettingZoo id", f"`{env_id}` (`env()`: AEC, `parallel_env()`: parallel)"),
            ("Agents", _agents(agents)),
            ("Action space", _spaces(actions)),
            ("Observation space", _spaces(observations))]
    if gym_ids:
        rows.append(("Gymnasium id", ", ".join(f"`{g}`" for g in gym_ids)))
    lines = [f"# {env_id}", ""]
    if (DOCS / "_static" / "envs" / picture).exists():
        lines += [f"![{env_id}](../_static/envs/{picture})", "",
                  "*Picture: `python docs/_ext/pictures.py` (one episode of a benchmark task "
                  "with a scripted baseline).*", ""]
    lines += ["| | |", "|---|---|", *(f"| {k} | {v} |" for k, v in rows), "",
              "The table is read off a default instance; the spec below is the module's "
              "docstring (`help(mozzie_envs." + name + ")`).", "",
              "```{eval-rst}", f".. automodule:: {module_name}", "   :no-members:", "```", ""]
    return "\n".join(lines)


def environments_index() -> str:
    """The index of the environment pages."""
    lines = ["# Environment pages", "",
             "One page per registered environment, generated from its spec docstring.", "",
             "```{toctree}", ":maxdepth: 1", "", *(slug(e) for e in ENVIRONMENTS), "```", ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------ CLI pages
class _Captured(Exception):
    """Carries the parser out of a command's ``parse_args``."""


def parser_of(module_name: str) -> argparse.ArgumentParser:
    """The argparse parser the module's ``parse_args`` builds, caught at its parse (nothing
    of the command runs)."""
    module = importlib.import_module(module_name)
    original = argparse.ArgumentParser.parse_args

    def capture(self, *args, **kwargs):
        raise _Captured(self)

    argparse.ArgumentParser.parse_args = capture
    try:
        module.parse_args([])
    except _Captured as caught:
        return caught.args[0]
    finally:
        argparse.ArgumentParser.parse_args = original
    raise RuntimeError(f"{module_name}.parse_args built no parser")


def _commands() -> dict[str, str]:
    from mozzie_eval.cli import COMMANDS
    return COMMANDS


def _function_name(command: str) -> str:
    return "parser_" + command.replace("-", "_")


def cli_page() -> str:
    """The Markdown of the command-line reference."""
    lines = ["# Command-line reference", "",
             "Every console script of the distribution, generated from its parser. Each is "
             "also `python -m <module>`; a user's mistake is one line on stderr with exit "
             "status 2 (`MOZZIE_TRACEBACK=1` shows the traceback).", ""]
    for command, module in _commands().items():
        lines += [f"## {command}", "", f"Module: `{module}`.", "",
                  "```{eval-rst}", ".. argparse::", "   :module: mozzie_docs",
                  f"   :func: {_function_name(command)}", f"   :prog: {command}",
                  "   :nodescription:", "```", ""]
    return "\n".join(lines)


def _register_parsers() -> None:
    """``parser_<command>()`` in this module for each command (what ``:func:`` names)."""
    for command, module in _commands().items():
        globals()[_function_name(command)] = functools.partial(parser_of, module)


def _write_if_changed(path: Path, text: str) -> None:
    """Rewrite only a changed page, so that Sphinx rebuilds only what changed."""
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def generate(app) -> None:
    """``builder-inited``: write the generated pages into the source folder."""
    envs = Path(app.srcdir) / "envs"
    for env_id in ENVIRONMENTS:
        _write_if_changed(envs / f"{slug(env_id)}.md", environment_page(env_id))
    _write_if_changed(envs / "index.md", environments_index())
    _write_if_changed(Path(app.srcdir) / "cli.md", cli_page())


def setup(app) -> dict[str, Any]:
    """The extension's entry point."""
    _register_parsers()
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
