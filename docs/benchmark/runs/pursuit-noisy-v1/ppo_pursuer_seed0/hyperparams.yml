n_timesteps: 2000000
n_envs: 256
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -1.0
normalize_reward: true
learning_rate: 3.0e-05
n_steps: 128
batch_size: 4096
n_epochs: 10
gamma: 0.9995
gae_lambda: 0.98
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 200000
eval_episodes: 200
checkpoint_freq: 50000
warm_start:
  teacher: BioInspired:v_cl=-0.9472,kappa=28.14,n_r_prime=0.9712,n_theta_prime=0.7716
  samples: 200000
  dagger_rounds: 4
  epochs: 4
  batch_size: 4096
  learning_rate: 0.001
  log_std: -3.0
  critic_timesteps: 200000
  kickstart_timesteps: 0
  kickstart_epochs: 1
