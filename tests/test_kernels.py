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
    rel = rng.normal(size=(B, M, N, 4))
    first, second = rng.uniform(size=(2, B, M, N)) < 0.5
    return visible, dist, rel, first, second, k


@needs_numba
@pytest.mark.parametrize("k", [0, 3, 9, 12])
@pytest.mark.parametrize("graded", [False, True])
def test_nearest_slots_kernel_equals_numpy(k, graded):
    rng = np.random.default_rng(k)
    visible, dist, rel, first, second, _ = _random_case(rng)
    if graded:  # the guardians' intruder flag takes 0, ½ or 1
        second = second * 0.5 + (rng.uniform(size=second.shape) < 0.3) * 0.5
    expected = np.full(visible.shape[:2] + (7 * k,), np.nan)
    got = expected.copy()
    kernels.nearest_slots_numpy(expected, visible, dist, rel, first, second)
    kernels._nearest_slots_kernel(got, visible, dist, rel, first, second)
    np.testing.assert_array_equal(got, expected)


@needs_numba
def test_guardians_episodes_are_identical_on_both_backends(monkeypatch):
    cfg = GuardiansConfig(alert=True, alert_drop=0.1, n_intruders=2, intruders="adaptive",
                          warmup=3.0, intruder_distance=3.0, arrival_spread=1.0)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(200, 4, 10, 3))
    runs = []
    for backend in ("numba", "numpy"):
        monkeypatch.setattr(kernels, "BACKEND", backend)
        batch = GuardiansBatch(cfg, 4)
        trace = [batch.reset(seed=1), batch.intruder_observations()]
        for a in actions:
            trace += [batch.step(a).obs, batch.intruder_observations()]
        runs.append(trace)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


@needs_numba
def test_relative_states_kernel_equals_numpy():
    rng = np.random.default_rng(0)
    pos, vel = rng.normal(size=(2, 6, 11, 2)) * 3
    rel, dist = kernels._relative_states_kernel(pos, vel, 4)
    ref_rel, ref_dist = kernels.relative_states_numpy(pos, vel, 4)
    np.testing.assert_array_equal(rel, ref_rel)
    np.testing.assert_allclose(dist, ref_dist, rtol=1e-15, atol=0)
