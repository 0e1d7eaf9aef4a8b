n_timesteps: 10240
n_envs: 8
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 256
  - 256
  activation_fn: relu
  log_std_init: -1.0
  features_extractor_class: IntruderSlot
normalize_reward: true
learning_rate: 0.0003
n_steps: 128
batch_size: 1024
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 1000000
eval_episodes: 100
checkpoint_freq: 1000000
warm_start:
  teacher: Planner:r_min=0.08324,v_max=2.314,c=2.346,b=10.24,replan_interval=0.02,margin=0.5
  samples: 400000
  dagger_rounds: 3
  epochs: 10
  batch_size: 4096
  learning_rate: 0.001
  log_std: -1.5
  critic_timesteps: 0
  kickstart_timesteps: 0
  kickstart_epochs: 1
