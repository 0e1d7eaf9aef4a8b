"""Alternating best-response training: the opponent pool, a tiny game, cross-play, resume."""

import copy
import json

import numpy as np
import pytest

from mozzie_baselines.guardians import RandomSwarming, Static
from mozzie_envs.guardians.intruders import BreakAway, Straight
from mozzie_envs.sb3 import SharedVecEnv
from mozzie_envs.tasks import get_task
from mozzie_train.pool import PolicyPool

GAME = get_task("guardians-vs-intruders")


class Scaled:
    """obs (B, n, D) -> k·obs[..., :2]; records bind/reset/calls."""

    def __init__(self, k):
        self.k, self.calls, self.bound, self.seeds = k, 0, None, []

    def __call__(self, obs):
        self.calls += 1
        return self.k * np.asarray(obs)[..., :2]

    def bind(self, config):
        self.bound = config
        return self

    def reset(self, seed=None):
        self.seeds.append(seed)
        return self


class Rebinds:
    """bind returns a different callable (the pool must keep it)."""

    def __init__(self):
        self.replacement = Scaled(-5.0)

    def __call__(self, obs):
        raise AssertionError("the unbound object must not be called after bind")

    def bind(self, config):
        return self.replacement


# ------------------------------------------------------------------------------ PolicyPool
@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_env_b_is_played_by_member_b_mod_m_with_each_members_exact_actions():
    members = [Scaled(1.0), Scaled(10.0), Scaled(100.0)]
    pool = PolicyPool(members, ["a", "b", "c"])
    obs = np.random.default_rng(0).normal(size=(7, 4, 5))
    out = pool(obs)
    assert out.shape == (7, 4, 2)
    np.testing.assert_array_equal(pool.assignment(7), [0, 1, 2, 0, 1, 2, 0])
    for b in range(7):
        np.testing.assert_array_equal(out[b], members[b % 3].k * obs[b, :, :2])
    # Each member was called once, on the whole batch (no per-environment loop).
    assert [m.calls for m in members] == [1, 1, 1]


def test_stateful_members_see_the_whole_batch_as_if_alone():
    cfg = GAME.config
    pool = PolicyPool([Static(), RandomSwarming(k_r=0.2)], ["Static", "RS"]).bind(cfg)
    alone = [copy.deepcopy(m) for m in pool.members]
    pool.reset(seed=3)
    for member, seed in zip(alone, pool.member_seeds(3), strict=True):
        member.reset(seed=seed)
    venv = SharedVecEnv(cfg, num_envs=4, team="guardians", opponent=Straight())
    venv.reset()
    for _ in range(5):
        obs = venv.batch.observations()
        out = pool(obs)
        expected = [m(obs) for m in alone]
        np.testing.assert_array_equal(out[0::2], expected[0][0::2])
        np.testing.assert_array_equal(out[1::2], expected[1][1::2])
        venv.step(out.reshape(venv.num_envs, -1))


def test_bind_and_reset_pass_through_with_distinct_derived_seeds():
    a, b, plain = Scaled(1.0), Scaled(2.0), lambda obs: np.zeros(obs.shape[:-1] + (2,))
    rebinds = Rebinds()
    pool = PolicyPool([a, b, plain, rebinds], ["a", "b", "plain", "rebinds"])
    assert pool.bind("cfg") is pool
    assert a.bound == "cfg" and b.bound == "cfg"
    assert pool.members[3] is rebinds.replacement
    assert pool.reset(seed=7) is pool
    seeds = pool.member_seeds(7)
    assert len(set(seeds)) == 4 and a.seeds == [seeds[0]] and b.seeds == [seeds[1]]
    assert seeds == pool.member_seeds(7) != pool.member_seeds(8)  # deterministic in the seed
    pool.reset(seed=None)
    assert a.seeds[-1] is None
    np.testing.assert_array_equal(pool(np.ones((4, 1, 3)))[3], -5.0 * np.ones((1, 2)))


