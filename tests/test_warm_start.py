"""mozzie_train.warm_start: behaviour cloning with DAgger from a scripted teacher, the critic
warm-up, and their path through mozzie-train. Tiny networks and budgets keep it to seconds."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from mozzie_baselines.guardians import DisturbanceObserver, Static, VelocityAlignment  # noqa: E402
from mozzie_envs.guardians.config import GuardiansConfig  # noqa: E402
from mozzie_envs.sb3 import SharedVecEnv  # noqa: E402
from mozzie_eval.benchmark.policies import make_policy  # noqa: E402
from mozzie_train.warm_start import (  # noqa: E402
    WARM_START_DEFAULTS,
    FrozenActor,
    Kickstart,
    TeacherTrack,
    actor_parameters,
    behaviour_clone,
    check_warm_start,
    collect,
    teacher_spec,
)
from tests.test_train import quick, short  # noqa: E402

torch.set_num_threads(1)

TASK = "guardians-strategy-gamma0.9"
#: The learner decides every REPEAT physics steps (0.1 s at dt = 0.02 s), whatever the task's
#: own action_repeat: the teacher's rate only matters when the learner's is slower.
REPEAT = 5
SMALL = {"teacher": "VelocityAlignment", "samples": 600, "dagger_rounds": 1, "epochs": 30,
         "batch_size": 200, "learning_rate": 3e-3, "log_std": -2.0}


def _model(task, action_repeat=None):
    repeat = task.action_repeat if action_repeat is None else action_repeat
    venv = SharedVecEnv(task.config, 2, seed=0, action_repeat=repeat)
    return PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
               policy_kwargs={"net_arch": [32]})


def _teacher(task):
    return make_policy("VelocityAlignment", "guardians", task.config).bind(task.config)


def _gap(model, teacher, obs):
    """Mean squared distance of the policy's mean action from the teacher's."""
    with torch.no_grad():
        mean = model.policy.get_distribution(torch.as_tensor(obs)).mode().numpy()
    return float(np.mean((np.clip(mean, -1, 1) - teacher.reset(0)(obs)) ** 2))


# --------------------------------------------------------------------------------- settings
def test_settings_fill_their_defaults_and_refuse_bad_ones():
    assert check_warm_start(None, "ppo") is None
    full = check_warm_start({"teacher": "Orbiting"}, "ppo")
    assert full == {**WARM_START_DEFAULTS, "teacher": "Orbiting"}
    for bad, match in (({"teacher": "Orbiting", "round": 2}, r"\['round'\]"),
                       ({}, "warm_start.teacher=None"),
                       ({"teacher": "Orbiting", "samples": 0}, "warm_start.samples=0"),
                       ({"teacher": "Orbiting", "epochs": 1.5}, "warm_start.epochs=1.5"),
                       ({"teacher": "Orbiting", "learning_rate": -1}, "learning_rate=-1"),
                       ({"teacher": "Orbiting", "log_std": float("nan")}, "log_std=nan"),
                       ("Orbiting", "must be a mapping")):
        with pytest.raises(ValueError, match=match):
            check_warm_start(bad, "ppo")
    with pytest.raises(ValueError, match="PPO, not 'sac'"):
        check_warm_start({"teacher": "Orbiting"}, "sac")
    both = check_warm_start({"teacher": {"guardians": "Circling", "intruders": "BreakAway"}},
                            "ppo")
    assert teacher_spec(both, "intruders") == "BreakAway"
    assert teacher_spec(full, "guardians") == "Orbiting"
    with pytest.raises(ValueError, match="no teacher for team 'pursuer'"):
        teacher_spec(both, "pursuer")
    with pytest.raises(ValueError, match="mapping of team names"):
        check_warm_start({"teacher": {"guardians": 3}}, "ppo")


# ------------------------------------------------------------------------ behaviour cloning
def test_cloning_brings_the_policy_to_the_teacher_and_sets_the_noise():
    task = short(TASK)
    model, teacher = _model(task), _teacher(task)
    obs = SharedVecEnv(task.config, 4, seed=123, action_repeat=task.action_repeat).reset()
    before = _gap(model, teacher, obs)
    report = behaviour_clone(model, teacher, check_warm_start(SMALL, "ppo"), seed=0)
    after = _gap(model, teacher, obs)
    assert after < 0.5 * before, (before, after)
    assert [r["pairs"] for r in report["rounds"]] == [600, 1200]  # DAgger aggregates
    assert report["rounds"][0]["student_mse"] is None
    assert report["rounds"][1]["student_mse"] >= 0
    assert torch.allclose(model.policy.log_std, torch.full_like(model.policy.log_std, -2.0))


def test_the_same_seed_clones_the_same_policy():
    task = short(TASK)
    settings = check_warm_start({**SMALL, "epochs": 2}, "ppo")
    params = []
    for _ in range(2):
        model = _model(task)
        behaviour_clone(model, _teacher(task), settings, seed=5)
        params.append(torch.cat([p.detach().flatten() for p in model.policy.parameters()]))
    assert torch.equal(params[0], params[1])


# ------------------------------------------------------------------------- critic warm-up
def test_the_critic_warm_up_changes_only_the_value_function():
    task = short(TASK)
    model = _model(task)
    policy = model.policy
    actor = actor_parameters(policy)
    value = [p for p in policy.parameters() if all(p is not a for a in actor)]
    assert value and any(p is policy.log_std for p in actor)
    assert all(any(p is v for v in value) for p in policy.value_net.parameters())
    before_actor = [p.detach().clone() for p in actor]
    before_value = [p.detach().clone() for p in value]
    model.learn(128, callback=FrozenActor(until=10_000))
    assert all(torch.equal(a, b) for a, b in zip(actor, before_actor, strict=True))
    assert any(not torch.equal(v, b) for v, b in zip(value, before_value, strict=True))
    assert all(p.requires_grad for p in policy.parameters())  # thawed at the end


def test_the_actor_learns_again_after_the_warm_up():
    task = short(TASK)
    model = _model(task)
    actor = actor_parameters(model.policy)
    before = [p.detach().clone() for p in actor]
    model.learn(256, callback=FrozenActor(until=64))  # frozen for the first of 4 rollouts
    assert any(not torch.equal(a, b) for a, b in zip(actor, before, strict=True))


# ---------------------------------------------------------------------------- kickstarting
def test_the_kickstart_weight_fades_linearly_to_zero():
    kick = Kickstart(None, check_warm_start({**SMALL, "kickstart_timesteps": 1000}, "ppo"), 0)
    assert [kick.weight(t) for t in (0, 250, 1000, 5000)] == [1.0, 0.75, 0.0, 0.0]
    off = Kickstart(None, check_warm_start(SMALL, "ppo"), 0)
    assert off.weight(0) == 0.0


def test_kickstarting_pulls_the_policy_to_the_teacher_between_ppo_updates():
    """PPO itself barely moves (learning rate 1e-12): what brings the policy to the teacher is
    the cloning loss on the rollouts; during the critic warm-up it waits."""
    task = short(TASK)
    obs = SharedVecEnv(task.config, 4, seed=123, action_repeat=task.action_repeat).reset()
    settings = check_warm_start({**SMALL, "kickstart_timesteps": 10_000, "kickstart_epochs": 20},
                                "ppo")
    model = _model(task, REPEAT)  # 32 decisions cover 160 physics steps of varied states
    model.learning_rate = 1e-12
    model._setup_lr_schedule()
    before = _gap(model, _teacher(task), obs)
    model.learn(256, callback=[FrozenActor(until=64), Kickstart(_teacher(task), settings, 0)])
    after = _gap(model, _teacher(task), obs)
    alone = _model(task, REPEAT)
    alone.learning_rate = 1e-12
    alone._setup_lr_schedule()
    alone.learn(256)
    assert after < 0.7 * before and _gap(alone, _teacher(task), obs) > 0.95 * before


# ---------------------------------------------------------------------------- mozzie-train
def test_a_warm_started_run_records_the_clone_and_validates_it_first(tmp_path):
    hp = {"warm_start": {**SMALL, "critic_timesteps": 128}}
    result = quick(short(TASK), run_dir=tmp_path / "run", hyperparams=hp)
    meta = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    assert meta["hyperparams"]["warm_start"]["teacher"] == "VelocityAlignment"
    assert meta["hyperparams"]["warm_start"]["critic_timesteps"] == 128
    assert [r["round"] for r in meta["warm_start"]["rounds"]] == [0, 1]
    curve = json.loads((result.run_dir / "evaluations.json").read_text(encoding="utf-8"))
    assert [r["timesteps"] for r in curve["evaluations"]][:1] == [0]  # the clone, before PPO
    assert result.num_timesteps >= 256


def test_a_pursuer_clones_a_pursuit_law(tmp_path):
    hp = {"warm_start": {**SMALL, "teacher": "SlidingMode"}}
    result = quick(short("pursuit-intercept"), run_dir=tmp_path / "run", hyperparams=hp)
    meta = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    rounds = meta["warm_start"]["rounds"]
    assert rounds[-1]["fit_mse"] < 0.1 and rounds[-1]["pairs"] == 1200


@pytest.mark.filterwarnings("ignore:PolicyPool.*not balanced")
def test_the_game_clones_each_team_from_its_own_teacher(tmp_path):
    from mozzie_train.game import train_game
    from tests.test_train_game import SHORT_GAME, TINY

    teachers = {"guardians": "Circling", "intruders": "BreakAway"}
    hp = {**TINY, "warm_start": {**SMALL, "teacher": teachers, "dagger_rounds": 0}}
    train_game(SHORT_GAME, "ppo", rounds=1, timesteps=64, run_dir=tmp_path / "game",
               hyperparams=hp, tensorboard=False, episodes=2)
    for team in teachers:
        meta = json.loads((tmp_path / "game" / f"round0_{team}" / "run.json").read_text(
            encoding="utf-8"))
        assert meta["warm_start"]["rounds"][0]["pairs"] == 600


def test_a_warm_start_is_refused_for_off_policy_algorithms_and_unknown_teachers(tmp_path):
    with pytest.raises(ValueError, match="PPO, not 'sac'"):
        quick(short(TASK), "sac", run_dir=tmp_path / "a",
              hyperparams={"warm_start": {"teacher": "VelocityAlignment"}})
    with pytest.raises(ValueError, match="Teleport"):
        quick(short(TASK), run_dir=tmp_path / "b",
              hyperparams={"warm_start": {"teacher": "Teleport"}})
    assert not (tmp_path / "b").exists()  # refused before the run directory is made


# ---------------------------------------------------------- teachers at their own rate
#: A teacher whose labels read its memory: the alert bit stops align_time (advanced by dt a
#: physics step) after 0.2 s of aligning, so a teacher stepped once per decision times out late.
RELAYING = "VelocityAlignment:relay_timeout=0.2"
ENVS, SEED, DECISIONS = 2, 3, 45


def _small():
    """Three guardians with the alert channel, episodes of 120-160 physics steps (seed 3)."""
    return GuardiansConfig(n_guardians=3, k_neighbors=3, alert=True, control="strategy",
                           intruder_speed=3.0, warmup=2.0, arrival_spread=0.5,
                           intruder_distance=3.0)


def _relaying(config):
    return make_policy(RELAYING, "guardians", config).bind(config).reset(7)


def _own_rollout(config, teacher, k, decisions, behaviour=None):
    """The teacher stepped at every physics step (``action_repeat=1``), its memory restarted per
    environment at each episode, and its actions applied (or ``behaviour``'s constant actions).
    Returns its actions and the observations at each environment's decisions (every k-th step
    of each episode), (decisions, ENVS, N, ·) each, and the episodes' lengths per environment."""
    env = SharedVecEnv(config, ENVS, seed=SEED, action_repeat=1)
    n = env.agents_per_env
    obs, started, age = env.reset(), np.ones(ENVS, bool), np.zeros(ENVS, int)
    labels, seen = [[] for _ in range(ENVS)], [[] for _ in range(ENVS)]
    lengths = [[] for _ in range(ENVS)]
    while min(map(len, labels)) < decisions:
        teacher.reset_rows(np.repeat(started, n))
        action = np.asarray(teacher(obs), np.float32)
        for b in np.flatnonzero(age % k == 0):
            labels[b].append(action[b * n:(b + 1) * n])
            seen[b].append(obs[b * n:(b + 1) * n])
        obs, _, _, infos = env.step(action if behaviour is None else behaviour(obs))
        age += 1
        # The rows done because their environment ended carry its metrics.
        started = np.array([any("metrics" in infos[b * n + i] for i in range(n))
                            for b in range(ENVS)])
        for b in np.flatnonzero(started):
            lengths[b].append(int(age[b]))
        age[started] = 0
    return (np.stack([x[:decisions] for x in labels], axis=1),
            np.stack([x[:decisions] for x in seen], axis=1), lengths)


