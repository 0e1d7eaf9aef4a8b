"""The swarm-analysis toolkit on cases with known answers (Chapters 2–3)."""

import numpy as np
import pytest

from mozzie_envs.swarm_analysis import (
    R_STAR,
    Trajectories,
    close_encounter_frame,
    correlation_matrix,
    csv_text,
    delay_margin,
    fit_coupling,
    fitted_acceleration,
    interaction_durations,
    interaction_graph,
    lagged_correlations,
    neighbour_rank_of_partner,
    optimal_lag,
    pair_correlation,
    pair_distances,
    pursuit_metrics,
    randomized_edges,
    read_csv,
    size_distribution,
    subgroup_sizes,
    subgroups,
    subgroups_against_swarm_size,
    unit_velocity_cross_correlation,
    write_csv,
)

DT = 0.04  # the tracking data's frame interval (§2.1)


def wiggly(frames, seed=0, dims=3):
    """A smooth random velocity signal (T, D) that turns every few frames."""
    rng = np.random.default_rng(seed)
    raw = rng.normal(size=(frames + 8, dims))
    kernel = np.ones(4) / 4
    smooth = np.stack([np.convolve(raw[:, d], kernel, "valid") for d in range(dims)], -1)
    return smooth[:frames]


# ---------------------------------------------------------------- (2.2)–(2.4) correlation
def test_identical_and_antiparallel_trajectories():
    v = wiggly(60)
    value, lag = pair_correlation(v, v)
    inside = ~np.isnan(value)
    assert inside.sum() == 60 - 10 - 2 * 4  # T_w/2 + m_max frames lost at each end
    np.testing.assert_allclose(value[inside], 1.0)
    assert (lag[inside] == 0).all()
    value, _ = pair_correlation(v, -v)
    np.testing.assert_allclose(value[~np.isnan(value)], -1.0)


def test_lagged_copy_gives_the_lag_and_who_follows():
    v_j = wiggly(80, seed=1)
    v_i = np.roll(v_j, 2, axis=0)  # i repeats j's direction 2 frames later: i follows j
    value, lag = pair_correlation(v_i, v_j)
    inside = ~np.isnan(value)
    inside[:12] = False  # the roll's wrap-around
    assert (lag[inside] == 2).all()
    np.testing.assert_allclose(value[inside], 1.0)
    value_ji, lag_ji = pair_correlation(v_j, v_i)
    assert (lag_ji[inside] == -2).all()  # C_ji = C_ij, m*_ji = −m*_ij
    np.testing.assert_allclose(value_ji[inside], value[inside])


def test_unit_velocity_correlation_ignores_speed_and_averages_the_window():
    v = wiggly(40, seed=2)
    r = unit_velocity_cross_correlation(v, 5.0 * v, 0)
    np.testing.assert_allclose(r[5:-5], 1.0)
    assert np.isnan(r[:5]).all() and np.isnan(r[-5:]).all()
    # Parallel for frames 5..10 of the window 5..15 around t = 10, perpendicular after: 6/11.
    a = np.tile([1.0, 0.0], (21, 1))
    b = np.tile([1.0, 0.0], (21, 1))
    b[11:] = [0.0, 1.0]
    assert unit_velocity_cross_correlation(a, b, 0, t_w=10)[10] == pytest.approx(6 / 11)


def test_optimal_lag_rules():
    # Rows m = −2..2. A single interior peak wins; an end value (no critical point) does not.
    assert optimal_lag(np.array([[0.1], [0.5], [0.2], [0.3], [0.9]]))[0] == -1
    # Two local maxima: the larger.
    assert optimal_lag(np.array([[0.0], [0.6], [0.1], [0.8], [0.2]]))[0] == 1
    # Monotone or flat: no critical point, m* = 0.
    assert optimal_lag(np.array([[0.1], [0.2], [0.3], [0.4], [0.5]]))[0] == 0
    assert optimal_lag(np.full((5, 1), 0.7))[0] == 0


def test_independent_trajectories_are_rarely_classified_as_interacting():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(2, 4000, 3))  # independent white directions
    value, _ = pair_correlation(v[0], v[1])
    inside = value[~np.isnan(value)]
    at_lag_0 = lagged_correlations(v[0], v[1])[4]
    assert abs(np.nanmean(at_lag_0)) < 0.02  # (2.2) itself: no correlation on average
    # The optimal lag (2.4) picks the best of the local maxima, so C leans positive, yet an
    # independent pair seldom passes r*.
    assert inside.mean() > 0.1 and (inside > R_STAR).mean() < 0.01


