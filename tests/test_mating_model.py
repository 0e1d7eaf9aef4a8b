"""The §3.4 swarm with females: state switching, Definition 3.1, Props. 3.1 and 3.2 as oracles."""

import numpy as np
import pytest

from mozzie_envs.mosquito import ALIGNMENT, PURSUIT, SWARMING, MatingModelConfig, MatingSwarm


def encounter(config, relative_speed, trials=200, seed=0, distance=None):
    """One male and one female per swarm, the female ``distance`` (default just inside ρ_p)
    from the male and moving relative to him at ``relative_speed`` in a random direction."""
    model = MatingSwarm(config, trials, seed)
    rng = np.random.default_rng(seed + 1)
    distance = 0.99 * config.rho_p if distance is None else distance
    offset = rng.normal(size=(trials, config.dims))
    offset *= distance / np.linalg.norm(offset, axis=1, keepdims=True)
    heading = rng.normal(size=(trials, config.dims))
    heading *= relative_speed / np.linalg.norm(heading, axis=1, keepdims=True)
    model.male_pos[:, 0] = 0.0
    model.male_vel[:, 0] = 0.0
    model.female_pos[:, 0] = offset
    model.female_vel[:, 0] = heading
    return model


def run_pursuits(model, seconds):
    """Step; per swarm: did the pursuit succeed, and the max distance seen while pursuing."""
    success = np.zeros(model.num_swarms, bool)
    lost = np.zeros(model.num_swarms, bool)
    for _ in range(round(seconds / model.config.dt)):
        events = model.step()
        success |= events["success"][:, 0]
        lost |= events["ended"][:, 0] & ~success
    return success, lost


PROP_3_1 = MatingModelConfig(n_males=1, c_s=0.0, c_p=0.0, b_a=0.0, b_p=8.0, d=0.5, c_f=0.5,
                             rho_f=2.0, noise=0.5, rho_s=1.0, rho_p=0.3, t_dur=2.0)


def test_prop_3_1_conditions_guarantee_a_successful_pursuit():
    cfg = PROP_3_1
    assert cfg.prop_3_1_gain_condition()  # (3.11): (8.5)(0.35) = 2.975 > 0.5·2 + 2·0.5
    success, lost = run_pursuits(encounter(cfg, 0.9 * cfg.v_dur), cfg.t_dur + 0.5)  # (3.12)
    assert success.all() and not lost.any()


def test_prop_3_1_fast_encounters_fail():
    cfg = PROP_3_1
    # At 20 m/s the relative velocity, damped at b_p + d, carries the female 20/8.5 = 2.4 m:
    # out of ρ_s whatever her direction.
    success, lost = run_pursuits(encounter(cfg, 20.0), cfg.t_dur + 0.5)
    assert lost.all() and not success.any()


def test_prop_3_2_initial_condition_keeps_the_female_in_range():
    # c_f = w = 0 (a straight-flying female, no disturbance): (3.14) always holds, and (3.15)
    # ‖v_f/i(t_start)‖ < √(c_p (ρ_s² − ρ_p²)) keeps ‖r_f/i‖ < ρ_s for ever.
    cfg = MatingModelConfig(n_males=1, c_s=0.0, c_p=2.0, b_a=0.0, b_p=1.0, d=0.5, c_f=0.0,
                            noise=0.0, rho_s=1.0, rho_p=0.3, t_dur=100.0)
    bound = np.sqrt(cfg.c_p * (cfg.rho_s**2 - cfg.rho_p**2))
    model = encounter(cfg, 0.95 * bound)
    farthest = np.zeros(model.num_swarms)
    v_p = []
    for _ in range(500):
        model.step()
        rel = model.female_pos[:, 0] - model.male_pos[:, 0]
        rel_v = model.female_vel[:, 0] - model.male_vel[:, 0]
        farthest = np.maximum(farthest, np.linalg.norm(rel, axis=1))
        v_p.append(0.5 * (rel**2).sum(1) + (rel_v**2).sum(1) / (2 * cfg.c_p))  # (3.13)
    assert (farthest < cfg.rho_s).all() and (model.state == PURSUIT).all()
    assert (np.diff(np.array(v_p), axis=0) <= 1e-9).all()  # V_P never grows
    # Above the bound some females escape.
    _, lost = run_pursuits(encounter(cfg, 3.0 * bound), 5.0)
    assert lost.any()


