"""The compiled kernels equal the plain NumPy reference."""

import numpy as np
import pytest

from mozzie_envs.core import kernels
from mozzie_envs.guardians import GuardiansBatch, GuardiansConfig

needs_numba = pytest.mark.skipif(kernels.numba is None, reason="numba not installed")


def _random_case(rng, B=7, M=5, N=9, k=6):
    dist = rng.uniform(0, 2, size=(B, M, N))
    dist[:, :, 3] = dist[:, :, 5]  # exact ties must keep agent order in both
    visible = rng.uniform(size=(B, M, N)) < 0.6
    pos, vel = rng.normal(size=(2, B, N, 2))
    first, second = rng.uniform(size=(2, B, M, N)) < 0.5
    return visible, dist, pos, vel, first, second, k


@needs_numba
@pytest.mark.parametrize("k", [0, 3, 9, 12])
@pytest.mark.parametrize("graded", [False, True])
@pytest.mark.parametrize("start", [0, 4])
def test_nearest_slots_kernel_equals_numpy(k, graded, start):
    rng = np.random.default_rng(k)
    visible, dist, pos, vel, first, second, _ = _random_case(rng)
    if graded:  # the guardians' intruder flag takes 0, ½ or 1
        second = second * 0.5 + (rng.uniform(size=second.shape) < 0.3) * 0.5
    own = rng.normal(size=visible.shape[:2] + (3,))
    expected = np.full(visible.shape[:2] + (3 + 7 * k,), np.nan)
    got = expected.copy()
    kernels.nearest_slots_numpy(expected, own, visible, dist, pos, vel, first, second, start)
    kernels._nearest_slots_kernel(got, own, visible, dist, pos, vel, first, second, start)
    np.testing.assert_array_equal(got, expected)


@needs_numba
@pytest.mark.parametrize(("start", "count"), [(0, 4), (4, 2), (0, 6)])
def test_pair_distances_kernel_equals_numpy(start, count):
    pos = np.random.default_rng(0).normal(size=(6, 6, 2)) * 3
    pos[:, 1] = pos[:, 0]  # a zero distance
    np.testing.assert_array_equal(kernels._pair_distances_kernel(pos, start, count),
                                  kernels.pair_distances_numpy(pos, start, count))


def _guardian_case(rng, B=7, M=5, T=2):
    """Guardians and intruders with the edge cases: agents on the boundaries of ρ_s = 1 and
    ρ_p = 0.5, on top of each other, at equal distances; retired guardians, absent intruders."""
    N = M + T
    pos = rng.uniform(-1.2, 1.2, size=(B, N, 2))
    pos[:, 1] = pos[:, 0] + [1.0, 0.0]  # exactly ρ_s apart
    pos[:, M] = pos[:, 0] + [0.0, 0.5]  # an intruder exactly ρ_p from guardian 0
    pos[:, 2] = pos[:, 3]  # two guardians on top of each other
    pos[:, 4] = 2 * pos[:, 0] - pos[:, 1]  # as far from guardian 0 as guardian 1 (a tie)
    vel = rng.normal(size=(B, N, 2))
    retired = rng.uniform(size=(B, M)) < 0.2
    present = rng.uniform(size=(B, T)) < 0.7
    received = rng.uniform(size=(B, M, M)) < 0.4
    lock = rng.uniform(size=(B, M, T)) < 0.5
    return pos, vel, retired, present, received, lock


@needs_numba
@pytest.mark.parametrize("full", [False, True])
def test_perceive_kernel_equals_numpy(full):
    rng = np.random.default_rng(1)
    pos, _, retired, present, _, lock = _guardian_case(rng)
    results = []
    for fn in (kernels.perceive_numpy, kernels._perceive_kernel):
        locks, dist = lock.copy(), np.full(lock.shape, np.nan)
        fn(locks, dist, pos, retired, present, 1.0, 0.5, full)
        results.append((locks, dist))
    for a, b in zip(*results, strict=True):
        np.testing.assert_array_equal(a, b)
    assert results[0][0].any() and not results[0][0].all()


