"""The Replanner (model-based reference pursuer) and the pursuit ceilings: the closed form
against the normal equations, determinism, batching, saturation, bad parameters, its score
against SlidingMode, and the known-manoeuvre optimum as an upper bound that its replay attains."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mozzie_baselines.pursuit import PURSUIT_LAWS
from mozzie_baselines.pursuit_planner import Replanner, intercept_tables
from mozzie_envs.pursuit.batch import PURSUER, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig
from mozzie_envs.tasks import VALIDATION_OFFSET, get_task
from mozzie_eval.benchmark.policies import make_policy, task_policy
from mozzie_eval.ceiling import pursuit as ceiling

INTERCEPT = get_task("pursuit-intercept")
NOISY = get_task("pursuit-noisy")
TRACKING = get_task("pursuit-tracking")


def validation_seeds(task, n: int) -> list[int]:
    """Validation episodes (never the test ones)."""
    return [task.seed + VALIDATION_OFFSET + t for t in range(n)]


def actions_of(config: PursuitConfig, policy, seeds: list[int], steps: int) -> np.ndarray:
    """The policy's actions (steps, B, 2) on the environments seeded ``seeds``."""
    batch = PursuitBatch(config, len(seeds))
    obs = batch.reset(seed=list(seeds))
    policy.reset()
    out = []
    for _ in range(steps):
        action = policy(obs[:, PURSUER])
        out.append(action)
        obs = batch.step(action).obs
    return np.array(out)


def scores(config: PursuitConfig, policy, seeds: list[int]) -> np.ndarray:
    """The task metric of each episode: the return, or J in tracking mode."""
    if hasattr(policy, "reset"):
        policy.reset()
    played = ceiling.play(config, seeds, lambda batch, obs, k: policy(obs))
    return played["J"] if config.mode == "tracking" else played["return"]


# ------------------------------------------------------------------------------ closed form
@pytest.mark.parametrize("K", [1, 2, 7, 40])
def test_tables_equal_the_normal_equations(K):
    dt, w = 0.01, 0.1
    q = r = w * dt
    t = intercept_tables(dt, w, w, 40)
    Y = ceiling.offset_matrix(K, dt)
    A = r * np.eye(K) + q * Y[:K].T @ Y[:K]
    g = Y[K]
    z = np.array([1.3, -0.4])
    c = z[0] + np.arange(K + 1) * dt * z[1]  # constant relative velocity
    b = q * Y[:K].T @ c[:K]
    U0 = np.linalg.solve(A, b)
    h = np.linalg.solve(A, g)
    np.testing.assert_allclose(z @ t.value[K] @ z, q * c[:K] @ c[:K] - b @ U0, rtol=1e-10)
    np.testing.assert_allclose(t.gain[K] @ z, U0[0], rtol=1e-10)
    np.testing.assert_allclose(t.miss[K] @ z, c[K] - g @ U0, rtol=1e-10)
    np.testing.assert_allclose(t.reach[K], g @ h, rtol=1e-10)
    np.testing.assert_allclose(t.correction[K], h[0], rtol=1e-10)


def test_kalman_costs_equal_the_dense_plan():
    cfg = INTERCEPT.config
    seeds = validation_seeds(INTERCEPT, 2)
    free = ceiling.target_course(cfg, seeds)["free"]
    costs = ceiling.intercept_costs(free, cfg.dt, cfg.energy_weight, cfg.range_weight,
                                    cfg.capture_radius)["cost"]
    for i, K in enumerate((120, 260)):
        U = ceiling.intercept_commands(free[i], K, cfg.dt, cfg.energy_weight, cfg.range_weight,
                                       cfg.capture_radius)
        dense = ceiling.plan_cost(free[i], U, cfg.dt, cfg.energy_weight, cfg.range_weight)
        np.testing.assert_allclose(costs[i, K], dense, rtol=1e-9)


