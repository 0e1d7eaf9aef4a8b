"""The console scripts on a user's mistakes: one line on stderr naming the bad thing, exit status 2
(no traceback); their help documents only flags they accept; loading a model file warns."""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from importlib import import_module

import pytest

pytest.importorskip("stable_baselines3")

from mozzie_eval.benchmark import policies  # noqa: E402
from mozzie_eval.cli import COMMANDS, run  # noqa: E402

#: A scripted spec longer than a file name may be (it made Path.is_file raise OSError).
LONG_SPEC = "RandomSwarming:" + ",".join(f"x{i}=1" for i in range(40))
TINY_PPO = ["--set", "n_envs=2", "--set", "n_steps=32", "--set", "batch_size=32",
            "--set", "n_epochs=1", "--set", "policy_kwargs.net_arch=[8]", "--eval-episodes", "1",
            "--no-progress", "--no-tensorboard"]


def cli(command: str, argv: list[str], monkeypatch, capsys) -> tuple[int, str]:
    """Run console script ``command`` with ``argv`` as the installed entry point does; returns
    its exit status and stderr."""
    monkeypatch.setattr(sys, "argv", [command, *argv])
    monkeypatch.delenv("MOZZIE_TRACEBACK", raising=False)
    try:
        status = run(import_module(COMMANDS[command]).main)
    except SystemExit as exit_:  # argparse's own errors
        status = exit_.code
    return status, capsys.readouterr().err


def assert_user_error(status: int, err: str, *names: str) -> None:
    """Exit status 2 and a single ``prog: error: …`` line naming each of ``names``."""
    lines = [line for line in err.splitlines() if "Warning" not in line and line.strip()
             and not line.startswith("  ")]  # warnings (two lines each) may precede it
    assert status == 2, err
    assert len(lines) == 1 and ": error: " in lines[0], err
    assert "Traceback" not in err
    for name in names:
        assert name in lines[0], (name, lines[0])


@pytest.fixture(scope="module")
def pursuit_model(tmp_path_factory):
    """A tiny PPO model of the pursuit task (5 observations, 2 actions)."""
    from mozzie_train.sb3 import main

    run_dir = tmp_path_factory.mktemp("pursuit") / "run"
    main(["--task", "pursuit-intercept", "--timesteps", "64", "--run-dir", str(run_dir),
          *TINY_PPO])
    return run_dir / "model.zip"


@pytest.mark.parametrize("argv,names", [
    (["--task", "nope", "--policy", "Naive"], ["task='nope'", "pursuit-intercept"]),
    (["--task", "pursuit-intercept", "--policy", "NoSuchLaw"], ["NoSuchLaw", "BioInspired"]),
    (["--task", "guardians-gamma0.9", "--policy", "RandomSwarming", "--team", "pursuer"],
     ["team='pursuer'"]),
    (["--task", "guardians-gamma0.9", "--policy", "RandomSwarming:k_z=0.2"], ["k_z", "k_r"]),
    (["--task", "guardians-gamma0.9", "--policy", "RandomSwarming:k_r=0.2,k_r=0.3"],
     ["'k_r' is given twice"]),
    (["--task", "guardians-gamma0.9", "--policy", LONG_SPEC], ["x0"]),
    (["--task", "guardians-gamma0.9", "--policy", "RandomSwarming:k_r=zero"], ["zero"]),
    (["--task", "pursuit-intercept", "--policy", "Naive", "--episodes", "0"], ["episodes=0"]),
    (["--task", "pursuit-intercept", "--policy", "Naive", "--episodes", "-3"], ["episodes=-3"]),
    (["--task", "pursuit-intercept", "--policy", "missing/model.zip"],
     ["missing/model.zip", "no such model file"]),
])
def test_evaluate_mistakes(argv, names, monkeypatch, capsys):
    assert_user_error(*cli("mozzie-evaluate", argv, monkeypatch, capsys), *names)


def test_long_spec_is_a_spec_not_a_path():
    spec = "RandomSwarming:k_r=0." + "1" * 300  # a valid spec, longer than NAME_MAX
    assert not policies.is_model_path(spec)
    assert policies.make_policy(spec, "guardians").k_r == pytest.approx(0.1111111)


