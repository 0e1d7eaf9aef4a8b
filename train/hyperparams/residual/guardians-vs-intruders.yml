# The payoff game (§6.2.3), one round of best responses (mozzie-game), each team's PPO learning
# a correction of at most 0.3 on top of its best scripted strategy (mozzie_train.residual):
# the guardians on the tuned Circling swarm (the maximin row of the scripted cross-play),
# the intruders on BreakAway (every scripted row's best response). The action heads start at
# 0, so each phase's validation at timestep 0 is its base alone.
#   mozzie-game --rounds 1 --episodes 300 --hyperparams train/hyperparams/residual/guardians-vs-intruders.yml
# The discount spans the episode (0.999 at dt = 0.02 s: 20 s): at 0.99 (2 s) an intrusion or a
# capture seconds away hardly counted, and both teams' corrections drifted from their bases.
gamma: 0.999
gae_lambda: 0.98
# One round, seed 0 (mozzie-report, 300 episodes per cell): the guardians' best model (1M
# timesteps) scores J_G -0.002 against Straight and -0.263 against BreakAway, where Circling
# alone scores -0.038 and -0.312 (inside each other's intervals); the intruders' correction
# collapsed (J_G -0.15 to +0.68 against the scripted guardians, BreakAway -2.49 to -0.31),
# at gamma 0.99 and at 0.999 alike.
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
