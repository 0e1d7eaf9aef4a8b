"""Sweeps and tuning on Ray: every script's ``--ray`` run equals its local run, chunk for chunk.

They run on the session's local Ray instance (``ray_session``; the executor joins it). Skipped
where Ray is not installed (the dev environment); CI runs them in the RLlib environment.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.tasks import get_task
from mozzie_eval.benchmark import tune
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import make_policy
from mozzie_eval.common.io import to_jsonable
from mozzie_eval.common.ray_backend import RayExecutor, open_executor
from mozzie_eval.common.sweep import OUTCOMES, capture_probability
from mozzie_eval.figures import capture_regions, guardians_sweep, payoff_matrix, swarm_speed

#: Shortened episodes: the intruders arrive within a few seconds.
SHORT = {"warmup": 2.0, "max_time": 6.0, "intruder_distance": 6.0}


@pytest.fixture(scope="module")
def ray_executor(ray_session):
    executor = RayExecutor("auto")
    yield executor
    executor.shutdown()  # leaves the session's instance running (it did not start it)
    assert ray_session.is_initialized()


def test_ray_capture_probability_equals_the_local_run(ray_executor):
    config = dataclasses.replace(GuardiansConfig(n_guardians=4), **SHORT)
    policy = make_policy("RandomSwarming:k_r=0.2", "guardians")
    local = capture_probability(config, policy, 10, seed=3, chunk=3)
    remote = capture_probability(config, policy, 10, seed=3, chunk=3, executor=ray_executor)
    for name in OUTCOMES:
        np.testing.assert_array_equal(remote.outcomes[name], local.outcomes[name])
    assert remote.p_cap == local.p_cap and remote.env_steps == local.env_steps > 0


def _cells(path):
    """The stored cells without where and how long they ran."""
    def outcome(record):
        return {k: outcome(v) if isinstance(v, dict) else v for k, v in record.items()
                if k not in ("seconds", "workers")}

    return outcome(json.loads(path.read_text(encoding="utf-8"))["cells"])


def test_ray_guardians_sweep_equals_the_local_run(tmp_path, ray_session, capsys):
    argv = ["--quick", "--no-plot", "--kr", "0", "0.5"]
    guardians_sweep.main(argv + ["--workers", "1", "--out", str(tmp_path / "local")])
    guardians_sweep.main(argv + ["--ray", "auto", "--out", str(tmp_path / "ray")])
    assert "Ray (auto)" in capsys.readouterr().out
    name = "guardians_sweep/random.json"
    local, remote = _cells(tmp_path / "local" / name), _cells(tmp_path / "ray" / name)
    assert local == remote and len(local) == 2


def test_ray_payoff_matrix_equals_the_local_run(tmp_path, ray_session):
    argv = ["--quick", "--no-plot", "--guardians", "Static", "VelocityAlignment"]
    local = payoff_matrix.main(argv + ["--workers", "1", "--out", str(tmp_path / "local")])
    remote = payoff_matrix.main(argv + ["--ray", "auto", "--out", str(tmp_path / "ray")])
    for key in ("cells", "best_responses"):
        assert (json.dumps(to_jsonable(local["report"][key]), sort_keys=True)
                == json.dumps(to_jsonable(remote["report"][key]), sort_keys=True))
    for key, records in local["records"].items():
        for name, values in records.items():
            np.testing.assert_array_equal(remote["records"][key][name], values)
    assert remote["report"]["ray"] == "auto" and local["report"]["ray"] is None


@pytest.mark.parametrize(("task", "spec", "opponent"), [
    ("guardians-gamma0.9", "RandomSwarming:k_r=0.2", None),
    ("guardians-vs-intruders", "VelocityAlignment", "BreakAway"),
])
def test_ray_evaluate_equals_the_local_run(task, spec, opponent, ray_executor):
    local = evaluate(task, spec, opponent=opponent, episodes=6, quick=True)
    remote = evaluate(task, spec, opponent=opponent, episodes=6, quick=True,
                      executor=ray_executor)
    assert remote["metrics"] == local["metrics"] and remote["env_steps"] == local["env_steps"]


def test_ray_tuner_equals_the_local_run(tmp_path, ray_executor):
    pytest.importorskip("cma")
    task = get_task("guardians-gamma0.9")
    tiny = {"episodes": 2, "generations": 1, "popsize": 2, "seed": 7, "initial_samples": 0,
            "grid": False}
    local = tune.tune(task, "RandomSwarming", tmp_path / "local", **tiny)
    remote = tune.tune(task, "RandomSwarming", tmp_path / "ray", executor=ray_executor, **tiny)
    assert remote["history"] == local["history"] and remote["spec"] == local["spec"]


def test_ray_swarm_speed_equals_the_local_run(tmp_path, ray_session):
    argv = ["--kr", "0.5", "--w-range", "0.5", "5", "3", "--envs", "2", "--settle", "0.5",
            "--measure", "1"]
    local = swarm_speed.main(argv + ["--workers", "1", "--out", str(tmp_path / "local")])
    remote = swarm_speed.main(argv + ["--ray", "auto", "--out", str(tmp_path / "ray")])
    assert remote["rows"] == local["rows"] and remote["dict_literal"] == local["dict_literal"]


def test_ray_capture_regions_equal_the_local_run(tmp_path, ray_session):
    local = capture_regions.main(["--quick", "--workers", "1", "--out", str(tmp_path / "l")])
    remote = capture_regions.main(["--quick", "--ray", "auto", "--out", str(tmp_path / "r")])

    def outcomes(report):
        return [{k: v for k, v in p.items() if k != "seconds"} for p in report["points"]]

    assert outcomes(remote) == outcomes(local)
    assert any(p["simulated"] for p in local["points"])


def test_ray_open_executor_picks_the_backend(ray_session):
    with open_executor(1) as none:
        assert none is None
    with open_executor(1, "auto") as executor:
        assert isinstance(executor, RayExecutor) and executor.workers >= 1
    with pytest.raises(ValueError, match="ray=''"):
        RayExecutor("")


def _ray_tutorial_blocks():
    from test_readme import RAY_TUTORIALS, ROOT, python_blocks
    return [pytest.param(page, index, code, id=f"{page.relative_to(ROOT).as_posix()}-{index}")
            for page in RAY_TUTORIALS for index, code in enumerate(python_blocks(page))]


@pytest.mark.parametrize(("page", "index", "code"), _ray_tutorial_blocks())
def test_ray_and_rllib_tutorials_run_as_scripts(page, index, code, tmp_path):
    """The tutorials that need Ray (docs/tutorials/rllib.md, ray_sweep.md) run as scripts."""
    pytest.importorskip("ray.rllib", reason="RLlib is not installed (pip install ray[rllib])")
    from test_readme import run_block
    run_block(page, index, code, tmp_path)
