# The payoff game (§6.2.3), one round of best responses (mozzie-game), each team's PPO learning
# a correction of at most 0.3 on top of its best scripted strategy (mozzie_train.residual):
# the guardians on the tuned Circling swarm (the maximin row of the scripted cross-play),
# the intruders on BreakAway (every scripted row's best response). The action heads start at
# 0, so each phase's validation at timestep 0 is its base alone.
#   mozzie-game --rounds 1 --episodes 300 --hyperparams train/hyperparams/residual/guardians-vs-intruders.yml
n_timesteps: 3000000
n_envs: 64                 # a multiple of both pools' sizes (2 intruder and 4 guardian members)
n_steps: 32
batch_size: 4096
n_epochs: 4
learning_rate: 1.0e-4
clip_range: 0.1
eval_freq: 1000000
eval_episodes: 60          # a multiple of both pools' sizes
checkpoint_freq: 1000000
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -1.6}
residual:
  base: {guardians: "Circling:radius=0.329,speed=0.9424,c=1.229,b=17.75", intruders: BreakAway}
  scale: 0.3