def test_correlation_matrix_is_symmetric_with_antisymmetric_lags():
    v = np.stack([wiggly(50, seed=s) for s in range(4)])
    v[1] = np.roll(v[0], 1, axis=0)
    traj = Trajectories(np.cumsum(v, axis=1) * DT, v, DT)
    value, lag = correlation_matrix(traj)
    assert value.shape == (4, 4, 50) and np.isnan(value[np.arange(4), np.arange(4)]).all()
    np.testing.assert_array_equal(np.nan_to_num(value), np.nan_to_num(value.swapaxes(0, 1)))
    np.testing.assert_array_equal(lag, -lag.swapaxes(0, 1))
    single, single_lag = pair_correlation(v[2], v[3])
    np.testing.assert_array_equal(np.nan_to_num(value[2, 3]), np.nan_to_num(single))
    assert lagged_correlations(v[2], v[3]).shape == (9, 50)


def test_nan_frames_give_nan_not_numbers():
    v = wiggly(40, seed=4)
    w = v.copy()
    w[20] = np.nan
    value, _ = pair_correlation(v, w)
    assert np.isnan(value[15:26]).all()  # every window that holds frame 20 (± m_max)
    assert np.isfinite(value[9:11]).all()


def test_bad_windows_raise():
    v = wiggly(20)
    with pytest.raises(ValueError, match="t_w=9 must be an even integer"):
        pair_correlation(v, v, t_w=9)
    with pytest.raises(ValueError, match="m_max=-1"):
        pair_correlation(v, v, m_max=-1)


# -------------------------------------------------------------------- graph and subgroups
def graph_of(edges, n, frames=1):
    adjacency = np.zeros((n, n, frames), bool)
    for j, i in edges:
        adjacency[j, i, :] = True
    return adjacency


def test_subgroups_are_weakly_connected_components():
    # 0 → 1 → 2 (a chain), 4 → 3 and 5 → 3 (two following one), 6 alone.
    labels = subgroups(graph_of([(0, 1), (1, 2), (4, 3), (5, 3)], 7))[:, 0]
    assert labels[0] == labels[1] == labels[2]
    assert labels[3] == labels[4] == labels[5] != labels[0]
    assert labels[6] not in labels[:6]
    sizes = subgroup_sizes(labels[:, None])[:, 0]
    assert sizes.tolist() == [3, 3, 3, 3, 3, 3, 1]
    values, probability = size_distribution(sizes)
    assert values.tolist() == [3] and probability.tolist() == [1.0]


def test_graph_edges_point_to_the_follower():
    correlation = np.full((3, 3, 1), 0.9)
    correlation[:, :, 0][np.diag_indices(3)] = np.nan
    correlation[0, 2] = correlation[2, 0] = 0.1  # 0 and 2 do not interact
    lag = np.zeros((3, 3, 1), int)
    lag[1, 0], lag[0, 1] = 2, -2  # 1 follows 0
    adjacency = interaction_graph(correlation, lag)[:, :, 0]
    assert adjacency[0, 1] and not adjacency[1, 0]
    assert adjacency[1, 2] and adjacency[2, 1]  # m* = 0: both ways
    assert not adjacency[0, 2] and not adjacency[2, 0]


def test_randomized_edges_keep_the_edge_count_among_present_agents():
    rng = np.random.default_rng(0)
    adjacency = graph_of([(0, 1), (2, 3), (4, 5)], 8, frames=5)
    present = np.ones((8, 5), bool)
    present[7] = False
    null = randomized_edges(adjacency, present, rng)
    upper = np.triu_indices(8, 1)
    assert (null[upper[0], upper[1]].sum(axis=0) == 3).all()
    assert not null[7].any() and (null == null.swapaxes(0, 1)).all()


