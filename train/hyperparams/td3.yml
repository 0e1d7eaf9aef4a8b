# TD3 hyperparameters for the tasks of mozzie_envs.tasks, read by `mozzie-train`
# (in the manner of rl-baselines3-zoo). A task's entry (its unversioned name) is merged over
# `default`; nested mappings such as policy_kwargs are merged key by key. See ppo.yml for the
# keys mozzie_train.sb3 consumes itself and sac.yml for timesteps and the replay buffer; the rest are
# keyword arguments of stable_baselines3.TD3.
# TD3's policy is deterministic, so it explores with `noise_std`: Gaussian noise N(0, s^2) on
# each (normalised, [-1, 1]) action component.
# The budgets are modest starting points, not tuned results.

default:
  n_timesteps: 100000
  n_envs: 4
  policy: MlpPolicy
  policy_kwargs: {net_arch: [256, 256], activation_fn: relu}
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  noise_std: 0.1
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
  n_envs: 2                 # 20 rows
  gradient_steps: 2
  learning_starts: 20000
  gamma: 0.995
  noise_std: 0.2            # a pursuit needs full-scale accelerations to be tried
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
