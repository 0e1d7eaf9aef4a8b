# guardians-latency: PPO learns a correction of at most 0.3 (of ū_P) on top of the
# Planner replanning at every step on the task's tuned formation (mozzie_train.residual; the
# side's planner of mozzie-ceiling), as guardians-gamma0.5.yml. The action head starts at 0,
# so the validation at timestep 0 is the Planner alone (kept on the curve, never best_model.zip).
#   mozzie-train --task guardians-latency --seed S --hyperparams train/hyperparams/residual/guardians-latency.yml
# A small, clipped step (learning rate 1e-4, clip 0.1) and exploration of 0.3·e^-1.6 ≈ 0.06 of
# ū_P, which the Planner tolerates (P_cap 0.78 with Gaussian action noise of 0.05, 0.66 with
# 0.15, on 200 validation episodes).
# 2M timesteps, ~12 min per seed on one core (dt = 0.01 s, the Planner replanning every step;
# a validation of 200 episodes ~90 s). Seeds 0-2: every validation 1.000, as the Planner alone.
n_timesteps: 2000000
n_envs: 64
n_steps: 32
batch_size: 4096
n_epochs: 4
learning_rate: 1.0e-4
clip_range: 0.1
eval_freq: 500000
eval_episodes: 200
checkpoint_freq: 500000
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -1.6}
residual: {base: planner, scale: 0.3}