def _cloned(config, teacher, k, decisions, student=None):
    """``collect`` in the learner's environment (``action_repeat=k``), as behaviour cloning
    runs it: labels and observations (decisions, ENVS, N, ·)."""
    env = SharedVecEnv(config, ENVS, seed=SEED, action_repeat=k)
    with TeacherTrack(teacher, env) as track:
        obs = env.reset()
        seen, labels, _ = collect(env, track, student, obs, decisions * env.num_envs)
    assert env.physics_hook is None  # detached on leaving
    shape = (decisions, ENVS, env.agents_per_env, -1)
    return labels.reshape(shape), seen.reshape(shape)


def test_cloned_labels_are_the_teachers_own_rollout_across_episodes():
    config, k = _small(), REPEAT
    own, own_obs, lengths = _own_rollout(config, _relaying(config), k, DECISIONS)
    # Each environment's first episode ends inside the window, one of them between decisions.
    assert all(ls and -(-ls[0] // k) < DECISIONS for ls in lengths), lengths
    assert any(length % k for ls in lengths for length in ls), lengths
    assert set(np.unique(own[..., 2])) == {-1.0, 1.0}  # the alert bits, read from the memory
    labels, seen = _cloned(config, _relaying(config), k, DECISIONS)
    np.testing.assert_array_equal(seen, own_obs)  # the states of the teacher's own rollout
    np.testing.assert_array_equal(labels, own)
    # A teacher that sees only the decisions (its memory a step behind per call) labels others.
    late = _relaying(config)
    starts = np.zeros((DECISIONS, ENVS), bool)
    for b, ls in enumerate(lengths):
        first = np.cumsum([0] + [-(-x // k) for x in ls])  # each episode's first decision
        starts[first[first < DECISIONS], b] = True
    flat = own_obs.reshape(DECISIONS, -1, own_obs.shape[-1])
    stale = []
    for t in range(DECISIONS):
        late.reset_rows(np.repeat(starts[t], config.n_guardians))
        stale.append(late(flat[t]))
    assert not np.array_equal(np.stack(stale).reshape(own.shape), own)


def test_dagger_labels_are_the_teachers_at_every_physics_step_of_the_students_states():
    config, k = _small(), REPEAT
    still = lambda obs: np.zeros((len(obs), 3), np.float32)  # noqa: E731 (a held student)
    own, own_obs, lengths = _own_rollout(config, _relaying(config), k, DECISIONS, still)
    assert any(length % k for ls in lengths for length in ls), lengths  # ends between decisions
    assert set(np.unique(own[..., 2])) == {-1.0, 1.0}
    labels, seen = _cloned(config, _relaying(config), k, DECISIONS, still)
    np.testing.assert_array_equal(seen, own_obs)
    np.testing.assert_array_equal(labels, own)


def test_reset_rows_restarts_the_memory_of_those_rows_only():
    config = _small()
    rng = np.random.default_rng(0)
    first, later = (rng.normal(size=(4, 4 + 7 * 3)) for _ in range(2))
    first[..., 4:], later[..., 4:] = 0.0, 0.0  # no neighbours in sight
    mask = np.array([True, False, True, False])
    static = Static().bind(config).reset(0)
    static(first)
    static.reset_rows(mask)
    static(later)
    home = static._memory["home"]
    np.testing.assert_array_equal(home[mask], later[mask, :2])
    np.testing.assert_array_equal(home[~mask], first[~mask, :2])
    # Every guardian sees an alerted mate, so it aligns and its align_time grows by dt a call.
    k = config.k_neighbors
    slot = np.zeros((4, k, 7))
    slot[:, 0] = [0.5, 0.0, 0.1, 0.0, 1.0, 0.0, 1.0]  # rel_pos, rel_vel, alert, intruder, mask
    alerted = np.concatenate([later[:, :4], slot.reshape(4, -1)], axis=-1)
    aligner = VelocityAlignment().bind(config).reset(0)
    for _ in range(3):
        aligner(alerted)
    aligner.reset_rows(mask)
    aligner(alerted)
    dt = config.dt
    np.testing.assert_allclose(aligner._memory["align_time"], np.where(mask, 0.0, 3 * dt))
    observer = DisturbanceObserver(Static()).bind(config).reset(0)
    observer(first)
    observer.reset_rows(mask)
    observer(later)
    np.testing.assert_array_equal(observer.policy._memory["home"][mask], later[mask, :2])
    np.testing.assert_array_equal(observer.disturbance_estimate[mask], 0.0)
    static.reset_rows(np.ones(4, bool))  # every row: as reset(), the next call starts afresh
    assert static._memory is None
    static(first)
    with pytest.raises(ValueError, match=r"mask shaped \(2,\) must have .* \(4,\)"):
        static.reset_rows(mask[:2])


def test_a_teachers_memory_restarts_with_its_own_environments_episode():
    config = _small()
    env = SharedVecEnv(config, ENVS, seed=0, action_repeat=REPEAT)
    n = env.agents_per_env
    teacher = Static().bind(config).reset(0)
    still = np.zeros((env.num_envs, 3), np.float32)
    with TeacherTrack(teacher, env) as track:
        obs = env.reset()
        env.step(still)
        start = teacher._memory["home"].copy()
        ended = np.zeros(ENVS, bool)
        while not ended.any():
            obs, _, _, infos = env.step(still)
            ended = np.array([any("metrics" in infos[b * n + i] for i in range(n))
                              for b in range(ENVS)])
        assert not ended.all()  # one environment restarts, the other goes on
        env.step(still)  # the teacher's first physics step of the new episode
        assert len(track.labels) > 1
    rows = np.repeat(ended, n)
    home = teacher._memory["home"]
    np.testing.assert_array_equal(home[rows], np.asarray(obs, float)[rows, :2])
    np.testing.assert_array_equal(home[~rows], start[~rows])
    assert not np.array_equal(home[rows], start[rows])


class _Counting:
    """A teacher that counts its calls."""

    def __init__(self, teacher):
        self.teacher, self.calls = teacher, 0

    def reset(self, seed=None):
        self.teacher.reset(seed)
        return self

    def reset_rows(self, mask):
        self.teacher.reset_rows(mask)

    def __call__(self, obs):
        self.calls += 1
        return self.teacher(obs)


def test_kickstarting_steps_the_teacher_at_every_physics_step_until_it_fades():
    task = short(TASK)
    model = _model(task, REPEAT)  # 2 environments x 10 guardians, 32 decisions a rollout
    rows = model.get_env().num_envs
    settings = check_warm_start({**SMALL, "kickstart_timesteps": 2 * 32 * rows - 1}, "ppo")
    teacher = _Counting(_teacher(task))
    model.learn(3 * 32 * rows, callback=Kickstart(teacher, settings, 0))
    # The second rollout ends faded out: the third is played without the teacher.
    assert teacher.calls == 2 * 32 * REPEAT
    assert model.get_env().physics_hook is None


def test_the_physics_hook_and_the_track_refuse_what_they_cannot_use():
    config = _small()
    env = SharedVecEnv(config, 1, seed=0, action_repeat=REPEAT)
    env.physics_hook = lambda obs, started, inner: np.zeros((1, 2, 3))
    env.reset()
    with pytest.raises(ValueError, match=r"physics hook returned actions shaped \(1, 2, 3\)"):
        env.step(np.zeros((3, 3), np.float32))
    track = TeacherTrack(_relaying(config), env)
    with pytest.raises(ValueError, match="already hooked"):
        track.attach()
    with pytest.raises(ValueError, match="not one"):
        TeacherTrack(_relaying(config), object())


def test_labels_are_the_teachers_actions_clipped_as_the_environment_clips_them():
    """A planner far from its plan commands far beyond the action range; its label is what the
    environment would apply (clipped), not a 10³ that would swamp the least squares."""
    config = _small()
    env = SharedVecEnv(config, 2, seed=0, action_repeat=1)

    def wild(obs):
        out = np.zeros((len(obs), env.action_space.shape[0]), np.float32)
        out[:, 0], out[:, 1] = 1e3, -0.25
        return out

    with TeacherTrack(wild, env) as track:
        env.reset()
        env.step(np.zeros((env.num_envs, env.action_space.shape[0]), np.float32))
        labels = track.take(1)
    assert np.all(labels[..., 0] == env.action_space.high[0])
    assert np.all(labels[..., 1] == -0.25)


def test_the_planner_teacher_is_the_sides_reference_replanning_every_step(tmp_path):
    """``teacher: planner`` names the side's planner: the Planner on the task's tuned formation
    replanning at each step (guardians), the Replanner (pursuit); a side without one refuses."""
    from mozzie_envs.tasks import get_task
    from mozzie_eval.ceiling import planner_specs, planner_teacher

    task = get_task("guardians-gamma0.5")
    assert planner_teacher(task, "guardians") == (planner_specs(task, "guardians")[0]
                                                  + f",replan_interval={task.config.dt:g}")
    assert planner_teacher(get_task("pursuit-noisy"), "pursuer") == "Replanner"
    with pytest.raises(ValueError, match="no planner for team 'males'"):
        planner_teacher(get_task("mating-swarm"), "males")
    hp = {"warm_start": {"teacher": "planner", "samples": 64, "dagger_rounds": 1, "epochs": 1}}
    result = quick(short("pursuit-intercept"), run_dir=tmp_path / "run", hyperparams=hp)
    recorded = json.loads((result.run_dir / "run.json").read_text(encoding="utf-8"))
    assert recorded["warm_start"]["teacher"] == "planner"
    assert recorded["warm_start"]["teacher_spec"] == "Replanner"
    assert len(recorded["warm_start"]["rounds"]) == 2
