# pursuit-noisy: PPO learns a correction of at most 0.2 (of the command limit) on top of the
# Replanner, which filters its noisy measurements (mozzie_train.residual; the pursuer's planner
# of mozzie-ceiling). The action head starts at 0, so the validation at timestep 0 is the
# Replanner alone (kept on the curve, never best_model.zip).
#   mozzie-train --task pursuit-noisy --seed S --hyperparams train/hyperparams/residual/pursuit-noisy.yml
# The validation falls from the Replanner's 9.23 as PPO trains, to 8.56-8.97 in 1M timesteps:
# at learning rate 1e-4 with 10 passes and at 1e-5 with 4 (gamma 0.995), and at 3e-5 with 4
# and gamma 0.9995 (kept here, so that the +10 of a capture 2-3 s away is not discounted to a
# third): the correction drifts from the base, and best_model.zip is an early checkpoint.
# Seeds 0-2 on the 500 test episodes: 9.038, 9.107, 9.095, IQM 9.080 [9.038, 9.107], each lower
# bound above tuned BioInspired's 8.862, against the Replanner alone 9.213 (IQM - base -0.133);
# T_cap 2.57-2.70 s and energy 2.3-3.0 against BioInspired's 2.95 s and 3.55. ~5 min per seed.
n_timesteps: 1000000
gamma: 0.9995
gae_lambda: 0.98
learning_rate: 3.0e-5
n_epochs: 4
clip_range: 0.1
eval_freq: 250000
eval_episodes: 100
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.6}
residual: {base: planner, scale: 0.2}
