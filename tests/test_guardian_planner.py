"""The planned intercept (its solver against SciPy and the exact dynamics), the Planner reference
guardian, the guardian ceilings and ``mozzie-ceiling``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import minimize

from mozzie_baselines.guardians import GUARDIAN_POLICIES, Orbiting, intercept, intercept_kernel
from mozzie_baselines.guardians.planner import Planner, earliest_horizon, leave_time
from mozzie_envs.core.dynamics import integrate_zoh
from mozzie_envs.tasks import get_task
from mozzie_eval.benchmark.policies import parse_spec
from mozzie_eval.ceiling import cli as ceiling_cli
from mozzie_eval.ceiling import guardians as ceiling
from mozzie_eval.common.sweep import capture_probability

DT, C, U = 0.02, 2.7, 2.7


def _problems(n: int, seed: int, max_k: int):
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 2)) * 2, rng.normal(size=(n, 2)) * 2,
            rng.integers(1, max_k, size=n))


def _slsqp_minimum(r, v, k):
    """min f_K by SciPy's SLSQP (two starts), the reference."""
    def f(x):
        rk, vk = intercept.final_state(r[None], v[None], x.reshape(1, k, 2), np.array([k]), DT)
        return float((rk @ rk.T + vk @ vk.T / C)[0, 0])

    cons = [{"type": "ineq", "fun": (lambda x, j=j: U * U - x[2 * j] ** 2 - x[2 * j + 1] ** 2)}
            for j in range(k)]
    starts = [np.zeros(2 * k), np.full(2 * k, 0.5)]
    return min(minimize(f, x0, constraints=cons, method="SLSQP",
                        options={"maxiter": 500, "ftol": 1e-12}).fun for x0 in starts)


def test_the_solver_brackets_scipys_minimum_and_its_commands_respect_the_bound():
    r, v, k = _problems(12, 0, 25)
    sol = intercept.solve(r, v, k, DT, C, U)
    for p in range(len(r)):
        ref = _slsqp_minimum(r[p], v[p], int(k[p]))
        assert sol.lower[p] - 1e-7 <= ref <= sol.upper[p] + 1e-7
        assert sol.upper[p] - sol.lower[p] < 1e-5
    assert np.all(np.linalg.norm(sol.commands, axis=-1) <= U * (1 + 1e-12))


def test_the_compiled_solver_is_the_numpy_one():
    if not intercept_kernel.AVAILABLE:
        pytest.skip("numba is not installed")
    r, v, k = _problems(300, 1, 200)
    schedule = intercept.CONTINUATION + (intercept.REGULARISATION,)
    fast = intercept.solve(r, v, k, DT, C, U)
    ref = intercept._solve_numpy(r, v, k, DT, C, U, None, intercept.TOLERANCE,
                                 intercept.NEWTON_STEPS, int(k.max()), schedule)
    np.testing.assert_allclose(fast.upper, ref.upper, atol=1e-9)
    np.testing.assert_allclose(fast.lower, ref.lower, atol=1e-9)
    # Long horizons reach f = 0 with thrust to spare: still certified to the tolerance.
    assert (fast.upper - fast.lower).max() < 1e-3
    assert (fast.upper < 1e-4).any()


def test_the_model_is_the_environments_exact_integration():
    r, v, k = _problems(5, 2, 40)
    sol = intercept.solve(r, v, k, DT, C, U)
    for p in range(len(r)):
        guardian_p, guardian_v = np.zeros((1, 1, 2)), np.zeros((1, 1, 2))
        target_p, target_v = r[p].reshape(1, 1, 2).copy(), v[p].reshape(1, 1, 2).copy()
        for j in range(k[p]):
            integrate_zoh(guardian_p, guardian_v, sol.commands[p, j].reshape(1, 1, 2), DT)
            integrate_zoh(target_p, target_v, np.zeros((1, 1, 2)), DT)
        rk, vk = intercept.final_state(r[p:p + 1], v[p:p + 1], sol.commands[p:p + 1],
                                       k[p:p + 1], DT)
        np.testing.assert_allclose((target_p - guardian_p)[0, 0], rk[0], atol=1e-12)
        np.testing.assert_allclose((target_v - guardian_v)[0, 0], vk[0], atol=1e-12)
    d_commands = sol.commands[:, :3]
    np.testing.assert_allclose(
        np.concatenate(intercept.predict(r, v, d_commands, DT), -1),
        np.concatenate(intercept.final_state(r, v, d_commands, np.full(len(r), 3), DT), -1))