@needs_numba
def test_alert_links_kernel_equals_numpy():
    rng = np.random.default_rng(2)
    pos, _, retired, _, _, _ = _guardian_case(rng)
    bits = rng.uniform(size=retired.shape) < 0.6
    expected = kernels.alert_links_numpy(bits, retired, pos, 1.0)
    np.testing.assert_array_equal(kernels._alert_links_kernel(bits, retired, pos, 1.0), expected)
    assert expected.any() and not expected.all()


@needs_numba
@pytest.mark.parametrize("k", [0, 2, 6, 9])
@pytest.mark.parametrize("full", [False, True])
@pytest.mark.parametrize("neighbours", ["all_pairs", "cells"])
def test_guardian_slots_kernel_equals_numpy_over_a_reused_buffer(k, full, neighbours):
    """Step after step into one buffer, leaving the slots that stay empty untouched, the kernel
    writes what the reference writes into a fresh one, scanning all pairs or a cell list."""
    rng = np.random.default_rng(k)
    B, M = 7, 5
    out = np.zeros((B, M, 4 + 7 * k))
    filled = np.zeros((B, M), np.int64)
    for _ in range(4):
        case = _guardian_case(rng, B, M)
        expected = np.full(out.shape, np.nan)
        kernels.guardian_slots_numpy(expected, *case, 1.0, full, 1.0, 0.5)
        kernels.guardian_slots(out, *case, 1.0, full, 1.0, 0.5, filled, neighbours=neighbours)
        np.testing.assert_array_equal(out, expected)
        np.testing.assert_array_equal(filled, (expected[..., 4 + 6::7] > 0).sum(axis=-1))
    if k:
        assert 0 < filled.sum() < filled.size * k  # some slots filled, some empty


def _swarm_case(rng, B, M, T, spacing=0.25):
    """A swarm of M guardians, denser than the environment starts them (radius 0.25√M), T intruders
    (one far out, so that the cell grid must grow its cells), agents exactly ρ_s = 1 apart
    across cell boundaries and at equal distances, some retired, some intruders absent."""
    pos, vel, retired, present, received, lock = _guardian_case(rng, B, M, T)
    radius = spacing * np.sqrt(M) * np.sqrt(rng.uniform(size=(B, M)))
    angle = rng.uniform(0, 2 * np.pi, size=(B, M))
    pos[:, :M] = np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1)
    pos[:, 1] = pos[:, 0] + [1.0, 0.0]  # exactly ρ_s apart
    pos[:, 2] = np.round(pos[:, 2])  # on a cell corner of side 1 from the origin
    pos[:, 3] = pos[:, 2] + [0.0, 1.0]
    pos[:, 4] = 2 * pos[:, 0] - pos[:, 1]  # a tie with guardian 1
    pos[:, M] = pos[:, 0] + [0.0, 0.5]
    pos[:, M + 1] = [500.0, -300.0]
    return pos, vel, retired, present, received, lock


@needs_numba
@pytest.mark.parametrize("M", [30, 300])
def test_cell_list_finds_the_neighbours_all_pairs_find(M):
    """Swarms of hundreds: the cell list's observations are those of all pairs and the
    reference, bit for bit (every retired, nobody present, far-out intruders included)."""
    rng = np.random.default_rng(M)
    B, T, k = 3, 3, 10
    pos, vel, retired, present, received, lock = _swarm_case(rng, B, M, T)
    retired[2] = True
    present[2] = False
    outs = {}
    for name in ("numpy", "all_pairs", "cells"):
        out = np.full((B, M, 4 + 7 * k), np.nan)
        args = (out, pos, vel, retired, present, received, lock, 1.0, False, 1.0, 0.5)
        if name == "numpy":
            kernels.guardian_slots_numpy(*args)
        else:
            kernels.guardian_slots(*args, neighbours=name)
        outs[name] = out
    np.testing.assert_array_equal(outs["cells"], outs["numpy"])
    np.testing.assert_array_equal(outs["all_pairs"], outs["numpy"])
    filled = outs["numpy"][..., 4 + 6::7].sum(axis=-1)
    assert filled[:2].min() < k and filled[:2].max() == k and not filled[2].any()


