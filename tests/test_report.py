"""mozzie_eval.benchmark.report on a tiny budget: every section, plot and file, and a rerun that
reuses
them."""

from __future__ import annotations

import dataclasses
import json
from importlib import import_module

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

from mozzie_envs.tasks import get_task  # noqa: E402
from mozzie_eval.benchmark import (  # noqa: E402
    report,
    report_curves,
    report_quick,
    report_runs,
    report_sweeps,
    report_tables,
)
from mozzie_eval.ceiling import planner_specs  # noqa: E402

TASKS = ("pursuit-intercept", "guardians-gamma0.9", "guardians-vs-intruders")
TINY_TRAINING = ["n_envs=2", "n_steps=64", "batch_size=64", "eval_freq=0", "eval_episodes=2",
                 "checkpoint_freq=0", "policy_kwargs.net_arch=[16]"]


@pytest.fixture(scope="module")
def tiny_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    argv = ["--quick", "--tasks", *TASKS, "--episodes", "2", "--workers", "1",
            "--train-timesteps", "128", "--train-seeds", "1", "--train-set", *TINY_TRAINING,
            "--runs", "--out", str(out)]
    return out, argv, report.main(argv)


def test_report_covers_every_task_with_baselines_and_the_quick_run(tiny_report):
    out, _, data = tiny_report
    text = (out / "report.md").read_text()
    for name in TASKS:
        assert f"## {get_task(name).id}" in text
    assert "## Summary" in text and "Headline" in text
    rows = data["sections"]["pursuit-intercept-v1/pursuer"]
    kinds = [r["kind"] for r in rows]
    assert kinds.count("scripted") == len(get_task("pursuit-intercept").side().baselines)
    assert kinds.count("learned") == 1  # the quick PPO run (--train-seeds 1)
    quick = data["quick_training"]
    assert [s["seed"] for s in quick["seeds"]] == [0]
    assert quick["learned"] == sum(s["p_cap"] >= report_quick.LEARNED_P_CAP for s in quick["seeds"])
    assert "## The quick run" in text and "of 1 seeds learned" in text
    assert all(r["episodes"] == 2 for r in rows)
    game = data["sections"][f"{get_task('guardians-vs-intruders').id}/game"]
    game_task = get_task("guardians-vs-intruders")
    assert set(game["guardians"]) == {*game_task.side("guardians").baselines,
                                      *planner_specs(game_task, "guardians")}
    for name in ("learning_curves.png", "pcap.png", "pursuit_paths.png", "guardian_paths.png",
                 "guardians-vs-intruders_jg.png", "tasks.md", "report.json", "cache.json"):
        assert (out / name).is_file(), name
    tasks_page = (out / "tasks.md").read_text()
    assert "best bio-inspired baseline" in tasks_page and "planner: " in tasks_page
    assert get_task("guardians-gamma0.9").id in tasks_page


def test_report_numbers_are_those_of_eval_evaluate(tiny_report):
    from mozzie_eval.benchmark.evaluate import evaluate

    _, _, data = tiny_report
    row = next(r for r in data["sections"][f"{get_task('guardians-gamma0.9').id}/guardians"]
               if r["policy"] == "VelocityAlignment")
    direct = evaluate("guardians-gamma0.9", "VelocityAlignment", episodes=2)
    assert row["score"]["estimate"] == direct["score"]["estimate"]
    assert row["score"]["ci"] == pytest.approx(list(direct["score"]["ci"]))


def test_rerun_reuses_the_cache_and_the_trained_model(tiny_report):
    out, argv, _ = tiny_report
    model = next((out / "runs").glob("**/model.zip"))
    stamp = model.stat().st_mtime_ns
    entries = len(json.loads((out / "cache.json").read_text()))
    again = report.main(argv)
    assert len(json.loads((out / "cache.json").read_text())) == entries
    assert model.stat().st_mtime_ns == stamp
    assert again["sections"].keys() == tiny_report[2]["sections"].keys()


