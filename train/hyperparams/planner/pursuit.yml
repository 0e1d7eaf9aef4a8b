# Pursuers taught by the model-based Replanner (baselines/pursuit_planner.py), not by a tuned
# law: DAgger (the Replanner's own 200k decisions, then 4 rounds of the student's, each pair
# labelled by the Replanner, which replans every step and so labels any state), 20 passes over
# the aggregated pairs per round, then one PPO rollout; the validation keeps the best
# (best_model.zip). A flat mapping over the task's entry of ppo.yml:
#   mozzie-train --task pursuit-intercept --seed S --hyperparams train/hyperparams/planner/pursuit.yml
# ~10 min per seed on one core of this machine, almost all of it the cloning's least squares.
# On pursuit-noisy the Replanner estimates the state with a filter over its noisy measurements
# (LosFilter); a student without memory cannot copy that: seed 0 validated at 6.40 [5.45, 7.34]
# there, against the Replanner's 9.21 and the tuned BioInspired law's 8.86 (a student needs the
# filter's memory: frame stacking or a recurrent policy).
n_timesteps: 2048
policy_kwargs: {net_arch: [256, 256]}
eval_episodes: 100
warm_start: {teacher: Replanner, samples: 200000, dagger_rounds: 4, epochs: 20}
