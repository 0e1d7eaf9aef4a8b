"""mozzie-mosquito-swarms: the Fig. 2.3 / 2.7 fractions and densities of the three models."""

import json

import numpy as np
import pytest

from mozzie_eval.figures.mosquito_swarms import MODELS, main, parse_args


def test_reports_every_model_with_per_swarm_fractions(tmp_path, capsys):
    report = main(["--swarms", "2", "--frames", "120", "--males", "4", "--out", str(tmp_path)])
    assert set(report["models"]) == set(MODELS)
    for result in report["models"].values():
        share = result["above_r_star"]
        assert len(result["per_swarm"]) == 2 and share["n"] == 2
        assert share["estimate"] == pytest.approx(np.mean(result["per_swarm"]))
        width = np.diff(report["bin_edges"])
        assert float(np.dot(result["density"], width)) == pytest.approx(1.0)
    saved = json.loads((tmp_path / "mosquito_swarms" / "correlation.json").read_text())
    assert saved["models"].keys() == report["models"].keys()
    assert (tmp_path / "mosquito_swarms" / "fig2_3_correlation.png").stat().st_size > 0
    assert "above r*" in capsys.readouterr().out


def test_refuses_too_few_swarms(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--swarms", "1"])
    assert "--swarms" in capsys.readouterr().err
