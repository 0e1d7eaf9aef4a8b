# Guardians at Γ = 0.9 in the strategy track (the swarming force and the alert bit; the
# environment pursues) taught by the Planner on the task's tuned formation, as
# guardians-gamma0.5.yml (margin 0.5, replanning every step, the IntruderSlot encoder), with
# 200k decisions per DAgger round; one PPO rollout after, the validation keeps the best.
#   mozzie-train --task guardians-strategy-gamma0.9 --seed S --hyperparams train/hyperparams/planner/guardians-strategy-gamma0.9.yml
n_timesteps: 10240
# 8 envs (a DAgger round spans whole episodes), the PPO step as guardians-gamma0.5.yml's.
n_envs: 8
n_steps: 128
batch_size: 1024
n_epochs: 10
eval_episodes: 100
policy_kwargs: {net_arch: [256, 256], activation_fn: relu, features_extractor_class: IntruderSlot}
warm_start:
  teacher: "Planner:r_min=0.09292,v_max=0.5009,c=2.617,b=5.471,replan_interval=0.02,margin=0.5"
  samples: 200000
  dagger_rounds: 3
  epochs: 10
