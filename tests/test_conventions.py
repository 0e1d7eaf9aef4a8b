"""PettingZoo and Gymnasium conventions: ``max_cycles``, list seeds, departed agents' actions,
and no stepping past the end of a Gymnasium episode."""

import gymnasium
import numpy as np
import pytest

import mozzie_envs  # noqa: F401  (registers the ids)
from mozzie_envs import guardians_v1, guardians_vs_intruders_v1, pursuit_v0
from mozzie_envs.guardians import GuardiansConfig
from mozzie_envs.pursuit.gym_env import PursuitEnv, PursuitVectorEnv

SHORT = {"warmup": 3.0, "arrival_spread": 1.0, "intruder_distance": 3.0}
FACES = {
    "pursuit_agent_target": (pursuit_v0, {}),
    "pursuit_scripted_target": (pursuit_v0, {"target": "random"}),
    "guardians": (guardians_v1, {**SHORT, "n_guardians": 3}),
    "two_team_game": (guardians_vs_intruders_v1, {**SHORT, "n_guardians": 3}),
}


def _zeros(env):
    return {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.agents}


def _steps_until_done(env, seed=0):
    env.reset(seed=seed)
    steps = 0
    while env.agents:
        _, _, term, trunc, _ = env.step(_zeros(env))
        steps += 1
    return steps, term, trunc


# ----------------------------------------------------------------------------- max_cycles
@pytest.mark.parametrize("face", FACES)
def test_max_cycles_truncates_after_exactly_that_many_steps(face):
    mod, kwargs = FACES[face]
    env = mod.parallel_env(max_cycles=7, **kwargs)
    assert env.config.max_steps == 7
    assert env.config.max_time == pytest.approx(7 * env.config.dt)
    steps, term, trunc = _steps_until_done(env)
    assert steps == 7 and all(trunc.values()) and not any(term.values())


@pytest.mark.parametrize("face", FACES)
def test_max_cycles_agreeing_with_max_time_is_accepted_and_disagreeing_raises(face):
    mod, kwargs = FACES[face]
    dt = mod.parallel_env(**kwargs).config.dt
    assert mod.parallel_env(max_cycles=50, max_time=50 * dt, **kwargs).config.max_steps == 50
    with pytest.raises(ValueError, match=r"max_cycles=49 .*max_time=") as err:
        mod.parallel_env(max_cycles=49, max_time=50 * dt, **kwargs)
    assert "max_time" in str(err.value) and "max_cycles" in str(err.value)


def test_max_cycles_counts_steps_of_the_given_dt_and_reaches_every_constructor():
    assert pursuit_v0.parallel_env(max_cycles=20, dt=0.05).config.max_time == pytest.approx(1.0)
    assert pursuit_v0.env(max_cycles=20).unwrapped.config.max_steps == 20
    assert gymnasium.make("mozzie/Pursuit-v0", max_cycles=20).unwrapped.config.max_steps == 20
    vec = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=2, max_cycles=20)
    assert vec.unwrapped.config.max_steps == 20
    cfg = GuardiansConfig.from_nondimensional(4.5, 0.5, max_cycles=30, **SHORT)
    assert cfg.max_steps == 30
    # Over an explicit config, max_cycles replaces its horizon.
    base = GuardiansConfig(max_time=100.0, **SHORT)
    assert guardians_v1.parallel_env(config=base, max_cycles=30).config.max_steps == 30


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_bad_max_cycles_raises_naming_it(bad):
    with pytest.raises(ValueError, match="max_cycles"):
        pursuit_v0.parallel_env(max_cycles=bad)
    with pytest.raises(ValueError, match="max_cycles"):
        guardians_v1.parallel_env(max_cycles=bad)


def test_max_cycles_is_documented_on_every_face():
    for mod in (pursuit_v0, guardians_v1, guardians_vs_intruders_v1):
        assert "max_cycles" in mod.__doc__


