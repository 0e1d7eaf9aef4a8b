n_timesteps: 3000000
n_envs: 64
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 256
  - 256
  activation_fn: tanh
  log_std_init: -1.6
normalize_reward: true
learning_rate: 0.0001
n_steps: 32
batch_size: 4096
n_epochs: 4
gamma: 0.999
gae_lambda: 0.98
clip_range: 0.1
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 1000000
eval_episodes: 60
checkpoint_freq: 1000000
train_config:
  intruder_credit: own
residual:
  base:
    guardians: planner
    intruders: BreakAway:cruise=1
  scale: 0.3
  critic_timesteps: 0