def test_the_earliest_horizon_reaches_the_level_and_one_step_less_does_not():
    r, v, _ = _problems(40, 3, 2)
    window = np.full(len(r), 150)
    k, plan = earliest_horizon(r, v, window, 0.5, DT, C, U)
    found = k > 0
    assert found.any() and (~found).any()
    reach = intercept.solve(r[found], v[found], k[found], DT, C, U)
    assert np.all(reach.upper < 0.5)
    before = intercept.solve(r[found], v[found], k[found] - 1, DT, C, U, level=0.5)
    assert np.all(before.upper >= 0.5)
    hopeless = intercept.solve(r[~found], v[~found], window[~found], DT, C, U, level=0.5)
    assert np.all(hopeless.upper >= 0.5)


def test_leave_time_is_when_a_straight_intruder_passes_the_area():
    t = leave_time(np.array([[8.0, 0.0]]), np.array([[-4.0, 0.0]]), 8.0)
    assert t[0] == pytest.approx(4.0)


def test_the_planner_is_registered_and_refuses_bad_parameters():
    assert GUARDIAN_POLICIES["Planner"] is Planner
    for kwargs in ({"margin": 0.0}, {"margin": 1.5}, {"max_horizon": -1.0},
                   {"retry_interval": 0.0}, {"replan_interval": -0.1},
                   {"abandon_after": -0.1}, {"chasers": -1}):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            Planner(**kwargs)


def test_the_planner_captures_where_orbiting_does_not_and_is_deterministic():
    task = get_task("guardians-gamma0.5")
    spec = ceiling.planner_spec(task)
    planner = ceiling.make_planner(spec)
    orbit = Orbiting(**parse_spec(spec.replace("Planner", "Orbiting", 1))[1])  # its formation
    plan = capture_probability(task.config, planner, trials=40, seed=task.seed, workers=1)
    again = capture_probability(task.config, planner, trials=40, seed=task.seed, workers=1)
    base = capture_probability(task.config, orbit, trials=40, seed=task.seed, workers=1)
    assert plan.p_cap.successes == again.p_cap.successes
    assert plan.p_cap.successes > base.p_cap.successes + 5


#: The Planner for a game of several intruders (the options its docstring explains).
GAME_OPTIONS = ",abandon_after=0.1,chasers=1,outgoing=0"


def _captured_before_by_arrival(task, spec: str, envs: int = 16) -> np.ndarray:
    """P(capture before intrusion) of the intruders by order of arrival, straight intruders."""
    from mozzie_envs.guardians import GuardiansBatch
    from mozzie_eval.benchmark.policies import make_policy
    from mozzie_eval.common.sweep import prepare_policy

    cfg = task.config
    policy = prepare_policy(make_policy(spec, "guardians", cfg), cfg, 0)
    batch = GuardiansBatch(cfg, envs)
    obs = batch.reset(seed=list(range(envs)))
    straight = np.zeros((envs, cfg.n_intruders, 2))
    for _ in range(cfg.max_steps):
        res = batch.step(policy(obs), straight)
        obs = res.obs
        if (res.terminated | res.truncated).all():
            break
    order = np.argsort(batch.appear_time, axis=1)
    return np.take_along_axis(batch.metrics()["captured_before"], order, axis=1).mean(axis=0)


def test_in_a_game_the_planner_keeps_the_formation_for_the_intruders_to_come():
    """Against three intruders the single-intruder Planner sends every guardian that sees the
    first one after it and catches few of the next; with one chaser per intruder, plans
    dropped once their intruder is gone and outgoing intruders left alone, it catches them."""
    task = get_task("guardians-vs-intruders")
    spec = "Planner:r_min=0.1606,v_max=1.022,c=1.0,b=13.14"
    alone = _captured_before_by_arrival(task, spec)
    game = _captured_before_by_arrival(task, spec + GAME_OPTIONS)
    assert alone[0] > 0.8 and game[0] > 0.8
    assert game[1:].mean() > alone[1:].mean() + 0.2


def test_replanning_every_step_keeps_the_plan_it_follows():
    """The plan is exact and the intruder flies straight, so a plan made again from the state
    the plan led to captures the same intruders (a feedback law, as a DAgger teacher needs)."""
    task = get_task("guardians-gamma0.5")
    spec = ceiling.planner_spec(task)
    once = capture_probability(task.config, ceiling.make_planner(spec), trials=20,
                               seed=task.seed, workers=1)
    every = capture_probability(task.config,
                                ceiling.make_planner(spec + ",replan_interval=0.02"),
                                trials=20, seed=task.seed, workers=1)
    assert every.p_cap.successes == once.p_cap.successes > 0


