# pursuit-noisy: PPO learns a correction of at most 0.2 (of the command limit) on top of the
# Replanner, which filters its noisy measurements (mozzie_train.residual; the pursuer's planner
# of mozzie-ceiling). The action head starts at 0, so the validation at timestep 0 is the
# Replanner alone (kept on the curve, never best_model.zip).
#   mozzie-train --task pursuit-noisy --seed S --hyperparams train/hyperparams/residual/pursuit-noisy.yml
# Adam moves every weight by about the learning rate per step even where the gradient is noise:
# at 1e-4 and 10 passes per rollout (80 steps) the correction drifted from the Replanner's 9.23
# to 8.6 in 1M timesteps (validation) with nothing learned; 1e-5 and 4 passes keep the drift
# 25 times smaller.
n_timesteps: 1000000
learning_rate: 1.0e-5
n_epochs: 4
clip_range: 0.1
eval_freq: 250000
eval_episodes: 100
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.6}
residual: {base: planner, scale: 0.2}