def test_definition_3_1_books_pursuits_and_couples_the_winner():
    cfg = MatingModelConfig(n_males=1, t_dur=0.5, c_f=0.0, noise=0.0, b_p=4.0)
    model = encounter(cfg, 0.1, trials=3)
    events = [model.step() for _ in range(40)]
    assert events[0]["started"].all()
    success_step = next(k for k, e in enumerate(events) if e["success"].any())
    assert success_step + 1 == pytest.approx(cfg.t_dur / cfg.dt, abs=1)
    assert (model.coupled_male[:, 0] == 0).all() and model.male_coupled.all()
    frozen = model.male_pos.copy()
    model.step()
    np.testing.assert_array_equal(model.male_pos, frozen)  # the couple has left the swarm
    # A pursuit that is lost reports its duration.
    model = encounter(PROP_3_1, 20.0, trials=50)
    for _ in range(100):
        events = model.step()
        if events["ended"].any():
            assert (events["ended_duration"][events["ended"]] > 0).all()
            break
    else:
        pytest.fail("no pursuit ended")


def test_states_switch_with_the_neighbourhood():
    cfg = MatingModelConfig(n_males=3, n_females=0, noise=0.0)
    model = MatingSwarm(cfg, 1, seed=0)
    model.male_pos[0] = [[0.0, 0, 0], [0.5, 0, 0], [3.0, 0, 0]]
    model.male_vel[0] = [[0.1, 0, 0], [0.2, 0, 0], [0.0, 0, 0]]
    model.step()
    # 0 and 1: within ρ_s and 0.1 m/s apart (≤ ν_a): alignment; 2 is alone: swarming.
    assert model.state[0].tolist() == [ALIGNMENT, ALIGNMENT, SWARMING]
    assert MatingModelConfig(nu_a=0.0).nu_a == 0.0  # alignment off (Fig. 3.13-a)


def test_swarm_runs_and_repeats_under_a_seed():
    a, b = MatingSwarm(MatingModelConfig(), 4, seed=7), MatingSwarm(MatingModelConfig(), 4,
                                                                     seed=7)
    for _ in range(50):
        a.step()
        b.step()
    np.testing.assert_array_equal(a.male_pos, b.male_pos)
    assert a.male_pos.shape == (4, 10, 3) and np.isfinite(a.male_pos).all()
    two_d = MatingSwarm(MatingModelConfig(dims=2), 2, seed=0)
    two_d.step()
    assert two_d.female_pos.shape == (2, 1, 2)


@pytest.mark.parametrize("field, value, rule", [
    ("rho_p", 2.0, "rho_p"), ("x_a", 1.0, "x_a"), ("c_p", 0.1, "c_p"), ("b_p", 0.5, "b_p"),
    ("dims", 4, "dims"), ("noise", -1.0, "noise"), ("n_males", 0, "n_males")])
def test_bad_configuration_names_the_field(field, value, rule):
    with pytest.raises(ValueError, match=rule):
        MatingModelConfig(**{field: value})


def test_a_batch_equals_single_swarms_seeded_alike_and_resets_one_swarm():
    cfg = MatingModelConfig(n_males=4)
    batch = MatingSwarm(cfg, 3, seed=10)
    singles = [MatingSwarm(cfg, 1, seed=10 + b) for b in range(3)]
    for _ in range(60):
        batch.step()
        for single in singles:
            single.step()
    for b, single in enumerate(singles):
        np.testing.assert_array_equal(batch.male_pos[b], single.male_pos[0])
        np.testing.assert_array_equal(batch.female_vel[b], single.female_vel[0])
    # Resetting swarm 1 alone (seed 11 again) restarts it and leaves the others as they were.
    kept = batch.male_pos[[0, 2]].copy()
    batch.reset([None, 11, None], swarms=[1])
    np.testing.assert_array_equal(batch.male_pos[[0, 2]], kept)
    assert batch.time[1] == 0.0 and batch.time[0] > 0.0
    np.testing.assert_array_equal(batch.male_pos[1], MatingSwarm(cfg, 1, seed=11).male_pos[0])