def test_restarting_some_rows_in_the_middle_of_their_plans():
    """reset_rows during plans (DAgger's autoresets): the restarted rows start afresh, the
    others keep following theirs."""
    from mozzie_envs.guardians.batch import GuardiansBatch

    task = get_task("guardians-gamma0.5")
    planner = ceiling.make_planner(ceiling.planner_spec(task)).bind(task.config)
    env = GuardiansBatch(task.config, 4)
    obs = env.reset(seed=0)
    for _ in range(1000):
        obs = env.step(planner(obs)).obs
        if (planner._memory["step"] < planner._memory["length"]).any():
            break
    following = planner._memory["step"] < planner._memory["length"]
    assert following.any(), "no guardian planned in 20 s"
    mask = np.zeros(following.shape, bool)
    mask[np.unravel_index(np.flatnonzero(following)[0], mask.shape)] = True
    others = ~mask & following
    kept = planner._memory["plan"][others].copy()
    steps = planner._memory["step"][others]
    planner.reset_rows(mask)
    planner(obs)
    assert planner._memory["length"][mask][0] == 0 or planner._memory["step"][mask][0] <= 1
    assert np.array_equal(planner._memory["plan"][others], kept)
    assert np.array_equal(planner._memory["step"][others], steps + 1)


def test_the_bounds_order_by_knowledge_and_bound_what_the_planner_achieves():
    task = get_task("guardians-gamma0.5")
    seeds = list(range(task.seed, task.seed + 30))
    out = {b: ceiling.guardian_chunk(task.id, b, seeds) for b in ceiling.GUARDIAN_BOUNDS}
    own, shared, omni = (np.array(out[b]["bound"]) for b in ceiling.GUARDIAN_BOUNDS)
    assert np.all(own <= shared) and np.all(shared <= omni)
    for b in ceiling.GUARDIAN_BOUNDS:
        assert not any(out[b]["undecided"])
        # The planner given that knowledge never captures where the bound says no one can.
        assert np.all(np.array(out[b]["achieved"]) <= np.array(out[b]["bound"]))
    assert own.mean() < shared.mean()


def test_mozzie_ceiling_writes_its_tables_and_reuses_its_cache(tmp_path, capsys):
    argv = ["--task", "guardians-gamma0.9", "--episodes", "4", "--chunk", "2",
            "--workers", "1", "--out", str(tmp_path)]
    first = ceiling_cli.main(argv)
    assert "2 chunks" not in capsys.readouterr().out  # 3 bounds × 2 chunks
    row = first["tasks"]["guardians-gamma0.9-v2"]["bounds"]["own-sight"]
    assert row["episodes"] == 4 and 0.0 <= row["bound"]["estimate"] <= 1.0
    ceiling_cli.main(argv)
    assert "6 chunks, 6 cached" in capsys.readouterr().out
    written = json.loads((tmp_path / "ceiling" / "ceilings.json").read_text())
    assert written["tasks"]["guardians-gamma0.9-v2"]["bounds"].keys() == set(
        ceiling.GUARDIAN_BOUNDS)
    assert "own-sight" in (tmp_path / "ceiling" / "ceilings.md").read_text()


@pytest.mark.parametrize("argv, match", [
    (["--task", "guardians-gamma0.9", "--bounds", "psychic"], "--bounds"),
    (["--task", "guardians-gamma0.9", "--episodes", "0"], None),
    (["--task", "no-such-task"], "task"),
])
def test_mozzie_ceiling_refuses_bad_input(tmp_path, argv, match):
    argv = argv + ["--out", str(tmp_path / "out")]
    if match is None:
        with pytest.raises(SystemExit):
            ceiling_cli.main(argv)
    else:
        with pytest.raises(ValueError, match=match):
            ceiling_cli.main(argv)
    assert not (tmp_path / "out" / "ceiling").exists()


def test_the_game_and_the_mating_swarm_say_why_they_have_no_ceiling(tmp_path):
    summary = ceiling_cli.main(["--task", "guardians-vs-intruders", "--task", "mating-swarm",
                                "--out", str(tmp_path)])
    for entry in summary["tasks"].values():
        assert entry["none"] and not entry["bounds"]
