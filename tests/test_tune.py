"""mozzie-tune: the K_r grid and CMA-ES search, resume (a JSON state replayed; a planted pickle
never loaded), common random numbers, bounds, the task-baselines file (merged, per side, under
--out, never the shipped one; the MOZZIE_TUNED_BASELINES override), Orbiting/Circling as task
baselines, and the pursuit laws (their spaces, the direction of J, their tuned specs as task
baselines)."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from mozzie_envs import tasks as tasks_mod
from mozzie_envs.tasks import (
    PURSUIT_BASELINES,
    TUNED_BASELINES_ENV,
    TUNED_BASELINES_FILE,
    VALIDATION_OFFSET,
    _with_tuned,
    get_task,
    tuned_baselines,
    tuned_baselines_file,
    tuned_entries,
)
from mozzie_eval.benchmark import tune as tune_mod
from mozzie_eval.benchmark import tune_space
from mozzie_eval.benchmark.evaluate import evaluate
from mozzie_eval.benchmark.policies import make_policy, parse_spec

TASK = get_task("guardians-gamma0.9")
#: A tiny budget: 2 episodes per evaluation, 2 generations of 3 candidates.
TINY = {"episodes": 2, "generations": 2, "popsize": 3, "seed": 7, "initial_samples": 0}


@pytest.fixture
def short_grid(monkeypatch):
    monkeypatch.setattr(tune_mod, "K_R_GRID", (0.1, 0.6))


def _without_time(result):
    return {k: v for k, v in result.items() if k != "seconds"}


def test_grid_and_cma_give_a_valid_spec_within_bounds(tmp_path, short_grid):
    result = tune_mod.tune(TASK, "RandomSwarming", tmp_path, **TINY)
    phases = [r["phase"] for r in result["history"]]
    assert phases[:3] == ["default", "grid", "grid"]
    assert phases.count("cma0") + phases.count("cma1") <= 6 and "cma1" in phases
    assert result["budget"]["evaluations_planned"] == 1 + 2 + 2 * 3
    name, kwargs = parse_spec(result["spec"])
    assert name == "RandomSwarming" and kwargs == result["params"]
    make_policy(result["spec"], "guardians", TASK.config).bind(TASK.config)  # playable
    space = tune_space.search_space("RandomSwarming", TASK.config)
    for record in result["history"]:
        for key, value in record["params"].items():
            low, high = space[key]
            assert low <= value <= high, (key, value)
    best = max(r["estimate"] for r in result["history"])
    assert result["score"]["estimate"] == best
    assert result["validation_seed"] == TASK.seed + VALIDATION_OFFSET
    written = json.loads((tmp_path / "tune" / TASK.id / "RandomSwarming.json").read_text())
    assert written["spec"] == result["spec"]


def test_common_random_numbers_same_candidate_same_score():
    spec = "RandomSwarming:k_r=0.3,w=1.1"
    first = tune_mod.score_candidate(TASK, spec, "guardians", 3, 1)
    second = tune_mod.score_candidate(TASK, spec, "guardians", 3, 1)
    assert first == second
    # and it is the validation episodes, not the test episodes
    val = evaluate(TASK, spec, episodes=3, seed=TASK.seed + VALIDATION_OFFSET)
    assert first["estimate"] == val["score"]["estimate"]


@pytest.mark.parametrize("crash_at", [3, 6])  # inside the first, the second CMA-ES generation
def test_resume_continues_and_matches_an_uninterrupted_run(tmp_path, short_grid, monkeypatch,
                                                           crash_at):
    whole = tune_mod.tune(TASK, "Orbiting", tmp_path / "whole", **TINY)
    assert len(whole["history"]) > crash_at
    real = tune_mod.score_candidate
    calls = {"n": 0}

    def crashing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == crash_at:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_mod, "score_candidate", crashing)
    with pytest.raises(KeyboardInterrupt):
        tune_mod.tune(TASK, "Orbiting", tmp_path / "cut", **TINY)
    monkeypatch.setattr(tune_mod, "score_candidate", real)
    before = len(_state(tmp_path / "cut")["history"])
    assert before == crash_at - 1
    # A crash in the second generation leaves the first told: the resume replays it.
    assert len(_state(tmp_path / "cut")["generations"]) == (crash_at > 4)
    counted = {"n": 0}

    def counting(*args, **kwargs):
        counted["n"] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_mod, "score_candidate", counting)
    resumed = tune_mod.tune(TASK, "Orbiting", tmp_path / "cut", **TINY)
    assert counted["n"] == len(whole["history"]) - before  # continued, not restarted
    assert _without_time(resumed) == _without_time(whole)
    assert _state(tmp_path / "cut") == _state(tmp_path / "whole")  # the same search state


def _state(out, strategy="Orbiting"):
    """The JSON search state of ``strategy`` under ``out``."""
    return json.loads((out / "tune" / TASK.id / f"{strategy}.state.json").read_text())


def test_search_state_is_plain_json_and_a_planted_pickle_is_never_loaded(tmp_path):
    folder = tmp_path / "tune" / TASK.id
    folder.mkdir(parents=True)
    marker = tmp_path / "pwned"

    class Planted:  # unpickling it creates the file it names
        def __init__(self, path):
            self.path = path

        def __reduce__(self):
            return (Path.touch, (self.path,))

    probe = tmp_path / "probe"
    pickle.loads(pickle.dumps(Planted(probe)))
    assert probe.exists()  # the planted file is live: loading it would run code
    (folder / "Circling.state.pkl").write_bytes(pickle.dumps(Planted(marker)))
    kwargs = {"episodes": 2, "generations": 1, "popsize": 2, "initial_samples": 0}
    with pytest.warns(UserWarning, match=r"ignoring .*Circling\.state\.pkl.*never loaded") as got:
        result = tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)
    assert [len(str(w.message).splitlines()) for w in got] == [1]  # one line
    assert not marker.exists()
    state = _state(tmp_path, "Circling")
    assert state["format"] == tune_mod.STATE_FORMAT and state["history"] == result["history"]
    assert len(state["generations"]) == 1 and len(state["generations"][0]["asked"]) == 2
    # Resuming (here: all done, every candidate looked up) does not load the pickle either.
    with pytest.warns(UserWarning, match="never loaded"):
        again = tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)
    assert _without_time(again) == _without_time(result) and not marker.exists()
    # A planted state that is not one mozzie-tune writes is refused, naming the file.
    (folder / "Circling.state.json").write_text(json.dumps({"format": 1, "settings": 0}))
    with pytest.warns(UserWarning, match="never loaded"), pytest.raises(
            ValueError, match=r"Circling\.state\.json"):
        tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)
    (folder / "Circling.state.json").write_text(json.dumps({**state, "history": [[1]]}))
    with pytest.warns(UserWarning, match="never loaded"), pytest.raises(
            ValueError, match=r"Circling\.state\.json is damaged"):
        tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)
    assert not marker.exists()


def test_a_replay_that_asks_other_candidates_is_refused(tmp_path):
    kwargs = {"episodes": 2, "generations": 1, "popsize": 2, "initial_samples": 0}
    tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)
    path = tmp_path / "tune" / TASK.id / "Circling.state.json"
    state = json.loads(path.read_text())
    state["generations"][0]["asked"][0][0] += 0.01  # as if another cma had written it
    path.write_text(json.dumps(state))
    with pytest.raises(ValueError, match="replaying CMA-ES generation 0"):
        tune_mod.tune(TASK, "Circling", tmp_path, **kwargs)


def test_resume_with_other_settings_is_refused(tmp_path):
    tune_mod.tune(TASK, "Circling", tmp_path, episodes=2, generations=0, popsize=2)
    with pytest.raises(ValueError, match="other settings"):
        tune_mod.tune(TASK, "Circling", tmp_path, episodes=3, generations=0, popsize=2)


def test_decode_respects_bounds_and_feasibility():
    config = TASK.config
    for strategy in tune_space.GUARDIAN_STRATEGIES:
        space = tune_space.search_space(strategy, config)
        for x in ([-1.0] * len(space), [2.0] * len(space), [0.5] * len(space)):
            params = tune_space.decode(strategy, x, config)
            assert set(params) == set(space)
            for key, value in params.items():
                assert space[key][0] <= value <= space[key][1]
            make_policy(tune_space.spec_string(strategy, params), "guardians",
                        config).bind(config)  # feasible: the strategy accepts it
    assert tune_space.search_space("RandomSwarming", config)["c"][1] == pytest.approx(
        config.accel_limit / config.rho_s)  # (5.3)


def test_write_task_baselines_feeds_the_tasks(tmp_path):
    tune_mod.tune(TASK, "Circling", tmp_path, episodes=2, generations=1, popsize=2)
    path = tune_mod.write_task_baselines(tmp_path, tmp_path / "tuned.json", merge=False)
    data = json.loads(path.read_text())
    spec = data["tasks"][TASK.name]["baselines"][0]["spec"]
    assert tuned_baselines(TASK.id, path) == (spec,)
    # merged (the default), a new file starts from the shipped entries: Circling's replaced
    merged = tune_mod.write_task_baselines(tmp_path, tmp_path / "merged.json")
    shipped = tuned_entries(TASK.id, TUNED_BASELINES_FILE)
    expected = sorted({e["strategy"]: e["spec"] for e in shipped}.items())
    expected = [spec if name == "Circling" else s for name, s in
                sorted(dict(expected, Circling=spec).items())]
    assert list(tuned_baselines(TASK.id, merged)) == expected
    assert tuned_baselines("guardians-gamma0.9-v7", path) == ()  # another version: ignored
    with pytest.raises(ValueError, match="no tuning results"):
        tune_mod.collect_tuned(tmp_path / "empty")


def test_write_task_baselines_writes_under_out_never_the_shipped_file(tmp_path):
    shipped = TUNED_BASELINES_FILE.read_bytes()
    tune_mod.tune(TASK, "Circling", tmp_path, episodes=2, generations=1, popsize=2,
                  initial_samples=0)
    lines = []
    tune_mod.main(["--write-task-baselines", "--out", str(tmp_path)], echo=lines.append)
    assert TUNED_BASELINES_FILE.read_bytes() == shipped  # package data: untouched
    written = tmp_path / "tuned_baselines.json"
    assert written.is_file() and str(written) in lines[0] and TUNED_BASELINES_ENV in lines[0]
    data = json.loads(written.read_text())
    circling = [b for b in data["tasks"][TASK.name]["baselines"] if b["strategy"] == "Circling"]
    assert circling[0]["spec"] == json.loads(
        (tmp_path / "tune" / TASK.id / "Circling.json").read_text())["spec"]
    # merged from the shipped file: the tasks and strategies not tuned here keep their entries
    old = json.loads(shipped)["tasks"]
    assert set(data["tasks"]) == set(old)
    assert data["tasks"]["pursuit-noisy"] == old["pursuit-noisy"]
    for path in (TUNED_BASELINES_FILE, tmp_path / "link.json"):
        if path.name == "link.json":
            path.symlink_to(TUNED_BASELINES_FILE)
        with pytest.raises(ValueError, match="shipped"):
            tune_mod.main(["--write-task-baselines", "--out", str(tmp_path),
                           "--baselines-file", str(path)], echo=lines.append)
    assert TUNED_BASELINES_FILE.read_bytes() == shipped
    # --no-merge: the results under --out alone
    tune_mod.main(["--write-task-baselines", "--out", str(tmp_path), "--no-merge"],
                  echo=lines.append)
    assert list(json.loads(written.read_text())["tasks"]) == [TASK.name]


_PRINT_BASELINES = ("from mozzie_envs.tasks import get_task, tuned_entries; "
                    "t = get_task('guardians-gamma0.9'); print(t.side().baselines[-1]); "
                    "print(len(tuned_entries(t.id)))")


def _with_env(value):
    env = {k: v for k, v in os.environ.items() if k != TUNED_BASELINES_ENV}
    return env if value is None else {**env, TUNED_BASELINES_ENV: str(value)}


def test_the_tasks_read_the_override_file_when_it_is_set(tmp_path):
    override = tmp_path / "tuned_baselines.json"
    override.write_text(json.dumps({"tasks": {TASK.name: {"id": TASK.id, "baselines": [
        {"spec": "Circling:radius=0.4321", "strategy": "Circling", "team": "guardians"}]}}}))
    run = [sys.executable, "-c", _PRINT_BASELINES]
    proc = subprocess.run(run, env=_with_env(override), capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["Circling:radius=0.4321", "1"]
    # unset: the shipped file's entries
    proc = subprocess.run(run, env=_with_env(None), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    shipped = _with_tuned(TASK, TUNED_BASELINES_FILE).side().baselines[-1]
    assert proc.stdout.split() == [shipped, str(len(tuned_entries(TASK.id, TUNED_BASELINES_FILE)))]
    # a mistyped override is an error naming the variable, not silently the shipped file
    proc = subprocess.run(run, env=_with_env(tmp_path / "nope.json"), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode != 0 and f"{TUNED_BASELINES_ENV}=" in proc.stderr
    assert "nope.json: no such file" in proc.stderr


def test_tuned_baselines_file_follows_the_variable(tmp_path, monkeypatch):
    monkeypatch.delenv(TUNED_BASELINES_ENV, raising=False)
    assert tuned_baselines_file() == TUNED_BASELINES_FILE
    override = tmp_path / "mine.json"
    override.write_text("{}")
    monkeypatch.setenv(TUNED_BASELINES_ENV, str(override))
    assert tuned_baselines_file() == override
    monkeypatch.setenv(TUNED_BASELINES_ENV, str(tmp_path / "missing.json"))
    with pytest.raises(FileNotFoundError, match="missing.json"):
        tuned_baselines_file()
    assert "MOZZIE_TUNED_BASELINES" in tune_mod.__doc__  # documented in --help
    assert "MOZZIE_TUNED_BASELINES" in tasks_mod.__doc__


@pytest.mark.parametrize("spec", ["Orbiting", "Circling"])
def test_orbiting_and_circling_are_task_baselines(spec):
    for name in ("guardians-gamma0.9", "guardians-gamma0.5", "guardians-latency"):
        assert spec in get_task(name).side().baselines
    result = evaluate(TASK, spec, episodes=4, seed=TASK.seed + VALIDATION_OFFSET)
    assert result["score"]["n"] == 4  # from the task's own start, through evaluate
    assert 0.0 <= result["score"]["estimate"] <= 1.0


@pytest.mark.parametrize("argv", [
    ["--task", "guardians-gamma0.9", "--strategy", "Nope"],
    ["--task", "no-such-task"],
    ["--task", "guardians-gamma0.9", "--episodes", "0"],
    ["--task", "pursuit-noisy", "--strategy", "Orbiting"],  # a guardian strategy, pursuer side
    ["--task", "guardians-gamma0.9", "--strategy", "BioInspired"],
])
def test_bad_arguments_exit_2_with_one_line(argv, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mozzie_eval.benchmark.tune", *argv, "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0], proc.stderr


# ----------------------------------------------------------------------------- pursuit laws
PURSUIT_TASKS = ("pursuit-intercept", "pursuit-noisy", "pursuit-tracking")


def test_pursuit_laws_are_the_tunable_baselines_of_the_pursuit_tasks():
    names = [parse_spec(spec)[0] for spec in PURSUIT_BASELINES]
    assert list(tune_space.PURSUIT_LAWS) == names
    for name in PURSUIT_TASKS:
        assert tune_mod.task_strategies(get_task(name)) == names
        assert all(tune_space.strategy_team(law) == "pursuer" for law in names)
    assert tune_mod.task_strategies(TASK) == ["Static", "RandomSwarming", "VelocityAlignment",
                                             "Orbiting", "Circling"]


@pytest.mark.parametrize("task_name", PURSUIT_TASKS)
def test_pursuit_spaces_bounds_and_feasibility(task_name):
    config = get_task(task_name).config
    u_t = config.target_accel_limit
    for law in tune_space.PURSUIT_LAWS:
        space = tune_space.search_space(law, config)
        default = tune_space.defaults(law, config)
        assert set(default) == set(space)
        for key, value in default.items():  # the CMA-ES start is the default itself
            assert space[key][0] <= value <= space[key][1], (law, key)
        assert tune_space.decode(law, tune_space.encode(law, default, config), config) == default
        for x in ([-1.0] * len(space), [2.0] * len(space), [0.5] * len(space),
                  [0.0, 1.0] * len(space)):
            params = tune_space.decode(law, x[:len(space)], config)
            for key, value in params.items():
                assert space[key][0] <= value <= space[key][1], (law, key, value)
            # the chapter's conditions: v_cl < 0 (4.3); η1, η2 > ū_T (4.25)–(4.26) and
            # N'_r, N'_θ > ū_T (4.17) at their limiting values; ε ≤ |v_cl| (Remark 4.4)
            assert params.get("v_cl", -1.0) < 0
            for key in ("eta1", "eta2", "n_r_prime", "n_theta_prime"):
                assert params.get(key, u_t) >= u_t
            if law == "SlidingMode":
                assert params["epsilon"] <= abs(params["v_cl"])
            spec = tune_space.spec_string(law, params)
            policy = make_policy(spec, "pursuer", config)  # the law accepts the gains
            for key, value in params.items():
                assert getattr(policy, key) == value
    # κ and N'_θ on a log scale: the box's midpoint is their geometric mean
    mid = tune_space.decode("BioInspired", [0.5] * 4, config)
    assert mid["kappa"] == pytest.approx((1.0 * 1000.0) ** 0.5, rel=1e-3)
    assert mid["v_cl"] == pytest.approx(sum(tune_space.search_space("BioInspired", config)["v_cl"])
                                        / 2)


def test_tiny_pursuit_run_writes_a_spec_usable_as_a_baseline(tmp_path):
    task = get_task("pursuit-intercept")
    result = tune_mod.tune(task, "SlidingMode", tmp_path, episodes=3, generations=1, popsize=3,
                           seed=1, initial_samples=0)
    assert result["team"] == "pursuer" and result["metric"] == "return"
    assert [r["phase"] for r in result["history"]][0] == "default"
    assert result["budget"]["evaluations_planned"] == 1 + 3 and result["budget"]["grid_points"] == 0
    assert result["score"]["estimate"] == max(r["estimate"] for r in result["history"])
    assert result["default"]["spec"] == "SlidingMode"
    scored = evaluate(task, result["spec"], episodes=3, seed=task.seed + VALIDATION_OFFSET)
    assert scored["score"]["estimate"] == result["score"]["estimate"]  # the spec as scored
    path = tune_mod.write_task_baselines(tmp_path, tmp_path / "tuned.json", merge=False)
    entry = json.loads(path.read_text())["tasks"][task.name]["baselines"][0]
    assert entry["spec"] == result["spec"] and entry["team"] == "pursuer"
    tuned = _with_tuned(task, path)
    baselines = tuned.side().baselines
    assert baselines[:len(task.side().baselines)] == task.side().baselines
    if result["spec"] != "SlidingMode":
        assert baselines[-1] == result["spec"]
    for spec in baselines:
        evaluate(tuned, spec, episodes=2)  # every baseline plays


def test_tracking_keeps_the_lower_J(tmp_path, monkeypatch):
    task = get_task("pursuit-tracking")
    assert not task.side().higher_is_better

    def fake(task, spec, team, episodes, workers, executor=None):  # J falls with the gain
        gain = parse_spec(spec)[1].get("gain", 2.0)
        return {"estimate": 10.0 * gain, "ci": [10.0 * gain - 1, 10.0 * gain + 1]}

    monkeypatch.setattr(tune_mod, "score_candidate", fake)
    result = tune_mod.tune(task, "PurePursuit", tmp_path, episodes=2, generations=3, popsize=4)
    estimates = [r["estimate"] for r in result["history"]]
    assert result["score"]["estimate"] == min(estimates) < result["default"]["estimate"]
    assert result["params"]["gain"] == min(r["params"].get("gain", 2.0)
                                           for r in result["history"])



def test_cma_minimises_J_itself(tmp_path, monkeypatch):
    import cma

    told = []
    real_tell = cma.CMAEvolutionStrategy.tell

    def spy(self, solutions, function_values, *args, **kwargs):
        told.append(list(function_values))
        return real_tell(self, solutions, function_values, *args, **kwargs)

    monkeypatch.setattr(cma.CMAEvolutionStrategy, "tell", spy)
    for name, sign in (("pursuit-tracking", 1.0), ("pursuit-intercept", -1.0)):
        told.clear()
        result = tune_mod.tune(name, "PurePursuit", tmp_path / name, episodes=2, generations=1,
                               popsize=3)
        cma0 = [r["estimate"] for r in result["history"] if r["phase"] == "cma0"]
        # the loss is J (lower is better) on tracking, −return on intercept (a repeat of an
        # earlier candidate is looked up, so compare as sets)
        assert set(told[0]) == {sign * e for e in cma0}


def test_same_command_same_search(tmp_path, monkeypatch):
    monkeypatch.setattr(tune_mod, "score_candidate", lambda task, spec, *a: {
        "estimate": float(len(spec)), "ci": [0.0, 1.0]})
    runs = [tune_mod.tune("pursuit-noisy", "Naive", tmp_path / str(i), episodes=2,
                          generations=2, popsize=3, seed=0)["history"] for i in range(2)]
    assert runs[0] == runs[1]  # seed 0 is a seed, not the clock
    assert tune_mod.cma_seed(0) == 1
    with pytest.raises(ValueError, match="seed"):
        tune_mod.tune("pursuit-noisy", "Naive", tmp_path / "bad", seed=-1)


def test_merge_keeps_entries_not_retuned(tmp_path):
    task = get_task("pursuit-noisy")
    tune_mod.tune(task, "Naive", tmp_path, episodes=2, generations=0, popsize=2,
                  initial_samples=0)
    guardian = {"id": TASK.id, "baselines": [{"spec": "Circling:radius=0.2", "strategy":
                                              "Circling", "extra": [1, 2]}]}
    stale_same_task = {"id": task.id, "baselines": [
        {"spec": "Naive:mu_star=9.0", "strategy": "Naive", "team": "pursuer"},
        {"spec": "PurePursuit:gain=1.5", "strategy": "PurePursuit", "team": "pursuer"}]}
    path = tmp_path / "tuned.json"
    path.write_text(json.dumps({"about": "x", "tasks": {TASK.name: guardian,
                                                        task.name: stale_same_task}}))
    tune_mod.write_task_baselines(tmp_path, path)
    data = json.loads(path.read_text())
    assert data["tasks"][TASK.name] == guardian  # untouched
    specs = [b["spec"] for b in data["tasks"][task.name]["baselines"]]
    assert specs == ["Naive", "PurePursuit:gain=1.5"]  # Naive re-tuned, PurePursuit kept
    tune_mod.write_task_baselines(tmp_path, path, merge=False)
    assert list(json.loads(path.read_text())["tasks"]) == [task.name]


def test_tuned_specs_join_their_own_side(tmp_path):
    game = get_task("guardians-vs-intruders")
    path = tmp_path / "tuned.json"
    path.write_text(json.dumps({"tasks": {game.name: {"id": game.id, "baselines": [
        {"spec": "VelocityAlignment:b_a=3.0", "strategy": "VelocityAlignment"},  # no team
        {"spec": "Circling:radius=0.3", "strategy": "Circling", "team": "guardians"}]}}}))
    tuned = _with_tuned(game, path)
    assert tuned.side("guardians").baselines[-2:] == ("VelocityAlignment:b_a=3.0",
                                                       "Circling:radius=0.3")
    assert tuned.side("intruders").baselines == game.side("intruders").baselines
    assert tuned_baselines(game.id, path, side=game.side("intruders")) == ()


@pytest.mark.parametrize("task_name", PURSUIT_TASKS)
def test_committed_file_gives_the_pursuit_tasks_their_tuned_laws(task_name):
    task = get_task(task_name)
    entries = tuned_entries(task.id)
    assert {e["strategy"] for e in entries} == set(tune_space.PURSUIT_LAWS)
    baselines = task.side().baselines
    assert baselines[:len(PURSUIT_BASELINES)] == PURSUIT_BASELINES
    for entry in entries:
        assert entry["team"] == "pursuer" and entry["spec"] in baselines
        better = entry["validation"]["estimate"] - entry["default_validation"]["estimate"]
        assert better * (1 if task.side().higher_is_better else -1) >= 0
    for name in ("guardians-gamma0.9", "guardians-gamma0.5", "guardians-latency"):
        assert len(tuned_entries(get_task(name).id)) == 4  # the guardian entries survive


def test_initial_random_points_are_seeded_in_the_box_and_start_the_search(tmp_path):
    task = get_task("pursuit-intercept")
    kwargs = {"episodes": 2, "generations": 1, "popsize": 2, "initial_samples": 3}
    first = tune_mod.tune(task, "PurePursuit", tmp_path / "a", seed=4, **kwargs)
    again = tune_mod.tune(task, "PurePursuit", tmp_path / "b", seed=4, **kwargs)
    other = tune_mod.tune(task, "PurePursuit", tmp_path / "c", seed=5, **kwargs)
    randoms = [r for r in first["history"] if r["phase"] == "random"]
    assert len(randoms) == 3 and first["budget"]["evaluations_planned"] == 1 + 3 + 2
    assert [r["spec"] for r in randoms] == [r["spec"] for r in again["history"]
                                            if r["phase"] == "random"]
    assert [r["spec"] for r in randoms] != [r["spec"] for r in other["history"]
                                            if r["phase"] == "random"]
    space = tune_space.search_space("PurePursuit", task.config)
    for record in randoms:
        for key, value in record["params"].items():
            assert space[key][0] <= value <= space[key][1]
    with pytest.raises(ValueError, match="initial_samples"):
        tune_mod.tune(task, "PurePursuit", tmp_path / "d", initial_samples=-1, episodes=2)
