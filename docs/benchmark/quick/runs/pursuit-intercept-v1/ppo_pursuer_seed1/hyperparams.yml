n_timesteps: 250000
n_envs: 16
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -2.0
normalize_reward: true
learning_rate: 0.0003
n_steps: 128
batch_size: 256
n_epochs: 10
gamma: 0.999
gae_lambda: 0.99
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 25000
eval_episodes: 50
checkpoint_freq: 50000