def test_pool_as_shared_vec_env_opponent_is_bound_and_reset():
    a, b = Scaled(0.0), Scaled(0.0)
    pool = PolicyPool([a, b], ["a", "b"])
    venv = SharedVecEnv(GAME.config, num_envs=2, team="guardians", opponent=pool, seed=11)
    assert venv.opponent is pool and a.bound is GAME.config
    venv.reset()
    assert a.seeds == [pool.member_seeds(11)[0]]
    venv.step(np.zeros((venv.num_envs, 3)))
    assert a.calls == b.calls == 1


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_real_intruder_policies_in_a_pool():
    cfg = GAME.config
    pool = PolicyPool([Straight(), BreakAway()], ["Straight", "BreakAway"]).bind(cfg)
    straight, breakaway = Straight().bind(cfg), BreakAway().bind(cfg)
    venv = SharedVecEnv(cfg, num_envs=3, team="guardians", opponent=Straight())
    venv.reset()
    obs = venv.batch.intruder_observations()
    out = pool(obs)
    np.testing.assert_array_equal(out[[0, 2]], straight(obs)[[0, 2]])
    np.testing.assert_array_equal(out[1], breakaway(obs)[1])


def test_bad_input():
    with pytest.raises(ValueError, match="at least one"):
        PolicyPool([], [])
    with pytest.raises(ValueError, match="one label per member"):
        PolicyPool([Scaled(1.0)], ["a", "b"])
    with pytest.raises(ValueError, match="distinct"):
        PolicyPool([Scaled(1.0), Scaled(2.0)], ["a", "a"])
    with pytest.raises(ValueError, match="callable"):
        PolicyPool([42], ["x"])
    odd = PolicyPool([Scaled(1.0), lambda obs: np.zeros(obs.shape[:-1] + (3,))], ["a", "b"])
    with pytest.raises(ValueError, match="shaped"):
        odd(np.ones((2, 1, 4)))
    with pytest.warns(UserWarning, match="not balanced"):
        PolicyPool([Scaled(1.0), Scaled(2.0)], ["a", "b"])(np.ones((3, 1, 4)))


# ------------------------------------------------------------------------------- tiny game
SHORT_GAME = GAME.with_config(warmup=2.0, arrival_spread=0.5, intruder_distance=3.0)
TINY = {"n_envs": 2, "n_steps": 32, "batch_size": 32, "policy_kwargs": {"net_arch": [16]},
        "eval_freq": 10**9, "eval_episodes": 1}