def test_durations_regression_and_ranks():
    correlation = np.zeros((2, 2, 10))
    correlation[0, 1, 2:5] = correlation[1, 0, 2:5] = 0.9  # one run of 3 frames
    correlation[0, 1, 8:] = correlation[1, 0, 8:] = 0.9  # and one cut by the end
    np.testing.assert_allclose(interaction_durations(correlation, DT), [3 * DT, 2 * DT])

    # Agents on a line at 0, 1, 3, 6: agent 0's partner is agent 2 (its 2nd-nearest).
    pos = np.array([[0.0, 0], [1, 0], [3, 0], [6, 0]])[:, None, :]
    corr = np.full((4, 4, 1), 0.0)
    corr[0, 2] = corr[2, 0] = 0.95
    corr[0, 1] = corr[1, 0] = 0.8
    ranks = neighbour_rank_of_partner(corr, pair_distances(pos))
    # 0's partner 2 is its 2nd-nearest; 1's partner 0 its nearest; 2's partner 0 (at 3) comes
    # after 1 (at 2) and ties with 3 (at 3, not closer): rank 2.
    assert ranks.tolist() == [2, 1, 2]

    labels = np.array([[0, 0], [0, 0], [1, 1], [2, 1]])  # t=0: groups {0,1}, {2}, {3}
    present = np.ones((4, 2), bool)
    fit = subgroups_against_swarm_size(labels, present)
    assert fit.n_subgroups.tolist() == [1, 2] and fit.swarm_size.tolist() == [4, 4]
    assert fit.slope == pytest.approx(3 / 8)


# ------------------------------------------------------------------ (3.1), (3.3), (3.4)
def test_pursuit_metrics_of_a_head_on_chase():
    t = np.arange(20)[:, None] * DT
    male = np.hstack([t * 1.0, 0 * t])
    female = np.hstack([1.0 + t * 0.5, 0 * t])
    male_v = np.tile([1.0, 0.0], (20, 1))
    female_v = np.tile([0.5, 0.0], (20, 1))
    m = pursuit_metrics(male, male_v, female, female_v)
    np.testing.assert_allclose(m.male_pursuit, 1.0)  # the male flies at the female
    np.testing.assert_allclose(m.female_pursuit, -1.0)  # the female flies away
    np.testing.assert_allclose(m.motion_camouflage, -1.0)  # closing on a fixed line of sight
    distance = np.linalg.norm(female - male, axis=1)
    assert close_encounter_frame(distance, 0.9) == int(np.argmax(distance < 0.9))
    assert close_encounter_frame(distance, 0.01) is None


def simulate_coupling(k, b, lag, frames, dt, seed=0, substeps=20):
    """(3.3) with a delay of ``lag`` frames and a random forcing held over each frame, integrated
    in fine substeps and sampled at the frames (as tracking samples a continuous flight)."""
    rng = np.random.default_rng(seed)
    h = dt / substeps
    delay = lag * substeps
    steps = frames * substeps
    r = np.zeros((steps + 1, 3))
    v = np.zeros((steps + 1, 3))
    r[: delay + 1] = [0.1, -0.05, 0.02]
    forcing = np.repeat(rng.normal(0, 1.0, (frames + 1, 3)), substeps, axis=0)
    for n in range(delay, steps):
        a = -k * r[n - delay] - b * v[n - delay] + forcing[n]
        v[n + 1] = v[n] + a * h
        r[n + 1] = r[n] + v[n + 1] * h
    return r[::substeps][:frames], v[::substeps][:frames]


def test_fit_coupling_recovers_known_gains_and_delay():
    k, b, lag = 20.0, 3.0, 1
    r, v = simulate_coupling(k, b, lag, 3000, DT)
    fit = fit_coupling(r, v, DT)
    assert fit.lag == lag and fit.tau == pytest.approx(lag * DT)
    assert fit.k == pytest.approx(k, rel=0.1) and fit.b == pytest.approx(b, rel=0.1)
    assert fit.r_squared == max(x for x in fit.r_squared_by_lag if np.isfinite(x))
    assert fit.adjusted_r_squared <= fit.r_squared
    assert fitted_acceleration(fit, r, v).shape == r.shape
    with pytest.raises(ValueError, match="max_lag"):
        fit_coupling(r, v, DT, max_lag=-1)


