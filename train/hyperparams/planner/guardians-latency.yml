# Guardians under the 0.17 s actuation latency (full control) taught by the Planner on the
# task's tuned formation, as train/hyperparams/planner/guardians-gamma0.5.yml, with the commands
# in flight read by the IntruderSlot encoder (in_flight: the task's 17 in_flight_steps) and
# 200k decisions per DAgger round. Seed 0: 0.901 [0.881, 0.918] on the 1,000 test episodes
# (tuned Orbiting 0.699, the Planner 1.000); ~10 min on one core beside another job.
#   mozzie-train --task guardians-latency --seed S --hyperparams train/hyperparams/planner/guardians-latency.yml
n_timesteps: 10240
# The PPO step as these seeds ran it: 8 envs (a DAgger round spans whole episodes), 128 steps,
# 1024-row minibatches, 10 passes.
n_envs: 8
n_steps: 128
batch_size: 1024
n_epochs: 10
eval_episodes: 100
policy_kwargs: {net_arch: [256, 256], activation_fn: relu, features_extractor_class: IntruderSlot,
                features_extractor_kwargs: {in_flight: 17}}
warm_start:
  teacher: "Planner:r_min=0.1439,v_max=0.7794,c=2.199,b=10.61,replan_interval=0.01,margin=0.5"
  samples: 200000
  dagger_rounds: 3
  epochs: 10