@needs_numba
@pytest.mark.parametrize("neighbours", ["all_pairs", "cells"])
def test_implicit_alert_link_equals_the_dense_one(neighbours):
    """The plain channel worked out per slot (AlertLink) gives the bits of the dense links."""
    rng = np.random.default_rng(5)
    B, M, T, k = 4, 40, 2, 8
    pos, vel, retired, present, _, lock = _swarm_case(rng, B, M, T)
    bits = (rng.uniform(size=(B, M)) < 0.5) & ~retired
    sent_from = pos[:, :M] + rng.normal(scale=0.2, size=(B, M, 2))  # the geometry last step
    link = kernels.AlertLink(bits, retired, sent_from, 0.8)
    dense = kernels.alert_links_numpy(bits, retired, sent_from, 0.8)
    got, expected = (np.full((B, M, 4 + 7 * k), np.nan) for _ in range(2))
    kernels.guardian_slots(got, pos, vel, retired, present, link, lock, 1.0, False, 1.0, 0.5,
                           neighbours=neighbours)
    kernels.guardian_slots_numpy(expected, pos, vel, retired, present, dense, lock, 1.0, False,
                                 1.0, 0.5)
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(link.dense(), dense)
    assert expected[..., 4 + 4::7].any()  # some bits arrive


def test_guardian_slots_rejects_an_unknown_neighbour_search():
    case = _guardian_case(np.random.default_rng(0))
    with pytest.raises(ValueError, match="neighbours='kd'"):
        kernels.guardian_slots(np.zeros((7, 5, 11)), *case, 1.0, False, 1.0, 0.5,
                               neighbours="kd")


@needs_numba
def test_guardian_slots_reference_equals_the_generic_nearest_slots():
    """The guardians' kernel is nearest_slots with their own entries, alert bits and flags."""
    rng = np.random.default_rng(3)
    pos, vel, retired, present, received, lock = _guardian_case(rng)
    B, M = retired.shape
    N = pos.shape[1]
    got = np.full((B, M, 4 + 7 * 4), np.nan)
    kernels.guardian_slots(got, pos, vel, retired, present, received, lock, 1.0, False, 1.0, 0.5)
    dist = kernels.pair_distances_numpy(pos, 0, M)
    visible = kernels.guardian_visibility_numpy(dist, retired, present, 1.0, False)
    alert = np.zeros((B, M, N), bool)
    alert[:, :, :M] = received.transpose(0, 2, 1)
    flag = np.zeros((B, M, N))
    flag[:, :, M:] = np.where(lock, 1.0, 0.5)
    own = np.concatenate([pos[:, :M], vel[:, :M]], axis=-1)
    expected = np.full_like(got, np.nan)
    kernels._nearest_slots_kernel(expected, own, visible, dist, pos, vel, alert, flag, 0)
    np.testing.assert_array_equal(got, expected)


@needs_numba
@pytest.mark.parametrize("width", [2, 3])
def test_commanded_accelerations_kernel_equals_numpy(width):
    """Clip, scale and saturate (5.19) in one pass: the values of the NumPy operations, bit for
    bit, in range and out of it; None where the kernel does not apply."""
    from mozzie_envs.core.dynamics import saturate_norm

    actions = np.random.default_rng(4).uniform(-3, 3, (40, 7, width))
    actions[0, :3, :2] = [[0.0, 0.0], [1.0, -1.0], [np.inf, 0.5]]
    got = kernels.commanded_accelerations(actions, 2.7)
    want = saturate_norm(np.clip(actions[..., :2], -1.0, 1.0) * 2.7, 2.7)
    np.testing.assert_array_equal(got, want)
    assert np.all(np.linalg.norm(got, axis=-1) <= 2.7 * (1 + 1e-15))
    assert kernels.commanded_accelerations(actions.astype(np.float32), 2.7) is None
    assert kernels.commanded_accelerations(actions[:, ::2], 2.7) is None  # not contiguous


