"""Bad input to the console scripts: each user mistake of the battery is one line on stderr,
exit status 2, naming the parameter or the file, and a refused command writes nothing.

The environment-configuration cases of the battery are in ``tests/test_bad_input.py``.
"""

from __future__ import annotations

import errno
import math
import os
import sys
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from mozzie_baselines.guardians import Orbiting, RandomSwarming  # noqa: E402
from mozzie_baselines.pursuit import BioInspired, Naive  # noqa: E402
from mozzie_eval.benchmark import evaluate  # noqa: E402
from mozzie_eval.cli import run  # noqa: E402
from mozzie_eval.common import extras  # noqa: E402
from mozzie_eval.common import io as eval_io  # noqa: E402
from mozzie_eval.figures import capture_regions  # noqa: E402
from tests.test_cli import TINY_PPO, assert_user_error, cli  # noqa: E402

#: A quick evaluation (a scripted pursuer, two episodes).
EVALUATE = ["--task", "pursuit-intercept", "--policy", "Naive", "--episodes", "2"]
#: A train command of a handful of steps (TINY_PPO: 2 environments, one 32-step rollout).
TRAIN = ["--task", "pursuit-intercept", "--timesteps", "64", *TINY_PPO]


def files_under(folder: Path) -> list[Path]:
    """Every file and folder under ``folder`` (to assert that a refusal wrote nothing)."""
    return sorted(folder.rglob("*"))


@pytest.fixture(scope="module")
def pursuit_model(tmp_path_factory) -> Path:
    """A tiny PPO model of the pursuit task."""
    from mozzie_train.sb3 import main

    run_dir = tmp_path_factory.mktemp("pursuit") / "run"
    main([*TRAIN, "--run-dir", str(run_dir)])
    return run_dir / "model.zip"


def rewritten(model: Path, out: Path, change) -> Path:
    """A copy of the model zip at ``out`` with each entry replaced by ``change(name, data)``
    (None: left out)."""
    with zipfile.ZipFile(model) as source, zipfile.ZipFile(out, "w") as copy:
        for name in source.namelist():
            data = change(name, source.read(name))
            if data is not None:
                copy.writestr(name, data)
    return out


# ------------------------------------------------------------------------------ model files
@pytest.mark.parametrize("damage, names", [
    (lambda name, data: b"[]" if name == "data" else data,
     ["'data' entry holds a list", "not a Stable-Baselines3 model"]),
    (lambda name, data: (data[:80] + b"\xd5" * 64 + data[144:]) if name == "policy.pth" else data,
     ["policy.pth is damaged"]),
    (lambda name, data: None if name == "policy.pth" else data,
     ["not a Stable-Baselines3 model zip", "no policy.pth entry"]),
])
def test_a_damaged_model_zip_names_the_file_and_what_is_wrong(damage, names, pursuit_model,
                                                            tmp_path, monkeypatch, capsys):
    model = rewritten(pursuit_model, tmp_path / "bad.zip", damage)
    out = tmp_path / "out"
    argv = ["--task", "pursuit-intercept", "--policy", str(model), "--episodes", "2",
            "--out", str(out)]
    status, err = cli("mozzie-evaluate", argv, monkeypatch, capsys)
    assert_user_error(status, err, str(model), *names)
    assert not out.exists()


# ---------------------------------------------------------------------- long specs, --out
def test_a_long_valid_spec_writes_its_result_under_a_short_name(tmp_path):
    spec = "RandomSwarming:k_r=0." + "1" * 300  # valid, longer than a file name may be
    result = evaluate.main(["--task", "guardians-gamma0.9", "--policy", spec, "--episodes", "2",
                            "--out", str(tmp_path)])
    written = [p for p in files_under(tmp_path) if p.is_file()]
    assert sorted(p.suffix for p in written) == [".csv", ".json"]
    assert all(len(p.name) <= evaluate.MAX_STEM + 5 for p in written)
    assert result["policy"] == spec
    # Two long specs that differ only at the end get different names.
    other = dict(result, policy=spec[:-1] + "2")
    assert evaluate.output_stem(other) != evaluate.output_stem(result)
    assert evaluate.output_stem(dict(result, policy="Naive", opponent=None)) == "guardians__Naive"


#: Each command that writes results, with the arguments that make it quick, and its option.
OUT_COMMANDS = [
    ("mozzie-evaluate", EVALUATE, "--out"),
    ("mozzie-report", ["--quick", "--no-train", "--no-plots", "--tasks", "pursuit-intercept"],
     "--out"),
    ("mozzie-guardians-sweep", ["--quick", "--no-plot", "--workers", "1"], "--out"),
    ("mozzie-train", TRAIN, "--run-dir"),
]


