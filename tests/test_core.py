"""The batched core against closed forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mozzie_envs.core import (
    ChunkedStream,
    LatencyBuffer,
    delay_steps,
    inertial_to_los,
    integrate_zoh,
    los_basis,
    los_rates,
    los_state,
    los_to_inertial,
    los_to_relative,
    saturate,
    saturate_components,
    saturate_norm,
)

finite = st.floats(-50, 50, allow_nan=False)


def test_free_flight_is_uniform_motion():
    pos = np.array([[[1.0, -2.0]]])
    vel = np.array([[[0.3, 0.4]]])
    for _ in range(100):
        integrate_zoh(pos, vel, np.zeros_like(pos), 0.01)
    np.testing.assert_allclose(pos, [[[1.3, -1.6]]], atol=1e-12)
    np.testing.assert_allclose(vel, [[[0.3, 0.4]]])


def test_constant_acceleration_matches_closed_form_for_any_step():
    a = np.array([[[0.7, -1.1]], [[2.0, 0.5]]])
    p0, v0 = np.array([[[0.0, 1.0]], [[3.0, -1.0]]]), np.array([[[1.0, 0.0]], [[0.0, 2.0]]])
    for dt, n in ((0.5, 4), (0.01, 200)):
        pos, vel = p0.copy(), v0.copy()
        for _ in range(n):
            integrate_zoh(pos, vel, a, dt)
        t = dt * n
        np.testing.assert_allclose(pos, p0 + v0 * t + 0.5 * a * t**2, atol=1e-10)
        np.testing.assert_allclose(vel, v0 + a * t, atol=1e-12)


@given(st.lists(st.tuples(finite, finite), min_size=1, max_size=8), st.floats(0.1, 10))
@settings(max_examples=50, deadline=None)
def test_norm_saturation_keeps_direction_and_bounds_norm(vectors, limit):
    acc = np.array(vectors, dtype=float)
    out = saturate_norm(acc, limit)
    norm_in, norm_out = np.linalg.norm(acc, axis=-1), np.linalg.norm(out, axis=-1)
    assert np.all(norm_out <= limit * (1 + 1e-12))
    np.testing.assert_allclose(norm_out, np.minimum(norm_in, limit), rtol=1e-12, atol=1e-300)
    big = norm_in > 1e-9
    # Same direction: the 2-D cross product vanishes and the dot product is positive.
    cross = acc[big, 0] * out[big, 1] - acc[big, 1] * out[big, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9 * max(1.0, float(np.max(norm_in))))
    assert np.all(np.einsum("ij,ij->i", acc[big], out[big]) > 0)


def test_component_saturation_and_unlimited():
    acc = np.array([[3.0, -0.5], [-4.0, 2.0]])
    np.testing.assert_array_equal(saturate_components(acc, 1.0), [[1.0, -0.5], [-1.0, 1.0]])
    np.testing.assert_array_equal(saturate(acc, 1.0, "component"), saturate_components(acc, 1.0))
    assert saturate(acc, None) is acc
    with pytest.raises(ValueError, match="saturation mode"):
        saturate(acc, 1.0, "bogus")


@given(finite, finite, finite, finite, finite, finite, finite, finite)
@settings(max_examples=100, deadline=None)
def test_los_round_trip(px, py, vx, vy, tx, ty, wx, wy):
    pos_p, vel_p = np.array([px, py]), np.array([vx, vy])
    pos_t, vel_t = np.array([tx, ty]), np.array([wx, wy])
    if np.hypot(tx - px, ty - py) < 1e-3:
        return
    x, e_r = los_state(pos_p, vel_p, pos_t, vel_t)
    theta = np.arctan2(e_r[1], e_r[0])
    rel_pos, rel_vel = los_to_relative(x, theta)
    np.testing.assert_allclose(rel_pos, pos_t - pos_p, atol=1e-9)
    np.testing.assert_allclose(rel_vel, vel_t - vel_p, atol=1e-9)
    acc = np.array([wx, vy])
    np.testing.assert_allclose(los_to_inertial(inertial_to_los(acc, e_r), e_r), acc, atol=1e-9)


def test_los_state_of_a_known_geometry():
    # Target straight above, moving right: r = 2, ṙ = 0, rθ̇ = v·ê_θ = −1 (ê_θ points to −x).
    x, e_r = los_state(np.zeros(2), np.zeros(2), np.array([0.0, 2.0]), np.array([1.0, 0.0]))
    np.testing.assert_allclose(x, [2.0, 0.0, -1.0])
    np.testing.assert_allclose(e_r, [0.0, 1.0])
    _, _, e_theta = los_basis(np.array([0.0, 2.0]))
    np.testing.assert_allclose(e_theta, [-1.0, 0.0])


def test_los_rates_match_finite_differences_of_inertial_motion():
    """(4.2) is the LOS form of the inertial double integrator."""
    rng = np.random.default_rng(0)
    for _ in range(10):
        pos_p, vel_p, pos_t, vel_t = rng.normal(size=(4, 2)) * 2
        acc_p, acc_t = rng.normal(size=(2, 2))
        x, e_r = los_state(pos_p, vel_p, pos_t, vel_t)
        u = inertial_to_los(acc_t - acc_p, e_r)
        h = 1e-6
        p2 = np.array([pos_p, pos_t])[None].copy()
        v2 = np.array([vel_p, vel_t])[None].copy()
        integrate_zoh(p2, v2, np.array([acc_p, acc_t])[None], h)
        x_h, _ = los_state(p2[0, 0], v2[0, 0], p2[0, 1], v2[0, 1])
        np.testing.assert_allclose((x_h - x) / h, los_rates(x, u), rtol=1e-4, atol=1e-4)


def test_latency_is_a_whole_number_of_steps():
    """§5.4.1's 170 ms: 17 steps of 0.01 s; at 0.02 s it is 8.5 steps, which is refused (Python's
    round made it 8, i.e. 0.16 s)."""
    assert delay_steps(0.17, 0.01) == 17
    assert delay_steps(0.3, 0.1) == 3  # 2.9999999999999996 steps in floating point
    with pytest.raises(ValueError, match=r"latency=0.17 must be a whole number of steps of "
                                         r"dt=0.02 \(it is 8.5 steps\)"):
        delay_steps(0.17, 0.02)


def test_latency_shifts_commands_by_exactly_d_steps():
    d = delay_steps(0.16, 0.04)
    assert d == 4
    buf = LatencyBuffer(d, (2, 1, 2))
    commands = (10 * np.arange(10.0)[:, None] + np.arange(2.0)[None])[:, :, None, None] * np.ones(2)
    applied = np.array([buf.push(c) for c in commands])
    np.testing.assert_array_equal(applied[:d], 0.0)  # nothing commanded yet: coast
    np.testing.assert_array_equal(applied[d:], commands[:-d])
    buf.reset(np.array([True, False]))
    out = buf.push(np.zeros((2, 1, 2)))
    assert np.all(out[0] == 0) and np.all(out[1] == commands[10 - d, 1])


def test_zero_latency_is_pass_through():
    buf = LatencyBuffer(0, (1, 2))
    cmd = np.ones((1, 2))
    assert buf.push(cmd) is cmd
    with pytest.raises(ValueError, match="latency"):
        LatencyBuffer(-1, (1, 2))


def test_chunked_stream_matches_generator_and_respects_active_mask():
    stream = ChunkedStream(2, (3,), "normal", chunk=4)
    stream.seed([np.random.default_rng(1), np.random.default_rng(2)])
    draws = np.array([stream.draw() for _ in range(10)])
    expected = np.random.default_rng(1).standard_normal((12, 3))[:10]
    np.testing.assert_array_equal(draws[:, 0], expected)
    stream.seed([np.random.default_rng(1), np.random.default_rng(2)])
    first = stream.draw(active=np.array([True, False]))
    second = stream.draw()
    np.testing.assert_array_equal(first[1], second[1])  # env 1 did not consume its draw
    assert not np.array_equal(first[0], second[0])
    with pytest.raises(RuntimeError, match="reset"):
        ChunkedStream(1, (1,)).draw()
