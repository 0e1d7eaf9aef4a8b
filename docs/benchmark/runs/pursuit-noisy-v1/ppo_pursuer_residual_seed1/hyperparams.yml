n_timesteps: 1000000
n_envs: 16
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -1.6
normalize_reward: true
learning_rate: 3.0e-05
n_steps: 128
batch_size: 256
n_epochs: 4
gamma: 0.9995
gae_lambda: 0.98
clip_range: 0.1
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 250000
eval_episodes: 100
checkpoint_freq: 50000
residual:
  base: planner
  scale: 0.2
  critic_timesteps: 0
