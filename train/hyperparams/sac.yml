# SAC hyperparameters for the tasks of mozzie_envs.tasks, read by `mozzie-train`
# (in the manner of rl-baselines3-zoo). A task's entry (its unversioned name) is merged over
# `default`; nested mappings such as policy_kwargs are merged key by key. See ppo.yml for the
# keys mozzie_train.sb3 consumes itself; the rest are keyword arguments of stable_baselines3.SAC.
# `noise_std: s` adds Gaussian exploration noise N(0, s^2) on each action component.
#
# Timesteps count SB3 rows (n_envs x agents per env); train_freq counts vector steps, so one
# step of R rows stores R transitions and makes gradient_steps updates. The replay buffer holds
# buffer_size transitions (a guardian transition is ~2 x 74 floats: 300k of them ~ 0.2 GB,
# pickled into replay_buffer.pkl at every checkpoint).
# The budgets are modest starting points, not tuned results.

default:
  n_timesteps: 100000
  n_envs: 4                 # pursuit: 4 rows; 1 update per 4 transitions
  policy: MlpPolicy
  policy_kwargs: {net_arch: [256, 256], activation_fn: relu}
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  eval_freq: 10000
  eval_episodes: 50
  checkpoint_freq: 25000

# Pursuit: dt = 0.01 s, <= 1000 steps; see ppo.yml for gamma.
pursuit-intercept: &intercept
  gamma: 0.995
pursuit-noisy: *intercept
pursuit-tracking:
  gamma: 0.99

# Guardians: dt = 0.02 s, ~1270-step episodes, 10 guardians per env, sparse capture reward.
guardians-gamma0.9: &guardians
  n_timesteps: 500000
  n_envs: 2                 # 2 envs x 10 guardians = 20 rows
  gradient_steps: 2         # 2 updates per 20 transitions
  learning_starts: 20000    # ~1 episode per env of random flight first
  gamma: 0.995
  eval_freq: 50000
  eval_episodes: 100
  checkpoint_freq: 50000
guardians-gamma0.5: *guardians
guardians-latency: *guardians
guardians-strategy-gamma0.9: *guardians
guardians-strategy-gamma0.5: *guardians
guardians-strategy-latency: *guardians
guardians-vs-intruders:
  <<: *guardians
  eval_episodes: 30