def test_model_of_another_task_is_refused(pursuit_model, monkeypatch, capsys):
    argv = ["--task", "guardians-gamma0.9", "--policy", str(pursuit_model), "--episodes", "2"]
    status, err = cli("mozzie-evaluate", argv, monkeypatch, capsys)
    assert_user_error(status, err, str(pursuit_model), "(5,)", "(74,)", "another task")


def test_loading_a_model_warns_once_per_file(pursuit_model, tmp_path):
    copy = tmp_path / "copy.zip"
    copy.write_bytes(pursuit_model.read_bytes())
    with pytest.warns(policies.UntrustedModelWarning, match=re.escape(str(copy))) as caught:
        policies.load_model(copy)
        policies.load_model(copy)
    assert len([w for w in caught if issubclass(w.category, policies.UntrustedModelWarning)]) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error", policies.UntrustedModelWarning)
        policies.load_model(copy)  # the same file again: no second warning


@pytest.mark.parametrize("argv,names", [
    (["--set", "batch_size=1"], ["batch_size"]),       # SB3's assertion, before
    (["--set", "n_epochs=0"], ["n_epochs=0"]),         # an UnboundLocalError after a rollout
    (["--set", "gamma=[1]"], ["gamma=[1]"]),
    (["--set", "learning_rate=fast"], ["learning_rate='fast'"]),
    (["--set", "policy_kwargs.net_arch=wide"], ["PPO refuses"]),
    (["--set", "n_stepz=8"], ["n_stepz"]),
    (["--set", "gamma"], ["--set 'gamma'"]),
    (["--algo", "sac"], ["learning_starts=5000", "timesteps=64"]),
    (["--algo", "td3", "--set", "learning_starts=64"], ["learning_starts=64"]),
])
def test_train_mistakes(argv, names, tmp_path, monkeypatch, capsys):
    run_dir = tmp_path / "run"
    full = ["--task", "pursuit-intercept", "--timesteps", "64", "--run-dir", str(run_dir), *argv]
    assert_user_error(*cli("mozzie-train", full, monkeypatch, capsys), *names)
    assert not run_dir.exists()  # a refused run leaves no directory behind


def test_report_refuses_zero_episodes(tmp_path, monkeypatch, capsys):
    argv = ["--no-train", "--episodes", "0", "--out", str(tmp_path)]
    assert_user_error(*cli("mozzie-report", argv, monkeypatch, capsys), "--episodes", "0")


def parser_of(command: str, monkeypatch) -> argparse.ArgumentParser:
    """The ArgumentParser that ``command``'s ``parse_args`` builds (caught as it parses)."""
    seen = []

    def catch(self, *args, **kwargs):
        seen.append(self)
        raise SystemExit(0)

    with monkeypatch.context() as patch:
        patch.setattr(argparse.ArgumentParser, "parse_args", catch)
        with pytest.raises(SystemExit):
            import_module(COMMANDS[command]).parse_args([])
    return seen[0]


def flags(parser: argparse.ArgumentParser) -> set[str]:
    """The option strings ``parser`` accepts."""
    return {option for action in parser._actions for option in action.option_strings}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_documents_only_accepted_flags(command, monkeypatch):
    """Every ``--flag`` in a script's --help is one its parser accepts; a flag written after
    another script's name (``as mozzie-train --set``) must be one that script accepts."""
    monkeypatch.setenv("COLUMNS", "1000")  # no wrapping (argparse breaks lines at hyphens)
    help_text = parser_of(command, monkeypatch).format_help()
    names = "|".join(map(re.escape, sorted(COMMANDS, key=len, reverse=True)))  # longest first
    wrong = []
    # A reference to another script ends with its parenthesis, quote, clause or paragraph.
    for segment in re.split(r"[()`;]|\n\s*\n", help_text):
        owner = command
        for token in re.findall(rf"(?<![\w-])({names}|--[a-z][a-z0-9-]*)", segment):
            if token in COMMANDS:
                owner = token
            elif token not in flags(parser_of(owner, monkeypatch)):
                wrong.append(f"{owner} {token}")
    assert not wrong, wrong
