"""mozzie-train-speed trains each setting and reports what the runs logged (timings not tested)."""

import json

import pytest

from mozzie_eval.speed.train_speed import SETTINGS, main, parse_args, widen


def test_widen_keeps_the_rollout_size():
    assert widen({"n_envs": 8, "n_steps": 128}) == {"n_envs": 64, "n_steps": 16}
    with pytest.raises(ValueError, match="n_steps=100 must be a multiple of 8"):
        widen({"n_envs": 8, "n_steps": 100})


def test_train_speed_reports_each_setting(tmp_path, capsys):
    report = main(["--task", "pursuit-intercept", "--timesteps", "2048", "--repeats", "1",
                   "--settings", "recipe", "wide", "--out", str(tmp_path)])
    recipe, wide = report["rows"]
    assert (recipe["setting"], wide["setting"]) == ("recipe", "wide")
    assert "n_envs" not in recipe and (wide["n_envs"], wide["n_steps"]) == (128, 16)
    for row in (recipe, wide):
        assert row["timesteps"] == 2048 and row["torch_threads"] == 1
        assert row["samples_per_s"] > 0 and row["rollout_s"] > 0 and row["update_s"] > 0
    assert recipe["speedup"] == 1.0
    saved = json.loads((tmp_path / "train_speed" / "pursuit-intercept-v1.json").read_text())
    assert saved["rows"] == report["rows"]
    assert "wide" in capsys.readouterr().out


def test_train_speed_refuses_bad_arguments(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--settings", "fast"])
    with pytest.raises(SystemExit):
        parse_args(["--repeats", "0"])
    assert "--repeats" in capsys.readouterr().err
    assert SETTINGS["recipe"] == (False, 1)


def test_train_speed_measures_a_changed_recipe(tmp_path):
    """--set changes the recipe of every setting (an earlier one, to compare before/after)."""
    report = main(["--task", "pursuit-intercept", "--timesteps", "2048", "--repeats", "1",
                   "--settings", "recipe", "wide", "--set", "n_steps=64", "--set", "n_envs=32",
                   "--out", str(tmp_path)])
    recipe, wide = report["rows"]
    assert report["changes"] == {"n_steps": 64, "n_envs": 32}
    assert (recipe["n_envs"], recipe["n_steps"]) == (32, 64)
    assert (wide["n_envs"], wide["n_steps"]) == (256, 8)