@pytest.fixture(scope="module")
def tiny_game(tmp_path_factory):
    torch = pytest.importorskip("torch")
    pytest.importorskip("mozzie_train.sb3")
    from mozzie_train.game import train_game

    torch.set_num_threads(1)
    run_dir = tmp_path_factory.mktemp("game") / "game_ppo_seed0"
    result = train_game(SHORT_GAME, "ppo", rounds=1, timesteps=128, seed=0, run_dir=run_dir,
                        episodes=2, hyperparams=TINY, tensorboard=False)
    return run_dir, result


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_tiny_game_writes_phases_models_and_crossplay(tiny_game):
    run_dir, result = tiny_game
    state = json.loads((run_dir / "game.json").read_text())
    assert state["complete"] and state["rounds"] == 1 and state["seed"] == 0
    assert [(p["name"], p["seed"]) for p in state["phases"]] == [("round0_guardians", 0),
                                                                 ("round0_intruders", 1)]
    guardians, intruders = state["phases"]
    assert list(guardians["opponents"]) == list(GAME.side("guardians").opponents)
    assert list(intruders["opponents"]) == [*GAME.side("intruders").opponents, "ppo_round0"]
    for phase in state["phases"]:
        assert (run_dir / phase["model_path"]).is_file()
    run_info = json.loads((run_dir / "game_run.json").read_text())
    assert run_info["task"]["id"] == GAME.id and "versions" in run_info and "git" in run_info

    report = json.loads((run_dir / "crossplay.json").read_text())
    assert report["guardians"] == [*GAME.side("guardians").baselines, "ppo_round0"]
    assert report["intruders"] == [*GAME.side("intruders").baselines, "ppo_round0"]
    cell = report["cells"]["ppo_round0"]["ppo_round0"]
    assert cell["j_g"]["n"] == 2 and len(cell["j_g"]["ci"]) == 2
    assert {"p_capture_before", "p_capture_after", "p_intrusion"} <= set(cell["probabilities"])
    assert report["security_strategy"] in report["guardians"]
    markdown = (run_dir / "crossplay.md").read_text()
    assert "ppo_round0" in markdown and "**" in markdown and "security strategy" in markdown
    assert (run_dir / "crossplay.png").stat().st_size > 0
    rows = (run_dir / "crossplay.csv").read_text().splitlines()
    assert len(rows) == 1 + len(report["guardians"]) * len(report["intruders"])
    assert result["crossplay"]["matrix"] == report["matrix"]


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_crossplay_cells_are_evaluate_results(tiny_game):
    from mozzie_eval.benchmark.evaluate import evaluate
    from mozzie_train.game import load_frozen

    run_dir, result = tiny_game
    model = load_frozen(run_dir / "round0_intruders" / "model.zip", SHORT_GAME, "intruders")
    direct = evaluate(SHORT_GAME, "VelocityAlignment", team="guardians", opponent=model,
                      episodes=2)
    cell = result["crossplay"]["cells"]["VelocityAlignment"]["ppo_round0"]
    assert cell["j_g"]["mean"] == direct["score"]["estimate"]


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_resume_after_completion_does_not_retrain(tiny_game, capsys):
    from mozzie_train.game import main, train_game

    run_dir, _ = tiny_game
    models = sorted(run_dir.glob("round*/model.zip"))
    before = {p: p.stat().st_mtime_ns for p in models}
    # Settings not given (rounds, timesteps, hyperparams, episodes) come from game.json.
    result = train_game(SHORT_GAME, "ppo", rounds=None, seed=0, run_dir=run_dir, resume=True)
    assert {p: p.stat().st_mtime_ns for p in models} == before
    assert "cross-play up to date" in capsys.readouterr().out
    assert len(result["phases"]) == 2 and result["state"]["complete"]
    with pytest.raises(ValueError, match="exists: pass resume=True"):
        train_game(SHORT_GAME, "ppo", rounds=1, run_dir=run_dir)
    with pytest.raises(ValueError, match="timesteps"):
        train_game(SHORT_GAME, "ppo", rounds=1, timesteps=999, run_dir=run_dir, resume=True)
    # The CLI's task is the full game, whose configuration differs from this run's.
    with pytest.raises(ValueError, match="configuration differs"):
        main(["--resume", "--run-dir", str(run_dir), "--no-progress"])
    assert {p: p.stat().st_mtime_ns for p in models} == before


def test_parse_set():
    from mozzie_train.game import parse_set

    assert parse_set(["n_steps=64", "policy_kwargs.net_arch=[16, 16]", "activation=tanh",
                      "policy_kwargs.ortho_init=False"]) == {
        "n_steps": 64, "activation": "tanh",
        "policy_kwargs": {"net_arch": [16, 16], "ortho_init": False}}
    with pytest.raises(ValueError, match="key=value"):
        parse_set(["n_steps"])


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_resume_continues_an_interrupted_phase_from_its_checkpoint(tiny_game, capsys):
    from mozzie_train.game import train_game

    run_dir, _ = tiny_game
    # As if the game stopped during round0_intruders: game.json lacks it, its model is gone,
    # its checkpoint is there.
    state_path = run_dir / "game.json"
    state = json.loads(state_path.read_text())
    state["phases"], state["complete"] = state["phases"][:1], False
    state_path.write_text(json.dumps(state))
    (run_dir / "round0_intruders" / "model.zip").unlink()
    guardian_model = run_dir / "round0_guardians" / "model.zip"
    before = guardian_model.stat().st_mtime_ns
    result = train_game(SHORT_GAME, "ppo", seed=0, run_dir=run_dir, resume=True)
    assert "round0_intruders: intruders" in capsys.readouterr().out
    assert [p["resumed"] for p in result["phases"]] == [False, True]
    assert (run_dir / "round0_intruders" / "model.zip").is_file()
    assert guardian_model.stat().st_mtime_ns == before
    assert result["state"]["complete"] and result["state"]["crossplay"] is not None