@needs_numba
def test_integrate_zoh_kernel_equals_numpy(monkeypatch):
    from mozzie_envs.core.dynamics import integrate_zoh

    rng = np.random.default_rng(4)
    pos, vel = rng.normal(size=(2, 6, 4, 2))
    acc = rng.normal(size=(6, 3, 2))
    results = []
    for backend in ("numba", "numpy"):
        monkeypatch.setattr(kernels, "BACKEND", backend)
        p, v = pos.copy(), vel.copy()
        integrate_zoh(p[:, :3], v[:, :3], acc, 0.02)  # strided views, as the guardians' step
        results.append((p, v))
    for a, b in zip(*results, strict=True):
        np.testing.assert_array_equal(a, b)
    monkeypatch.setattr(kernels, "BACKEND", "numba")
    assert kernels.integrate_zoh_3d(pos[:, :3], vel[:, :3], acc, 0.1) is True
    assert kernels.integrate_zoh_3d(pos, vel, acc[:, :1], 0.1) is False  # broadcast: NumPy's


def _slots(rng, lead=(6, 10), k=10):
    """Random slot fields with the edge cases: empty slots, zero offsets, ties, boundaries."""
    rel_pos = rng.normal(size=lead + (k, 2))
    rel_pos[..., 0, :] = 0.0  # a neighbour on top of the observer
    rel_pos[..., 1, :] = rel_pos[..., 2, :]  # a tie
    rel_pos[..., 3, :] = [1.0, 0.0]  # exactly at ρ_0 = 1
    rel_vel = rng.normal(size=lead + (k, 2))
    flags = rng.uniform(size=lead + (k,)) < 0.6
    flags[0] = False  # an observer that sees nothing
    return rel_pos, rel_vel, flags


@needs_numba
@pytest.mark.parametrize("seed", [0, 1])
def test_swarming_kernels_equal_numpy(seed):
    rng = np.random.default_rng(seed)
    rel_pos, rel_vel, mates = _slots(rng)
    args = (1.0, 0.8, 4.0, 0.3)
    expected = kernels.spacing_force_numpy(rel_pos, rel_vel, mates, *args)
    got = kernels._spacing_force_kernel(rel_pos.reshape(-1, 10, 2), rel_vel.reshape(-1, 10, 2),
                                        mates.reshape(-1, 10), *args).reshape(expected.shape)
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(kernels._masked_sum_kernel(rel_vel.reshape(-1, 10, 2),
                                                             mates.reshape(-1, 10)),
                                  kernels.masked_sum_numpy(rel_vel, mates).reshape(-1, 2))
    found, r, v = kernels._nearest_flagged_kernel(rel_pos.reshape(-1, 10, 2),
                                                  rel_vel.reshape(-1, 10, 2), mates.reshape(-1, 10))
    for a, b in zip((found, r, v), kernels.nearest_flagged_numpy(rel_pos, rel_vel, mates),
                    strict=True):
        np.testing.assert_array_equal(a, b.reshape(a.shape))


@needs_numba
def test_swarming_dispatch_takes_strided_observation_views(monkeypatch):
    """The policies pass views into the observations (strided); both backends agree on them."""
    from mozzie_envs.guardians.layout import unpack

    obs = np.random.default_rng(3).normal(size=(4, 10, 4 + 7 * 10))
    obs[..., 4 + 6::7] = obs[..., 4 + 6::7] > 0  # masks
    view = unpack(obs)
    results = []
    for backend in ("numba", "numpy"):
        monkeypatch.setattr(kernels, "BACKEND", backend)
        results.append([kernels.spacing_force(view.rel_pos, view.rel_vel, view.swarm_mates,
                                              1.0, 1.0, 4.0, 0.2),
                        kernels.masked_sum(view.rel_vel, view.mask > 0.5),
                        *kernels.nearest_flagged(view.rel_pos, view.rel_vel, view.mask > 0.5)])
    for a, b in zip(*results, strict=True):
        np.testing.assert_array_equal(a, b)