def test_delay_margin_matches_the_roots_of_the_characteristic_equation():
    k, b = np.array([5.0, 20.0, 60.0]), np.array([1.0, 3.0, 8.0])
    tau = delay_margin(k, b)
    omega = np.sqrt((b**2 + np.sqrt(b**4 + 4 * k**2)) / 2)
    lam = 1j * omega
    residual = lam**2 + (b * lam + k) * np.exp(-lam * tau)  # (3.4) at λ = iω
    np.testing.assert_allclose(np.abs(residual), 0.0, atol=1e-9)
    # No imaginary root at a smaller delay: |f(iω)| > 0 on a fine ω grid for τ < τ*.
    grid = np.linspace(0.01, 3 * omega.max(), 20000)
    for kk, bb, tt in zip(k, b, tau, strict=True):
        for t_try in (0.5 * tt, 0.95 * tt):
            f = (1j * grid) ** 2 + (bb * 1j * grid + kk) * np.exp(-1j * grid * t_try)
            assert np.abs(f).min() > 1e-3
    # The delayed system (3.3) decays below τ* and grows above it (a direct simulation).
    for kk, bb, tt in zip(k, b, tau, strict=True):
        assert _envelope(kk, bb, 0.8 * tt) < 0.1 < 10 < _envelope(kk, bb, 1.25 * tt)
    with pytest.raises(ValueError, match="k and b must be > 0"):
        delay_margin(-1.0, 1.0)


def _envelope(k, b, tau, periods=60):
    """Late over early amplitude of x'' = −k x(t − τ) − b x'(t − τ), fine Euler steps."""
    omega = np.sqrt((b**2 + np.sqrt(b**4 + 4 * k**2)) / 2)
    h = min(tau, 2 * np.pi / omega) / 200
    lag, steps = max(int(round(tau / h)), 1), int(periods * 2 * np.pi / omega / h)
    x = np.zeros(steps + lag + 1)
    v = np.zeros_like(x)
    x[: lag + 1] = 1.0
    for n in range(lag, steps + lag):
        v[n + 1] = v[n] + h * (-k * x[n - lag] - b * v[n - lag])
        x[n + 1] = x[n] + h * v[n + 1]
    quarter = len(x) // 4
    return np.abs(x[-quarter:]).max() / np.abs(x[lag:lag + quarter]).max()


# --------------------------------------------------------------------- trajectories & CSV
def test_csv_round_trip_with_gaps(tmp_path):
    rng = np.random.default_rng(5)
    pos = rng.normal(size=(3, 6, 3))
    vel = rng.normal(size=(3, 6, 3))
    pos[1, 2] = vel[1, 2] = np.nan  # agent 1 out of view at frame 2
    traj = Trajectories(pos, vel, DT, agents=("a", "b", "c"))
    path = write_csv(traj, tmp_path / "swarm.csv")
    back = read_csv(path, DT)
    assert back.agents == ("a", "b", "c") and back.dt == DT
    np.testing.assert_array_equal(back.positions, pos)
    np.testing.assert_array_equal(back.velocities, vel)
    assert not back.present[1, 2] and back.present.sum() == 17
    assert csv_text(traj).splitlines()[0] == "agent,frame,x,y,z,vx,vy,vz"


def test_bad_input_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"positions has shape \(3, 4\)"):
        Trajectories(np.zeros((3, 4)), np.zeros((3, 4)), DT)
    with pytest.raises(ValueError, match="dt=0"):
        Trajectories(np.zeros((1, 4, 2)), np.zeros((1, 4, 2)), 0)
    with pytest.raises(ValueError, match="infinite"):
        Trajectories(np.full((1, 4, 2), np.inf), np.zeros((1, 4, 2)), DT)
    bad = tmp_path / "bad.csv"
    bad.write_text("agent,frame,x,y\n0,0,1,2\n")
    with pytest.raises(ValueError, match=r"columns \['vx', 'vy'\] are missing"):
        read_csv(bad, DT)
    bad.write_text("agent,frame,x,y,vx,vy\n0,0,1,2,3,4\n0,0,1,2,3,4\n")
    with pytest.raises(ValueError, match="frame 0 twice"):
        read_csv(bad, DT)
    bad.write_text("agent,frame,x,y,vx,vy\n0,zero,1,2,3,4\n")
    with pytest.raises(ValueError, match="bad.csv:2"):
        read_csv(bad, DT)


def test_velocities_from_positions():
    t = np.arange(10) * DT
    pos = np.stack([t * 2.0, t**2], -1)[None]
    traj = Trajectories.from_positions(pos, DT)
    np.testing.assert_allclose(traj.velocities[0, 1:-1, 0], 2.0)
    np.testing.assert_allclose(traj.velocities[0, 1:-1, 1], 2 * t[1:-1])
