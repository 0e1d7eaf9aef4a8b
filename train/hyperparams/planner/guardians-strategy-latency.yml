# Guardians under the 0.17 s latency in the strategy track (the pursuit law's commands go
# through the latency too) taught by the Planner on the task's tuned formation, with the
# commands in flight read by the IntruderSlot encoder, as guardians-latency.yml.
#   mozzie-train --task guardians-strategy-latency --seed S --hyperparams train/hyperparams/planner/guardians-strategy-latency.yml
n_timesteps: 10240
# 8 envs (a DAgger round spans whole episodes), the PPO step as guardians-gamma0.5.yml's.
n_envs: 8
n_steps: 128
batch_size: 1024
n_epochs: 10
eval_episodes: 100
policy_kwargs: {net_arch: [256, 256], activation_fn: relu, features_extractor_class: IntruderSlot,
                features_extractor_kwargs: {in_flight: 17}}
warm_start:
  teacher: "Planner:r_min=0.03267,v_max=1.163,c=2.062,b=3.373,replan_interval=0.01,margin=0.5"
  samples: 200000
  dagger_rounds: 3
  epochs: 10
