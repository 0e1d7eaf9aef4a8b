"""The fidelity report: end to end on a tiny budget, its verdicts, its cache, its sources."""

import json
import re

import pytest

from mozzie_eval import fidelity
from mozzie_eval.sweep import Proportion

CHEAP = ["prop5.1", "cor5.1"]


def prop(k, n):
    return vars(Proportion.of(k, n))


def run(tmp_path, *extra):
    return fidelity.main(["--out", str(tmp_path), "--quick", "--trials", "3",
                          "--only", *CHEAP, *extra])


def test_end_to_end_writes_the_table_and_json(tmp_path):
    report = run(tmp_path)
    assert [r["id"] for r in report["rows"]] == CHEAP
    saved = json.loads((tmp_path / "fidelity" / "fidelity.json").read_text())
    assert [r["id"] for r in saved["rows"]] == CHEAP
    for row in saved["rows"]:
        assert set(row) >= {"id", "source", "statement", "measured", "interval", "held",
                            "reason"}
        assert row["held"] or row["reason"]
        assert row["data"]  # the measurement behind the verdict
    text = (tmp_path / "fidelity" / "fidelity.md").read_text()
    assert "| prop5.1 | §5.2.1, Prop. 5.1 (5.1) |" in text
    assert "Budget `quick`: 3 trials per P_cap cell" in text
    # Under Γ < 1 three static trials cannot capture (Prop. 5.1 holds in the simulation).
    assert report["rows"][0]["held"], report["rows"][0]["reason"]


def test_rerun_reuses_the_cache_and_changes_recompute(tmp_path, monkeypatch):
    first = run(tmp_path)
    assert first["cache"]["computed"] > 0 and first["cache"]["reused"] == 0
    second = run(tmp_path)
    assert second["cache"]["computed"] == 0
    assert [r["measured"] for r in second["rows"]] == [r["measured"] for r in first["rows"]]
    # Another trial count is another measurement.
    third = fidelity.main(["--out", str(tmp_path), "--quick", "--trials", "4", "--only", "prop5.1"])
    assert third["cache"]["computed"] > 0
    # So is a change to the code it depends on.
    monkeypatch.setattr(fidelity, "code_version", lambda modules: "changed")
    fourth = run(tmp_path)
    assert fourth["cache"]["reused"] == 0


def test_a_damaged_cache_is_recomputed_not_fatal(tmp_path):
    run(tmp_path)
    (tmp_path / "fidelity" / "cache.json").write_text('{"trunc')
    with pytest.warns(UserWarning, match="truncated or damaged"):
        again = run(tmp_path)
    assert again["cache"]["reused"] == 0 and again["rows"][0]["held"]


def test_every_claim_names_its_source():
    ids = [c.id for c in fidelity.CLAIMS]
    assert len(ids) == len(set(ids)) and tuple(ids) == fidelity.CLAIM_IDS
    pattern = re.compile(r"(§\d+\.\d+|Fig\. \d\.\d+|Table \d\.\d|\(\d\.\d+\)|Prop\. \d\.\d|"
                         r"Cor\. \d\.\d)")
    for claim in fidelity.CLAIMS:
        assert pattern.search(claim.source), claim.id
        assert claim.statement and callable(claim.measure) and callable(claim.judge)
    required = {"fig4.6-radial", "fig4.7-J", "fig4.7-Etot", "table4.2-uA", "prop5.1", "cor5.1",
                "cor5.2", "v0-5.6", "gamma-prime-5.28", "fig5.3", "fig5.7", "fig5.9-kr0",
                "fig5.9a-optimum", "fig5.11", "sec6.2.3-grouping"}
    assert required <= set(ids)


def test_exact_proportions_need_every_trial():
    assert fidelity.exact_proportion({"a": prop(0, 300), "b": prop(0, 10)}, 0.0) == (True, "")
    held, why = fidelity.exact_proportion({"a": prop(0, 300), "b": prop(1, 300)}, 0.0)
    assert not held and "b: 1/300" in why
    held, why = fidelity.exact_proportion({"a": prop(299, 300)}, 1.0)
    assert not held and "299/300" in why
    assert fidelity.exact_proportion({"a": prop(0, 0)}, 1.0) == (False, "no trials to judge")