def test_cone_solver_agrees_with_the_closed_form():
    pytest.importorskip("clarabel")
    cfg = INTERCEPT.config
    seeds = validation_seeds(INTERCEPT, 1)
    free = ceiling.target_course(cfg, seeds)["free"][0]
    K = 200
    U = ceiling.intercept_commands(free, K, cfg.dt, cfg.energy_weight, cfg.range_weight,
                                   cfg.capture_radius)
    exact = ceiling.plan_cost(free, U, cfg.dt, cfg.energy_weight, cfg.range_weight)
    plan = ceiling.limited_plan(free, K, cfg.dt, cfg.energy_weight, cfg.range_weight, 1e3,
                                cfg.capture_radius)
    assert plan["solved"]
    assert abs(plan["cost"] - exact) < 1e-7


# ------------------------------------------------------------------------------- the policy
def test_registered_and_bound_to_the_task():
    assert PURSUIT_LAWS["Replanner"] is Replanner
    policy = task_policy("Replanner", "pursuer", NOISY)
    assert policy.accel_limit == 1.0 and policy.filtering
    assert task_policy("Replanner", "pursuer", INTERCEPT).accel_limit is None
    assert not task_policy("Replanner", "pursuer", TRACKING).capture


@pytest.mark.parametrize("task", [INTERCEPT, NOISY, TRACKING], ids=lambda t: t.name)
def test_deterministic_and_batched_like_single_environments(task):
    seeds = validation_seeds(task, 3)
    policy = task_policy("Replanner", "pursuer", task)
    batched = actions_of(task.config, policy, seeds, 60)
    again = actions_of(task.config, policy, seeds, 60)
    np.testing.assert_array_equal(batched, again)
    single = np.concatenate([actions_of(task.config, policy, [s], 60) for s in seeds], axis=1)
    np.testing.assert_allclose(batched, single, rtol=1e-9, atol=1e-12)
    # A single observation row gives a single action.
    policy.reset()
    obs = PursuitBatch(task.config, 1).reset(seed=seeds[0])[0, PURSUER]
    assert policy(obs).shape == (2,)


def test_commands_respect_the_motor_limit():
    policy = task_policy("Replanner", "pursuer", NOISY)
    actions = actions_of(NOISY.config, policy, validation_seeds(NOISY, 4), 150)
    norms = np.linalg.norm(actions * NOISY.config.command_limit, axis=-1)
    assert norms.max() <= NOISY.config.accel_limit * (1 + 1e-12)
    assert norms.max() > 0.99  # the limit binds early in the approach
    played = ceiling.play(NOISY.config, validation_seeds(NOISY, 4),
                          lambda batch, obs, k: policy(obs))
    assert played["U_max"].max() <= 1.0 + 1e-12  # the commanded maximum (Table 4.2's U_max)


@pytest.mark.parametrize("spec, name", [("Replanner:horizon=0", "horizon"),
                                        ("Replanner:aim=-0.1", "aim"),
                                        ("Replanner:energy_weight=0", "energy_weight"),
                                        ("Replanner:target_noise=nan", "target_noise"),
                                        ("Replanner:filter=1", "filter")])
def test_bad_parameters_name_themselves(spec, name):
    with pytest.raises(ValueError, match=name):
        make_policy(spec, "pursuer", INTERCEPT.config)


def test_configurations_it_cannot_plan_for_are_refused():
    with pytest.raises(ValueError, match="latency"):
        Replanner().bind(PursuitConfig(latency=0.05))
    with pytest.raises(ValueError, match="saturation"):
        Replanner().bind(PursuitConfig(accel_limit=1.0, saturation="component"))
    with pytest.raises(ValueError, match="aim"):
        Replanner(aim=0.2).bind(PursuitConfig())


def test_beats_tuned_sliding_mode():
    seeds = validation_seeds(INTERCEPT, 8)
    sliding = next(s for s in INTERCEPT.side().baselines if s.startswith("SlidingMode:"))
    ours = scores(INTERCEPT.config, task_policy("Replanner", "pursuer", INTERCEPT), seeds)
    theirs = scores(INTERCEPT.config, task_policy(sliding, "pursuer", INTERCEPT), seeds)
    assert np.all(ours >= theirs - 1e-3)
    assert ours.mean() > theirs.mean()


# ------------------------------------------------------------------------------- the bounds
def law_specs(task) -> list[str]:
    """Every scripted law of the task's side (the text's, the tuned ones) and the Replanner."""
    return list(task.side().baselines) + ["Replanner"]