@pytest.mark.parametrize("command, argv, option", OUT_COMMANDS)
def test_an_output_folder_that_is_a_file_is_refused(command, argv, option, tmp_path,
                                                    monkeypatch, capsys):
    target = tmp_path / "a_file"
    target.write_text("not a folder")
    for path in (target, target / "below"):
        status, err = cli(command, [*argv, option, str(path)], monkeypatch, capsys)
        assert_user_error(status, err, str(path), "not a folder")
    assert files_under(tmp_path) == [target] and target.read_text() == "not a folder"


class _Stats:
    """What os.statvfs returns, with a read-only flag and a number of free blocks."""

    def __init__(self, read_only: bool, free_blocks: int):
        self.f_flag = os.ST_RDONLY if read_only else 0
        self.f_bavail, self.f_frsize = free_blocks, 4096


@pytest.mark.parametrize("command, argv, option", OUT_COMMANDS)
@pytest.mark.parametrize("problem, names", [
    ("read-only", ["read-only file system"]),
    ("permission", ["not writable", "permission denied"]),
    ("full", ["is full", "0 bytes free"]),
])
def test_an_output_folder_that_cannot_be_written_is_refused_before_any_work(
        command, argv, option, problem, names, tmp_path, monkeypatch, capsys):
    # The checks as root (who may write anywhere) and without a read-only or full disk: the
    # file system's answers are faked for the folder under test only.
    folder = tmp_path / "results"
    folder.mkdir()
    real_statvfs, real_access = os.statvfs, os.access

    def statvfs(path):
        if Path(path) == folder:
            return _Stats(problem == "read-only", 0 if problem == "full" else 10**6)
        return real_statvfs(path)

    def access(path, mode, *args, **kwargs):
        if Path(path) == folder and problem == "permission":
            return False
        return real_access(path, mode, *args, **kwargs)

    monkeypatch.setattr(eval_io.os, "statvfs", statvfs)
    monkeypatch.setattr(eval_io.os, "access", access)
    target = folder / "out"
    status, err = cli(command, [*argv, option, str(target)], monkeypatch, capsys)
    assert_user_error(status, err, str(target), str(folder), *names)
    assert files_under(tmp_path) == [folder]


@pytest.mark.parametrize("command, argv", [
    ("mozzie-evaluate", EVALUATE),
    ("mozzie-guardians-sweep", ["--quick", "--no-plot", "--workers", "1", "--kr", "0"]),
])
def test_a_disk_that_fills_up_while_writing_is_one_line_naming_the_file(
        command, argv, tmp_path, monkeypatch, capsys):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(eval_io.os, "fsync", full)  # what a full disk does to the writers
    status, err = cli(command, [*argv, "--out", str(tmp_path)], monkeypatch, capsys)
    assert_user_error(status, err, str(tmp_path), ".json", "No space left on device")
    assert not [p for p in files_under(tmp_path) if p.is_file()]  # no temporary file left


def test_run_reports_an_oserror_about_a_path_in_one_line_and_others_in_full(monkeypatch,
                                                                             capsys):
    monkeypatch.delenv("MOZZIE_TRACEBACK", raising=False)

    def refused():
        raise PermissionError(errno.EACCES, "Permission denied", "/srv/results/x.json")

    assert run(refused, prog="prog") == 2
    assert capsys.readouterr().err == "prog: error: /srv/results/x.json: Permission denied\n"

    def broken():
        raise ConnectionResetError(errno.ECONNRESET, "Connection reset by peer")

    with pytest.raises(ConnectionResetError):  # not a user's mistake: the full traceback
        run(broken, prog="prog")


# ----------------------------------------------------------------------- mozzie-evaluate
@pytest.mark.parametrize("extra, names", [
    (["--workers", "0"], ["workers=0", ">= 1"]),
    (["--workers", "-3"], ["workers=-3", ">= 1"]),
    (["--opponent", "BreakAway"], ["opponent='BreakAway'", "pursuit-intercept",
                                   "no opponent"]),
    (["--episodes", str(10**12)], ["episodes=1000000000000", "memory"]),
])
def test_evaluate_refuses_bad_options(extra, names, tmp_path, monkeypatch, capsys):
    argv = [*EVALUATE, *extra, "--out", str(tmp_path)]
    status, err = cli("mozzie-evaluate", argv, monkeypatch, capsys)
    assert_user_error(status, err, *names)
    assert "num_envs" not in err
    assert not files_under(tmp_path)


