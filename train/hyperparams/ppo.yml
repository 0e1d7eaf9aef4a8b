# PPO hyperparameters for the tasks of mozzie_envs.tasks, read by `mozzie-train`
# (in the manner of rl-baselines3-zoo). A task's entry (its unversioned name) is merged over
# `default`; nested mappings such as policy_kwargs are merged key by key.
#
# Keys mozzie_train.sb3 consumes itself (the rest are keyword arguments of stable_baselines3.PPO):
#   n_timesteps      training budget, in SB3 timesteps (see below)
#   n_envs           batch environments of SharedVecEnv; SB3 rows = n_envs x agents per env
#   policy           SB3 policy class name
#   policy_kwargs    e.g. {net_arch: [64, 64], activation_fn: tanh}; activation names:
#                    tanh, relu, elu, leaky_relu, gelu, silu (or a torch.nn class name)
#   eval_freq        validation every this many timesteps (0: only at the end)
#   eval_episodes    validation episodes per evaluation (default: the task's quick_episodes)
#   checkpoint_freq  checkpoint every this many timesteps (0: only at the end)
#   normalize_reward scale rewards by the running SD of the return (VecNormalize, observations
#                    untouched; its statistics are checkpointed as vecnormalize.pkl)
#   warm_start       behaviour cloning (DAgger) from a scripted teacher before PPO, e.g.
#                    {teacher: VelocityAlignment, samples: 200000, dagger_rounds: 4,
#                     critic_timesteps: 204800}; keys and defaults: mozzie_train.warm_start
#   residual         learn a correction on top of a scripted base instead of a whole policy,
#                    e.g. {base: planner, scale: 0.3} (mozzie_train.residual; recipes in
#                    train/hyperparams/residual/); not with warm_start
#   train_config     configuration fields changed in the training environments only, e.g.
#                    {certificate_shaping: 0.0} (validation and tests play the task)
# learning_rate and clip_range may be `lin_<value>`: linear decay from <value> to 0.
#
# Timesteps count SB3 rows: one step of a guardian task with n_envs = 8 is 8 x 10 guardians =
# 80 timesteps. One PPO rollout is n_steps x rows timesteps; batch_size is in rows too.
# The budgets are modest starting points (a CPU core does them in tens of minutes to hours),
# not tuned results.

default:
  n_timesteps: 300000       # pursuit: >= 300 episodes of <= 1000 steps
  n_envs: 16                # pursuit: 1 agent per env -> 16 rows
  policy: MlpPolicy
  # log_std_init -1: exploration noise of 0.37 (3.7 m/s² of the 10 m/s² command range) rather
  # than 1, which flings the pursuer away before it has learnt anything.
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  normalize_reward: true    # the -0.1 r² cost spans orders of magnitude
  learning_rate: 3.0e-4
  n_steps: 128              # 16 rows x 128 = 2048 timesteps per rollout
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  eval_freq: 25000
  eval_episodes: 50         # the pursuit tasks' quick_episodes
  checkpoint_freq: 50000

# Pursuit: dt = 0.01 s, episodes <= 1000 steps (10 s). The +10 capture bonus comes after a
# 1-3 s chase, so the horizon 1/(1 - gamma) is at least 200 steps (2 s) rather than 100.
pursuit-intercept:
  # The quick report's recipe, chosen for the time scales of the task rather than for one
  # seed. At dt = 0.01 s a chase lasts 1-3 s (100-300 steps):
  # - gae_lambda 0.99: GAE's credit horizon 1/(1 - lambda) is 100 steps (1 s); the default
  #   0.95 (0.2 s) leaves the decision to close in without credit for the capture it brings;
  # - gamma 0.999: the metric is the undiscounted return, and at 0.995 the +10 of a capture
  #   3 s ahead is worth 2.2 now, less than the control energy it costs, so loitering near
  #   the target is what the discounted objective prefers;
  # - exploration noise 0.135 (log_std -2: 1.35 m/s² of the 10 m/s² command range): 0.37
  #   flings some seeds' pursuers away after a near miss (returns of -10^3).
  # Measured over 250k timesteps (mozzie-train --task pursuit-intercept --seed S --timesteps
  # 250000 --set ...), seeds failing to intercept (final validation P_cap < 0.9): with noise
  # 0.37, gamma 0.995, lambda 0.95 (the earlier recipe) seed 0 (P_cap 0.00); noise 0.135 alone:
  # seeds 2 and 3 of 0-3; and gamma 0.999: seeds 0 and 3 of 0-5; all three: none of 0-7.
  gamma: 0.999
  gae_lambda: 0.99
  policy_kwargs: {log_std_init: -2.0}
