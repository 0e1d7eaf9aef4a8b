n_timesteps: 2048
n_envs: 16
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 256
  - 256
  activation_fn: tanh
  log_std_init: -1.0
normalize_reward: true
learning_rate: 0.0003
n_steps: 128
batch_size: 256
n_epochs: 10
gamma: 0.995
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 25000
eval_episodes: 100
checkpoint_freq: 50000
warm_start:
  teacher: Replanner
  samples: 200000
  dagger_rounds: 4
  epochs: 20
  batch_size: 4096
  learning_rate: 0.001
  log_std: -1.5
  critic_timesteps: 0
  kickstart_timesteps: 0
  kickstart_epochs: 1