# ---------------------------------------------------------------------------- list seeds
def _first_obs(seed, **kwargs):
    return PursuitEnv(target="random", **kwargs).reset(seed=seed)[0]


@pytest.mark.parametrize("mode", ["vector_entry_point", "sync"])
def test_vector_reset_takes_a_list_of_seeds(mode):
    vec = gymnasium.make_vec("mozzie/Pursuit-v0", num_envs=3, vectorization_mode=mode,
                             target="random")
    obs, _ = vec.reset(seed=[11, None, 5])
    assert np.array_equal(obs[0], _first_obs(11)) and np.array_equal(obs[2], _first_obs(5))
    # A list of ints is the same as the int convention seed + b.
    assert np.array_equal(vec.reset(seed=[7, 8, 9])[0], vec.reset(seed=7)[0])
    # None in the list keeps that environment's stream going, so its next episode differs.
    again, _ = vec.reset(seed=[11, None, 5])
    assert np.array_equal(again[[0, 2]], obs[[0, 2]]) and not np.array_equal(again[1], obs[1])


def test_vector_reset_with_a_list_of_the_wrong_length_raises():
    with pytest.raises(ValueError, match="seed"):
        PursuitVectorEnv(num_envs=3, target="random").reset(seed=[1, 2])


# ------------------------------------------------------------------ agents that have left
def _game_with_an_early_leaver(seed=0):
    """Two learning intruders: intruder_0 passes O at t = 1 s and leaves the area at 2 s,
    intruder_1 arrives at t = 4 s, so the game goes on after intruder_0 has left."""
    schedule = {"arrival_times": [1.0, 4.0], "azimuths": [0.0, np.pi]}
    env = guardians_vs_intruders_v1.parallel_env(n_guardians=2, n_intruders=2,
                                                 intruder_schedule=schedule, **SHORT)
    env.reset(seed=seed)
    return env


def test_actions_for_agents_that_have_left_are_ignored():
    clean, noisy = _game_with_an_early_leaver(), _game_with_an_early_leaver()
    left_while_running = False
    while clean.agents:
        gone = [a for a in noisy.possible_agents if a not in noisy.agents]
        left_while_running |= bool(gone)
        actions = _zeros(clean)
        junk = {a: np.full(noisy.action_space(a).shape, 0.9, np.float32) for a in gone}
        out_clean = clean.step(actions)
        out_noisy = noisy.step({**actions, **junk})
        for d_clean, d_noisy in zip(out_clean[:4], out_noisy[:4], strict=True):
            assert d_clean.keys() == d_noisy.keys()
            for a in d_clean:
                assert np.array_equal(d_clean[a], d_noisy[a])
        assert noisy.agents == clean.agents
    assert left_while_running


@pytest.mark.parametrize("face", FACES)
def test_unknown_agent_names_still_raise_naming_the_agent(face):
    mod, kwargs = FACES[face]
    env = mod.parallel_env(**kwargs)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="'no_such_agent'"):
        env.step({**_zeros(env), "no_such_agent": np.zeros(2)})


# --------------------------------------------------------- Gymnasium: no step past the end
def test_gymnasium_env_refuses_to_step_after_termination_until_reset():
    env = PursuitEnv(target="constant_velocity", initial_state={
        "positions": [[0.0, 0.0], [0.05, 0.0]], "velocities": [[0.0, 0.0], [0.0, 0.0]]})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(np.zeros(2))
    assert terminated and not truncated
    with pytest.raises(RuntimeError, match=r"terminated or was truncated.*reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    assert env.step(np.zeros(2))[2]


def test_gymnasium_env_refuses_to_step_after_truncation_until_reset():
    env = gymnasium.make("mozzie/Pursuit-v0", max_cycles=3, mode="tracking").unwrapped
    env.reset(seed=0)
    ends = [env.step(np.zeros(2))[3] for _ in range(3)]
    assert ends == [False, False, True]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=1)
    env.step(np.zeros(2))