pursuit-noisy:
  gamma: 0.995
  n_timesteps: 1000000      # the 1 m/s² motor and the noise make it slower to learn
# Tracking has no terminal bonus: the dense -r^2 cost makes a 1 s horizon enough.
pursuit-tracking:
  gamma: 0.99

# Guardians: dt = 0.02 s, episodes of ~1270 steps (~25 s), 10 guardians per env sharing one
# policy. The v2 tasks decide at every step (action_repeat 1: one SB3 step is 0.02 s, so
# gamma 0.99 is a 2 s horizon, and the reward's shaping gamma is 0.99 too).
# Sized for the machine: 64 envs x 10 guardians = 640 rows x 32 steps = 20,480 timesteps per
# rollout, 4 passes of 4096-row minibatches (20 gradient steps per rollout). Measured with
# `mozzie-train-speed --task guardians-gamma0.5` (flat MLP, 1 thread, beside another job):
# 61k samples/s, against 17k for the earlier 8 envs x 128 steps, 1024-row minibatches and 10
# passes (100 gradient steps per 10,240 timesteps, 86 % of the time in the updates).
# The DAgger recipes (train/hyperparams/planner/) keep 8 envs: a cloning round of 200k
# decisions must span whole ~1270-step episodes (at 640 rows it ends inside the warm-up).
guardians-gamma0.5: &guardians
  n_timesteps: 20000000     # ~6 min of learning at 61k samples/s
  n_envs: 64
  n_steps: 32
  batch_size: 4096
  n_epochs: 4
  gamma: 0.99
  eval_freq: 1000000
  eval_episodes: 100        # the guardian tasks' quick_episodes
  checkpoint_freq: 1000000
guardians-latency: *guardians
# Γ = 0.9, warm-started from velocity alignment (mozzie_train.warm_start): DAgger (the teacher's
# 200k decisions, then 4 rounds of the student's), a critic warm-up of 20 rollouts, then PPO at
# a lower learning rate (linear decay from 5e-5), with the slot encoder; ~12 min here. The
# validation peaks within 1M timesteps and falls later: the report plays best_model.zip.
guardians-gamma0.9: &warm_guardians
  <<: *guardians
  n_envs: 8                 # the DAgger rounds span whole episodes (above)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  n_timesteps: 2000000
  learning_rate: lin_5.0e-5
  eval_freq: 250000
  policy_kwargs: {features_extractor_class: SlotSet}
  warm_start: {teacher: VelocityAlignment, samples: 200000, dagger_rounds: 4,
               critic_timesteps: 204800}
# The same in the strategy track, where the pursuit is the environment's: the clone starts
# higher (0.95 against 0.27) and a constant 1e-4 holds it; ~11 min here.
guardians-strategy-gamma0.9:
  <<: *warm_guardians
  learning_rate: 1.0e-4
guardians-strategy-gamma0.5: *guardians
guardians-strategy-latency: *guardians

# The payoff game (either team; the intruders have 3 rows per env instead of 10).
guardians-vs-intruders:
  <<: *guardians
  eval_episodes: 30         # the game's quick_episodes

# The mating swarm: one learning male per env (64 rows), deciding every 0.1 s over a 30 s
# episode (300 decisions); +1 when he couples after a 2 s pursuit, so gamma 0.99 (10 s).
# From scratch PPO never coupled in 500k timesteps (p_couple 0): it is warm-started from the
# scripted Chapter 3 male (DAgger, 2 rounds), then fine-tuned at 1e-4; ~7 min here.
mating-swarm:
  n_timesteps: 2000000
  n_envs: 64
  n_steps: 64               # 4096 timesteps per rollout
  batch_size: 1024
  learning_rate: 1.0e-4
  gamma: 0.99
  warm_start: {teacher: Chapter3Male, samples: 200000, dagger_rounds: 2}
  eval_freq: 250000
  eval_episodes: 100        # the task's quick_episodes
  checkpoint_freq: 500000
