# Guardians at Γ = 0.5 in the strategy track (the swarming force and the alert bit; the
# environment pursues once a guardian has recognised the intruder) taught by the Planner on the
# task's tuned formation, as guardians-gamma0.5.yml.
#   mozzie-train --task guardians-strategy-gamma0.5 --seed S --hyperparams train/hyperparams/planner/guardians-strategy-gamma0.5.yml
n_timesteps: 10240
# 8 envs (a DAgger round spans whole episodes), the PPO step as guardians-gamma0.5.yml's.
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