def test_known_manoeuvre_optimum_bounds_every_law_and_its_replay_attains_it():
    seeds = validation_seeds(INTERCEPT, 4)
    out = ceiling.pursuit_chunk(INTERCEPT.id, "known-manoeuvre", seeds)
    bound = np.array(out["bound"])
    np.testing.assert_allclose(out["achieved"], bound, atol=1e-7)
    assert not any(out["undecided"]) and all(out["captured"])
    for spec in law_specs(INTERCEPT):
        got = scores(INTERCEPT.config, task_policy(spec, "pursuer", INTERCEPT), seeds)
        assert np.all(got <= bound + 1e-9), spec


@pytest.mark.parametrize("task, sign", [(NOISY, 1.0), (TRACKING, -1.0)],
                         ids=["pursuit-noisy", "pursuit-tracking"])
def test_limited_bounds_hold_and_are_attained(task, sign):
    pytest.importorskip("clarabel")
    # The task over a shorter horizon, so that the cone programmes stay small.
    config = dataclasses.replace(task.config, max_time=3.0)
    seeds = validation_seeds(task, 1)
    free = ceiling.target_course(config, seeds)["free"]
    chunk = (ceiling._tracking_chunk if config.mode == "tracking"
             else ceiling._limited_intercept_chunk)
    out = chunk(config, seeds, free)
    bound = np.array(out["bound"])
    assert not out["undecided"][0]
    np.testing.assert_allclose(out["achieved"], bound, rtol=1e-6)
    for spec in law_specs(task):
        got = scores(config, make_policy(spec, "pursuer", config), seeds)
        # A return is at most the bound; J at least.
        assert np.all(sign * got <= sign * bound + 1e-6), (task.id, spec)


def test_replanner_chunk_reports_its_metric():
    seeds = validation_seeds(INTERCEPT, 3)
    out = ceiling.pursuit_chunk(INTERCEPT.id, "replanner", seeds)
    assert np.all(np.isnan(out["bound"]))
    policy = task_policy("Replanner", "pursuer", INTERCEPT)
    np.testing.assert_allclose(out["achieved"], scores(INTERCEPT.config, policy, seeds))
    assert set(out) == {"bound", "achieved", "undecided", "tolerance", "captured",
                        "capture_time", "energy"}


def test_chunk_arguments_are_checked():
    with pytest.raises(ValueError, match="bound="):
        ceiling.pursuit_chunk(INTERCEPT.id, "oracle", [1])
    with pytest.raises(ValueError, match="seeds="):
        ceiling.pursuit_chunk(INTERCEPT.id, "replanner", [])
    with pytest.raises(ValueError, match="target="):
        ceiling.target_course(dataclasses.replace(INTERCEPT.config, target="evasive"), [1])


@pytest.mark.parametrize("task_name", ["pursuit-intercept", "pursuit-noisy"])
def test_restarted_rows_act_as_a_fresh_replanner_and_the_others_run_on(task_name):
    """reset_rows (a teacher stepped through autoresets): a restarted row's step count and
    filter start afresh, the other rows' carry on, as if each row had its own Replanner."""
    config = get_task(task_name).config
    rng = np.random.default_rng(0)
    obs = np.column_stack([rng.uniform(1.0, 3.0, 12), rng.normal(0, 0.5, (12, 4))])
    obs = obs.reshape(6, 2, 5)  # 6 steps of 2 rows
    both = Replanner().bind(config)
    out = [both(o) for o in obs[:3]]
    both.reset_rows(np.array([True, False]))
    out += [both(o) for o in obs[3:]]
    fresh = Replanner().bind(config)
    alone = [fresh(o[:1]) for o in obs[3:]]
    np.testing.assert_allclose(np.concatenate(out[3:])[0::2], np.concatenate(alone), atol=1e-12)
    longer = Replanner().bind(config)
    kept = [longer(o[1:]) for o in obs]
    np.testing.assert_allclose(np.concatenate(out)[1::2], np.concatenate(kept), atol=1e-12)
    assert both.steps_taken.tolist() == [3, 6]