def _reproduce_block(out) -> list[str]:
    text = (out / "report.md").read_text()
    block = text.split("## Reproduce", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    return block.strip().splitlines()


def test_reproduce_commands_work(tiny_report, tmp_path, monkeypatch):
    """Every command of the Reproduce block is a console script's valid command line; the quick
    run's (trained from Python) trains the same run again."""
    import shlex

    from mozzie_eval.cli import COMMANDS
    from mozzie_train.sb3 import main as train_main

    out, argv, _ = tiny_report
    commands = [shlex.split(line) for line in _reproduce_block(out)]
    assert [c[0] for c in commands] == ["mozzie-train", "mozzie-report"]
    for command in commands:
        import_module(COMMANDS[command[0]]).parse_args(command[1:])  # SystemExit if not
    assert commands[1][1:] == argv
    monkeypatch.chdir(tmp_path)
    again = train_main(commands[0][1:] + ["--no-progress"])
    original = json.loads(next((out / "runs").glob("**/run.json")).read_text())
    assert again.num_timesteps == original["num_timesteps"]
    assert json.loads((again.run_dir / "run.json").read_text())["hyperparams"] == \
        original["hyperparams"]


def test_reproduce_command_of_recorded_argv(tmp_path):
    def run_with(argv, folder):
        folder.mkdir(parents=True)
        (folder / "run.json").write_text(json.dumps({"argv": argv, "timesteps": 64}))
        return report_runs.Run(task="pursuit-intercept-v1", team="pursuer", algo="ppo", seed=0,
                          model=folder / "model.zip", folder=folder, timesteps=64)

    sb3 = run_with(["/src/train/sb3.py", "--task", "pursuit-noisy", "--seed", "0"], tmp_path / "a")
    game = run_with(["/venv/bin/mozzie-game", "--rounds", "1"], tmp_path / "g" / "round0_guardians")
    (tmp_path / "g" / "game.json").write_text("{}")
    assert report_runs.reproduce_command(sb3) == "mozzie-train --task pursuit-noisy --seed 0"
    assert report_runs.reproduce_command(game) == "mozzie-game --rounds 1"
    python = run_with(["/usr/bin/pytest"], tmp_path / "g2" / "round1_intruders")
    (tmp_path / "g2" / "game.json").write_text("{}")
    assert report_runs.reproduce_command(python).startswith("# ")


def test_report_lists_the_models_before_loading_them(tiny_report, capsys):
    out, argv, _ = tiny_report
    report.main(argv)
    printed = capsys.readouterr().out
    model = str(next((out / "runs").glob("**/best_model.zip")))  # the validation's choice
    assert "loading 1 trained model(s)" in printed and model in printed
    assert printed.index(model) < printed.index("evaluating")


def test_runs_of_an_older_task_version_are_evaluated_on_the_current_one(tmp_path):
    folder = tmp_path / "pursuit-intercept-v0" / "ppo_pursuer_seed0"
    folder.mkdir(parents=True)
    (folder / "model.zip").write_bytes(b"")
    (folder / "run.json").write_text(json.dumps({"task": {"id": "pursuit-intercept-v0"},
                                                 "team": "pursuer", "algo": "ppo"}))
    run, = report_runs.find_runs([tmp_path])
    assert run.stale and run.task_name == "pursuit-intercept"
    assert "trained on pursuit-intercept-v0" in run.label
    seen = []
    rows = report_tables.side_rows(get_task("pursuit-intercept"), "pursuer", [run],
                            lambda task, spec, team, label=None: seen.append((task.id, label))
                            or {"policy": label or spec})
    assert rows[-1]["kind"] == "learned" and seen[-1] == ("pursuit-intercept-v1", run.label)
    current = dataclasses.replace(run, task="pursuit-intercept-v1")
    assert not current.stale and "trained on" not in current.label


def test_learning_curves_draw_the_best_tuned_scripted_baseline():
    """The horizontal line of each panel is the tuned baseline with the best validation score of
    that task version and side; none for an older version or a side without tuned entries."""
    import json as _json

    from mozzie_envs.tasks import TUNED_BASELINES_FILE

    tuned = _json.loads(TUNED_BASELINES_FILE.read_text(encoding="utf-8"))["tasks"]
    for name in ("guardians-strategy-gamma0.5", "pursuit-noisy"):
        task = get_task(name)
        entries = [e for e in tuned[name]["baselines"] if e["team"] == task.team]
        expected = max(e["validation"]["estimate"] for e in entries)
        best = report_curves.tuned_best(task.id, task.team)
        assert best["validation"]["estimate"] == expected
    assert report_curves.tuned_best("guardians-gamma0.9-v0", "guardians") is None


def test_learning_curves_are_read_against_the_best_bio_the_planner_and_the_ceiling():
    task = get_task("guardians-gamma0.5")

    def row(policy, kind, value):
        return {"policy": policy, "kind": kind, "higher_is_better": True,
                "score": {"estimate": value}}

    rows = [row("Orbiting", "scripted", 0.30), row("Orbiting:r_min=0.1", "scripted", 0.357),
            row("Planner:r_min=0.1", "planner", 0.777), row("PPO seed0", "learned", 0.9)]
    ceilings = {task.id: {"bounds": {"omniscient": {"bound": {"estimate": 1.0}},
                                     "own-sight": {"bound": {"estimate": 0.866}}}}}
    lines = report_curves.reference_lines(task.id, "guardians", {f"{task.id}/guardians": rows},
                                   ceilings)
    assert [(value, style) for _, value, style in lines] == [(0.357, ":"), (0.777, "--"),
                                                             (1.0, "-.")]
    assert "Orbiting (tuned) 0.357" in lines[0][0] and "Planner 0.777" in lines[1][0]
    assert "omniscient" in lines[2][0]
    # Without the report's section: the best tuned baseline's validation score, no ceiling.
    fallback = report_curves.reference_lines(task.id, "guardians", None, None)
    assert len(fallback) == 1 and fallback[0][0].startswith("best tuned scripted")


def test_a_learned_swarm_is_swept_in_its_own_track(tmp_path):
    from pathlib import Path

    sweep_task = get_task(report_sweeps.SWEEP_TASK)
    for task_id, control in (("guardians-strategy-gamma0.5-v1", "strategy"),
                             ("guardians-gamma0.5-v1", "full")):
        run = report_runs.Run(task=task_id, team="guardians", algo="ppo", seed=0,
                         model=Path("m.zip"), folder=tmp_path, timesteps=1)
        base = report_sweeps._sweep_base(run, sweep_task)
        assert base.config.control == control
        assert base.config.intruder_speed == sweep_task.config.intruder_speed


def test_the_sweeps_over_gamma_take_one_seed_of_each_recipe(tmp_path):
    from pathlib import Path

    def run(task: str, folder: str, seed: int):
        return report_runs.Run(task=task, team="guardians", algo="ppo", seed=seed,
                               model=Path(f"{folder}/best_model.zip"), folder=tmp_path / folder,
                               timesteps=1)

    runs = [run("guardians-gamma0.9-v2", "ppo_guardians_planner_seed2", 2),
            run("guardians-gamma0.9-v2", "ppo_guardians_planner_seed0", 0),
            run("guardians-gamma0.9-v2", "ppo_guardians_seed1", 1),
            run("guardians-strategy-gamma0.9-v2", "ppo_guardians_planner_seed1", 1)]
    kept = report_sweeps.first_seed_of_each_recipe(runs)
    assert [(r.task, r.folder.name) for r in kept] == [
        ("guardians-gamma0.9-v2", "ppo_guardians_planner_seed0"),
        ("guardians-gamma0.9-v2", "ppo_guardians_seed1"),
        ("guardians-strategy-gamma0.9-v2", "ppo_guardians_planner_seed1")]


def test_a_published_run_with_its_best_model_alone_is_found(tmp_path):
    """A run published with best_model.zip only (its final model's validation is in
    evaluations.csv) is a run; a run.json with neither model is not (unless it is RLlib's)."""
    kept = tmp_path / "t" / "ppo_pursuer_seed0"
    kept.mkdir(parents=True)
    (kept / "run.json").write_text(json.dumps({"task": {"id": "pursuit-noisy-v1"},
                                               "team": "pursuer", "algo": "ppo", "seed": 0}))
    (kept / "best_model.zip").write_bytes(b"")
    empty = tmp_path / "t" / "ppo_pursuer_seed1"
    empty.mkdir()
    (empty / "run.json").write_text((kept / "run.json").read_text())
    runs = report_runs.find_runs([tmp_path])
    assert [run.model for run in runs] == [kept / "best_model.zip"]
