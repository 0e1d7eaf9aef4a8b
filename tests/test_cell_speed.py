"""mozzie-cell-speed runs the sweep's cells and reports them (its timings are not tested)."""

import json

from mozzie_eval.speed.cell_speed import main, parse_args


def test_cell_speed_reports_each_cell(tmp_path, capsys):
    report = main(["--strategies", "alignment", "--warmups", "default", "12", "--trials", "3",
                   "--workers", "1", "--out", str(tmp_path)])
    cells = report["cells"]
    assert [c["warmup"] for c in cells] == [cells[0]["warmup"], 12.0]
    assert all(c["env_steps"] > 0 and c["trials"] == 3 for c in cells)
    assert cells[1]["env_steps"] > cells[0]["env_steps"]  # the later intruder: more steps
    saved = json.loads((tmp_path / "cell_speed" / "cell_speed.json").read_text())
    assert saved["cells"] == cells
    assert "alignment" in capsys.readouterr().out


def test_cell_speed_refuses_a_bad_warmup(capsys):
    import pytest

    with pytest.raises(SystemExit):
        parse_args(["--warmups", "soon"])
    assert "--warmups" in capsys.readouterr().err