def test_approximate_proportions_use_the_interval():
    assert fidelity.approx_proportion({"a": prop(2, 300)}, 0.0)[0]  # [0.002, 0.024]
    held, why = fidelity.approx_proportion({"a": prop(30, 300)}, 0.0)
    assert not held and "30/300" in why
    assert not fidelity.approx_proportion({"a": prop(140, 300)}, 0.0)[0]  # 0.47 (issue 11)


def test_orderings_name_the_laws_that_break_them():
    assert fidelity.smallest({"A": 1.0, "B": 2.0, "C": 3.0}, "A") == (True, "")
    held, why = fidelity.smallest({"A": 3.58, "B": 5.9, "N1": 3.43}, "A")
    assert not held and "N1" in why and "B" not in why
    assert not fidelity.smallest({"A": 1.0, "B": 1.0}, "A")[0]  # a tie is not "smallest"
    assert fidelity.smallest({"A": 3.2, "B": 2.9}, "A", largest=True)[0]


def test_interior_optimum_and_its_motion():
    kr = [0.0, 0.3, 0.9]
    assert fidelity.interior_optimum(kr, [prop(0, 300), prop(150, 300), prop(60, 300)])[0]
    held, why = fidelity.interior_optimum(kr, [prop(0, 300), prop(50, 300), prop(90, 300)])
    assert not held and "edge" in why
    held, why = fidelity.interior_optimum(kr, [prop(100, 300), prop(105, 300), prop(9, 300)])
    assert not held and "beyond the intervals" in why
    assert fidelity.non_decreasing(["Γ=0.9", "Γ=0.7", "Γ=0.5"], [0.2, 0.3, 0.5])[0]
    assert not fidelity.non_decreasing(["a", "b"], [0.3, 0.3])[0]  # did not move
    held, why = fidelity.non_decreasing(["a", "b", "c"], [0.3, 0.2, 0.5])
    assert not held and "a → b" in why


def synthetic_curves(best_kr):
    kr = [0.0, 0.1, 0.3, 0.5, 0.9]
    curves = {}
    for name, b in best_kr.items():
        curves[name] = [prop(150 if k == b else 30, 300) if k else prop(0, 300) for k in kr]
    return {"kr": kr, "curves": curves}


def test_fig_5_9_verdict_on_synthetic_curves():
    good = fidelity.judge_optimum_moves(synthetic_curves({"Γ=0.9": 0.1, "Γ=0.7": 0.3,
                                                          "Γ=0.5": 0.5}))
    assert good["held"] and good["reason"] == "" and "K_r* = 0.5" in good["measured"]
    bad = fidelity.judge_optimum_moves(synthetic_curves({"Γ=0.9": 0.3, "Γ=0.7": 0.1,
                                                         "Γ=0.5": 0.9}))
    assert not bad["held"]
    assert "Γ=0.5: maximum at the grid edge" in bad["reason"] and "decreases" in bad["reason"]


def test_game_verdict_needs_a_gain_against_every_strategy():
    def interval(mean):
        return {"mean": mean, "ci": (mean - 0.1, mean + 0.1)}

    data = {"grouping_gain": {"Static": interval(0.9), "Circling": interval(0.6)},
            "best_response": {"Static": "grouped", "Circling": "grouped"}}
    assert fidelity.judge_game(data)["held"]
    data["grouping_gain"]["Circling"] = interval(-0.05)
    row = fidelity.judge_game(data)
    assert not row["held"] and row["reason"].endswith("against Circling")


def test_naive_row_of_table_4_2_holds_if_one_naive_law_does():
    def metrics(t_cap, e_tot):
        return {"T_cap": {k: {"mean": v} for k, v in t_cap.items()},
                "E_tot": {k: {"mean": v} for k, v in e_tot.items()}}

    laws = fidelity.CHAPTER_4_LAWS
    t = dict(zip(laws, [2.9, 2.9, 2.7, 3.2, 2.5], strict=True))
    e = dict(zip(laws, [2.6, 5.7, 8.0, 1.8, 9.0], strict=True))
    assert fidelity._naive_table_judge({"metrics": metrics(t, e)})["held"]  # Naive2
    e["Naive2"] = 3.0
    row = fidelity._naive_table_judge({"metrics": metrics(t, e)})
    assert not row["held"] and "Naive1" in row["reason"] and "Naive2" in row["reason"]
