n_timesteps: 2000000
n_envs: 64
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -1.0
normalize_reward: true
learning_rate: 0.0001
n_steps: 64
batch_size: 1024
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 250000
eval_episodes: 100
checkpoint_freq: 500000
warm_start:
  teacher: Chapter3Male
  samples: 200000
  dagger_rounds: 2
  epochs: 4
  batch_size: 4096
  learning_rate: 0.001
  log_std: -1.5
  critic_timesteps: 0
  kickstart_timesteps: 0
  kickstart_epochs: 1