@pytest.mark.parametrize("task, spec, names", [
    ("guardians-gamma0.9", "RandomSwarming:k_r=5", ["k_r=5", "[0, 1]"]),
    ("pursuit-intercept", "BioInspired:kappa=1e999", ["kappa=inf", "finite"]),
    ("pursuit-intercept", "Naive:mu_star=True", ["mu_star=True", "finite number"]),
    ("pursuit-intercept", "BioInspired:kappa=-5", ["kappa=-5", "> 0"]),
    ("guardians-gamma0.9", "Orbiting:direction=True", ["direction=True", "+1"]),
    ("guardians-vs-intruders", "RandomSwarming:k_r=0.2,k_c=-1e999", ["k_c=-inf", "finite"]),
])
def test_evaluate_refuses_bad_gains_of_a_spec_naming_the_parameter(task, spec, names, tmp_path,
                                                                   monkeypatch, capsys):
    argv = ["--task", task, "--policy", spec, "--episodes", "2", "--out", str(tmp_path)]
    status, err = cli("mozzie-evaluate", argv, monkeypatch, capsys)
    assert_user_error(status, err, repr(spec), *names)
    assert not files_under(tmp_path)


@pytest.mark.parametrize("make, match", [
    (lambda: RandomSwarming(k_r=5), r"^k_r=5 must be in \[0, 1\]"),
    (lambda: BioInspired(kappa=math.inf), r"^kappa=inf must be a finite number"),
    (lambda: BioInspired(kappa=-5), r"^kappa=-5 must be > 0"),
    (lambda: BioInspired(saturated="no"), r"^saturated='no' must be a bool"),
    (lambda: Naive(mu_star=True), r"^mu_star=True must be a finite number"),
    (lambda: Orbiting(eps_orb=1.0, omega_orb=2.0), r"^omega_orb=2.0 must be in \[0, 1\]"),
])
def test_the_baselines_check_their_gains_from_python_as_from_a_spec(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# -------------------------------------------------------------------------- mozzie-train
@pytest.mark.parametrize("extra, names", [
    (["--set", "gamma=2"], ["gamma=2", "(0, 1]"]),
    (["--set", "gae_lambda=-0.5"], ["gae_lambda=-0.5", "[0, 1]"]),
    (["--eval-freq", "-1"], ["eval_freq=-1", ">= 0"]),
    (["--device", "nosuchdevice"], ["device='nosuchdevice'", "not a torch device"]),
    (["--set", "policy_kwargs.activation_fn=Bilinear"],
     ["policy_kwargs.activation_fn='Bilinear'", "not an activation"]),
    (["--set", "gamma=[1"], ["--set 'gamma=[1'", "not valid YAML"]),
])
def test_train_refuses_bad_settings_and_writes_nothing(extra, names, tmp_path, monkeypatch,
                                                       capsys):
    run_dir = tmp_path / "run"
    status, err = cli("mozzie-train", [*TRAIN, "--run-dir", str(run_dir), *extra], monkeypatch,
                      capsys)
    assert_user_error(status, err, *names)
    assert not files_under(tmp_path)


def test_train_refuses_cuda_without_a_gpu(tmp_path, monkeypatch, capsys):
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)  # also on a GPU machine
    run_dir = tmp_path / "run"
    status, err = cli("mozzie-train", [*TRAIN, "--run-dir", str(run_dir), "--device", "cuda"],
                      monkeypatch, capsys)
    assert_user_error(status, err, "device='cuda'", "--device cpu")
    assert not run_dir.exists()  # no run.json claiming a GPU


def test_hyperparams_with_a_python_tag_are_refused_naming_the_file(tmp_path, monkeypatch, capsys):
    evil = tmp_path / "evil.yml"
    marker = tmp_path / "ran"
    evil.write_text(f'!!python/object/apply:os.system ["touch {marker}"]\n')
    run_dir = tmp_path / "run"
    status, err = cli("mozzie-train", [*TRAIN, "--run-dir", str(run_dir),
                                       "--hyperparams", str(evil)], monkeypatch, capsys)
    assert_user_error(status, err, str(evil), "python/object/apply:os.system", "line 1")
    assert not marker.exists() and not run_dir.exists()


