"""mozzie-mating-success: alignment on against off on the same seeds, with intervals."""

import json

import numpy as np
import pytest

from mozzie_eval.figures.mating_success import main, parse_args, ratio_interval


def test_reports_both_settings(tmp_path, capsys):
    report = main(["--swarms", "20", "--horizon", "4", "--out", str(tmp_path)])
    assert list(report["results"]) == ["alignment (nu_a = 0.3)", "no alignment (nu_a = 0)"]
    for stats in report["results"].values():
        p = stats["p_coupled"]
        assert p["n"] == 20 and p["ci"][0] <= p["estimate"] <= p["ci"][1]
        s = stats["success_per_pursuit"]
        assert np.isnan(s["estimate"]) or 0.0 <= s["estimate"] <= 1.0
    saved = json.loads((tmp_path / "mating_success" / "mating_success.json").read_text())
    assert saved["results"].keys() == report["results"].keys()
    assert "success per ended pursuit" in capsys.readouterr().out


def test_ratio_interval_brackets_the_pooled_ratio():
    num, den = np.array([1.0, 2.0, 0.0, 3.0]), np.array([2.0, 2.0, 1.0, 4.0])
    r = ratio_interval(num, den, seed=0)
    assert r["estimate"] == pytest.approx(6 / 9) and r["ci"][0] <= r["estimate"] <= r["ci"][1]


def test_bad_arguments(capsys):
    for argv in (["--swarms", "1"], ["--horizon", "0"], ["--nu-a", "0"]):
        with pytest.raises(SystemExit):
            parse_args(argv)
