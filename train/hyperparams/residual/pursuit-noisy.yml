# pursuit-noisy: PPO learns a correction of at most 0.2 (of the command limit) on top of the
# Replanner, which filters its noisy measurements (mozzie_train.residual; the pursuer's planner
# of mozzie-ceiling). The action head starts at 0, so the validation at timestep 0 is the
# Replanner alone (kept on the curve, never best_model.zip).
#   mozzie-train --task pursuit-noisy --seed S --hyperparams train/hyperparams/residual/pursuit-noisy.yml
n_timesteps: 1000000
learning_rate: 1.0e-4
clip_range: 0.1
eval_freq: 250000
eval_episodes: 100
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.6}
residual: {base: planner, scale: 0.2}