def test_eval_freq_0_validates_only_at_the_end(tmp_path):
    from mozzie_train.sb3 import main

    runs = {}
    for freq in (0, 64):
        result = main([*TRAIN, "--timesteps", "128", "--eval-freq", str(freq),
                       "--run-dir", str(tmp_path / f"freq{freq}")])
        runs[freq] = [record["timesteps"] for record in result.evaluations]
    assert runs[0] == [128]  # eval_freq 0: only at the end, as the yml documents
    assert runs[64] == [64, 128]


def test_game_refuses_bad_timesteps_before_writing_its_records(tmp_path, monkeypatch, capsys):
    run_dir = tmp_path / "game"
    status, err = cli("mozzie-game", ["--rounds", "1", "--timesteps", "-1", "--run-dir",
                                      str(run_dir)], monkeypatch, capsys)
    assert_user_error(status, err, "timesteps", "-1", ">= 1")
    assert not files_under(tmp_path)  # neither game.json nor game_run.json


# ----------------------------------------------------------------------- optional extras
@pytest.mark.parametrize("modules, command, argv, extra", [
    (["ray"], "mozzie-evaluate", [*EVALUATE, "--ray", "local"], "rllib"),
    (["ray"], "mozzie-guardians-sweep", ["--quick", "--no-plot", "--ray", "auto"], "rllib"),
    (["pygame"], "mozzie-record", ["--task", "pursuit-intercept", "--policy", "Naive"],
     "render"),
    (["cma"], "mozzie-tune", ["--task", "pursuit-intercept", "--strategy", "Naive"], "tune"),
    (["ray", "ray.rllib"], "mozzie-train-rllib", ["--task", "pursuit-intercept"], "rllib"),
    (["matplotlib"], "mozzie-guardians-sweep", ["--quick", "--workers", "1"], "plot"),
])
def test_a_missing_extra_is_one_line_naming_it_before_any_work(modules, command, argv, extra,
                                                               tmp_path, monkeypatch, capsys):
    from mozzie_eval.common import sweep

    for name in modules:  # as if not installed: importing it raises ImportError
        monkeypatch.setitem(sys.modules, name, None)

    def no_work(*args, **kwargs):
        raise AssertionError("work was started before the missing extra was reported")

    monkeypatch.setattr(sweep, "capture_probability", no_work)
    monkeypatch.chdir(tmp_path)  # the commands' default output folders
    out = ["--out", str(tmp_path / "out")]
    status, err = cli(command, [*argv, *out], monkeypatch, capsys)
    assert_user_error(status, err, extras.install_hint(extra))
    assert not files_under(tmp_path)


def test_require_extra_names_the_extra_and_what_to_do_otherwise(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(extras.MissingExtraError, match=r'^mozzie-x needs figures \(matplotlib\), '
                       r'which is not installed \(.*\): pip install "mozzie-envs\[plot\]", or '
                       r"pass --no-plot$"):
        extras.require_extra("matplotlib", "plot", "mozzie-x", "pass --no-plot")
    extras.require_extra("numpy", "plot", "mozzie-x")  # installed: nothing happens


# ------------------------------------------------------------------ mozzie-capture-regions
@pytest.mark.parametrize("argv, names", [
    (["--alpha", "nan", "--quick"], ["--alpha nan", "finite"]),
    (["--alpha", "inf"], ["--alpha inf", "finite"]),
    (["--gamma", "nan", "--quick"], ["--gamma nan", "finite"]),
])
def test_capture_regions_refuses_non_finite_values(argv, names, tmp_path, monkeypatch, capsys):
    status, err = cli("mozzie-capture-regions", [*argv, "--out", str(tmp_path)], monkeypatch,
                      capsys)
    assert_user_error(status, err, *names)
    assert not files_under(tmp_path)


def test_capture_regions_quick_keeps_the_values_given(capsys):
    quick = capture_regions.parse_args(["--quick"])
    assert (quick.alpha, quick.gamma, quick.trials) == ([0.5], [0.5, 3.0], 4)
    given = capture_regions.parse_args(["--quick", "--alpha", "0.3", "--trials", "6"])
    assert (given.alpha, given.gamma, given.trials) == ([0.3], [0.5, 3.0], 6)
    full = capture_regions.parse_args([])
    assert full.alpha == list(capture_regions.DEFAULT_ALPHA) and full.trials == 200
    with pytest.raises(SystemExit):
        capture_regions.parse_args(["--help"])
    assert "values you give are kept" in " ".join(capsys.readouterr().out.split())