EPISODE_CONFIGS = {
    "adaptive": dict(alert=True, alert_drop=0.1, n_intruders=2, intruders="adaptive"),
    "full_observation": dict(full_observation=True, n_intruders=2, alert=True, phi1=60.0),
    "cones": dict(alert=True, phi1=60.0, phi2=90.0, k_neighbors=4),
}


@needs_numba
@pytest.mark.parametrize("name", sorted(EPISODE_CONFIGS))
def test_guardians_episodes_are_identical_on_both_backends(monkeypatch, name):
    """Random actions, then a scripted swarm that captures (retired guardians, intruders that
    leave): every observation is the same on both backends, intruders absent or present."""
    from mozzie_baselines.guardians import VelocityAlignment

    cfg = GuardiansConfig(warmup=3.0, intruder_distance=3.0, arrival_spread=1.0,
                          **EPISODE_CONFIGS[name])
    actions = np.random.default_rng(0).uniform(-1, 1, size=(60, 4, 10, 3))
    runs, retired = [], []
    for backend in ("numba", "numpy"):
        monkeypatch.setattr(kernels, "BACKEND", backend)
        batch = GuardiansBatch(cfg, 4)
        policy = VelocityAlignment().bind(cfg).reset(seed=0)
        obs = batch.reset(seed=1)
        trace = [obs, batch.intruder_observations()]
        for k in range(400):
            step = batch.step(actions[k] if k < len(actions) else policy(obs))
            obs = step.obs
            trace += [obs, step.reward, batch.intruder_observations()]
        runs.append(trace)
        retired.append(batch.retired.any())
    assert retired == [True, True]  # the scripted swarm captured: a guardian left
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


@needs_numba
@pytest.mark.parametrize("seed", [0, 7])
def test_sweeps_give_the_same_outcomes_on_both_backends(monkeypatch, seed):
    """P_cap (and every per-trial outcome) of a scripted strategy's sweep cell does not depend
    on the backend."""
    from mozzie_baselines.guardians import RandomSwarming, VelocityAlignment
    from mozzie_eval.common.sweep import capture_probability

    short = dict(warmup=4.0, intruder_distance=3.0, arrival_spread=1.0)
    cases = [(GuardiansConfig.from_nondimensional(0.9, 0.5, **short), RandomSwarming(k_r=0.3)),
             (GuardiansConfig.from_nondimensional(0.9, 0.5, alert=True, **short),
              VelocityAlignment())]
    for config, policy in cases:
        results = []
        for backend in ("numba", "numpy"):
            monkeypatch.setattr(kernels, "BACKEND", backend)
            results.append(capture_probability(config, policy, 24, seed=seed, chunk=12))
        fast, reference = results
        assert fast.p_cap == reference.p_cap
        for name, values in fast.outcomes.items():
            np.testing.assert_array_equal(values, reference.outcomes[name])


@needs_numba
@pytest.mark.parametrize("channel", [{}, {"phi2": 60.0}, {"alert_delay": 2}])
def test_a_large_swarm_steps_the_same_with_either_neighbour_search(channel, monkeypatch):
    """N_P = 60 guardians with the alert channel, plain (worked out per slot) or not: the cell
    list and all pairs give the same observations, rewards and alert bits step after step."""
    cfg = GuardiansConfig(n_guardians=60, k_neighbors=6, n_intruders=2, alert=True, **channel)
    runs = {}
    for search in ("cells", "all_pairs"):
        monkeypatch.setattr(kernels, "NEIGHBOURS", search)
        batch = GuardiansBatch(cfg, num_envs=3)
        rng = np.random.default_rng(0)
        trace = [batch.reset(seed=4)]
        for _ in range(25):
            result = batch.step(rng.uniform(-1, 1, (3, 60, batch.act_size)))
            trace += [result.obs, result.reward, batch.received]
        runs[search] = trace
    for a, b in zip(runs["cells"], runs["all_pairs"], strict=True):
        np.testing.assert_array_equal(a, b)
    assert any(r.any() for r in runs["cells"][3::3])  # some alert bits arrive
