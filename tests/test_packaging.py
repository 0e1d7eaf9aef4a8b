"""The distribution as a user gets it: the wheel and sdist build and pass ``twine check``, the
wheel carries the baselines, training, evaluation and hyperparameter files under names of its
own, and, installed into a fresh environment, its console scripts run outside any checkout."""

from __future__ import annotations

import os
import site
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mozzie_envs", "mozzie_baselines", "mozzie_train", "mozzie_eval")


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    # --no-isolation: the build backend comes from this environment (the dev extra has it), so
    # the test needs no download.
    subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--sdist", "--wheel",
                    "--outdir", str(out), str(ROOT)], check=True, capture_output=True, text=True)
    return out


def _wheel(dist: Path) -> Path:
    (wheel,) = dist.glob("*.whl")
    return wheel


def test_build_and_twine_check(dist):
    assert len(list(dist.glob("*.tar.gz"))) == 1
    files = [str(p) for p in dist.iterdir()]
    result = subprocess.run([sys.executable, "-m", "twine", "check", "--strict", *files],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_wheel_holds_every_module_under_its_own_names(dist):
    names = zipfile.ZipFile(_wheel(dist)).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info",
                                                                            ".data"))}
    assert top == set(PACKAGES)  # no generic `baselines`, `train`, `eval`
    for folder, package in (("mozzie_envs", "mozzie_envs"), ("baselines", "mozzie_baselines"),
                            ("train", "mozzie_train"), ("eval", "mozzie_eval")):
        for source in (ROOT / folder).rglob("*.py"):
            assert f"{package}/{source.relative_to(ROOT / folder).as_posix()}" in names
    for yml in (ROOT / "train" / "hyperparams").glob("*.yml"):
        assert f"mozzie_train/hyperparams/{yml.name}" in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    scripts = zipfile.ZipFile(_wheel(dist)).read(entry_points).decode()
    for script in ("mozzie-report", "mozzie-evaluate", "mozzie-train", "mozzie-record"):
        assert f"{script} = " in scripts


@pytest.fixture(scope="module")
def installed(dist, tmp_path_factory) -> Path:
    """A fresh virtual environment with the wheel installed; the dependencies come from this
    environment's site-packages through a ``.pth`` (so nothing is downloaded), but not this
    checkout's editable install, whose finder only a processed ``.pth`` would load."""
    env = tmp_path_factory.mktemp("venv")
    venv.create(env, with_pip=False)
    python = env / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; "
                              "print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    ours = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"],
            *site.getsitepackages()}
    Path(purelib, "_dependencies.pth").write_text("\n".join(sorted(ours)) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                    "--no-deps", "--no-index", "--quiet", str(_wheel(dist))], check=True)
    return env


def _run(installed: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{installed / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_installed_wheel_imports_from_itself_outside_the_checkout(installed, tmp_path):
    code = ("import mozzie_baselines.pursuit, mozzie_envs, mozzie_eval.benchmark.report, "
            "mozzie_train.sb3;"
            "from mozzie_baselines.guardians import VelocityAlignment;"
            "print(mozzie_envs.__file__, mozzie_baselines.pursuit.__file__,"
            " mozzie_train.sb3.HYPERPARAMS_DIR / 'ppo.yml')")
    result = _run(installed, tmp_path, str(installed / "bin" / "python"), "-c", code)
    assert result.returncode == 0, result.stderr
    paths = [Path(p) for p in result.stdout.split()]
    for path in paths:
        assert installed in path.parents and ROOT not in path.parents, path
    assert paths[-1].is_file()


def test_console_scripts_run_outside_the_checkout(installed, tmp_path):
    """Training, evaluation (of the trained model), recording and the report, each a few
    seconds, through the installed console scripts only."""
    run_dir, out = tmp_path / "run", tmp_path / "out"
    steps = [
        ("mozzie-train", "--task", "pursuit-intercept", "--timesteps", "128", "--set", "n_envs=2",
         "--set", "n_steps=64", "--set", "batch_size=64", "--eval-freq", "0", "--no-progress",
         "--no-tensorboard", "--run-dir", str(run_dir)),
        ("mozzie-evaluate", "--task", "pursuit-intercept", "--policy", str(run_dir / "model.zip"),
         "--episodes", "2", "--out", str(out)),
        ("mozzie-evaluate", "--task", "guardians-gamma0.9", "--policy", "VelocityAlignment",
         "--episodes", "2", "--out", str(out)),
        ("mozzie-record", "--task", "pursuit-intercept", "--policy", "BioInspired",
         "--max-seconds", "0.2", "--size", "64", "--out", str(out)),
        ("mozzie-report", "--quick", "--tasks", "pursuit-intercept", "--episodes", "2",
         "--no-train", "--no-plots", "--runs", "--out", str(out / "report")),
    ]
    for args in steps:
        result = _run(installed, tmp_path, *args)
        assert result.returncode == 0, (args, result.stderr[-2000:])
    assert (run_dir / "model.zip").is_file()
    assert (out / "evaluate" / "pursuit-intercept-v1").is_dir()
    assert list(out.rglob("*.gif")) and (out / "report" / "report.md").is_file()
    help_ = _run(installed, tmp_path, "mozzie-game", "--help")
    assert help_.returncode == 0 and "usage" in help_.stdout.lower(), help_.stderr
