# Guardians at Γ = 0.5 (full control) taught by the Planner (baselines/guardians/planner.py) on
# the task's tuned formation, aiming at half its level (margin 0.5: the student's small errors
# stay inside the capture's ellipse) and replanning at every step (a feedback law, so that it
# labels the states the student reaches). DAgger: the Planner's own 400k decisions, then 3
# rounds of the student's, 10 passes per round; the IntruderSlot encoder hands the intruder's
# slot to the policy exactly (a flat MLP must find it among the slots: its clone captured 0.23
# against 0.44 at the validation). One PPO rollout after; the validation keeps the best.
#   mozzie-train --task guardians-gamma0.5 --seed S --hyperparams train/hyperparams/planner/guardians-gamma0.5.yml
# ~20 min per seed on one core of this machine, almost all of it the cloning's least squares.
n_timesteps: 10240
# The PPO step as these seeds ran it: 8 envs (a DAgger round spans whole episodes), 128 steps,
# 1024-row minibatches, 10 passes.
n_envs: 8
n_steps: 128
batch_size: 1024
n_epochs: 10
eval_episodes: 100
policy_kwargs: {net_arch: [256, 256], activation_fn: relu, features_extractor_class: IntruderSlot}
warm_start:
  teacher: "Planner:r_min=0.08324,v_max=2.314,c=2.346,b=10.24,replan_interval=0.02,margin=0.5"
  samples: 400000
  dagger_rounds: 3
  epochs: 10
