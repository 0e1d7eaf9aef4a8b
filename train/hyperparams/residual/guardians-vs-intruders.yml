# The payoff game (§6.2.3), one round of best responses (mozzie-game), each team's PPO learning
# a correction of at most 0.3 on top of a scripted base (mozzie_train.residual):
# the guardians on the game's Planner replanning every step (the side's planner: its options
# for several intruders, mozzie_eval.ceiling.guardians.GAME_PLANNER_OPTIONS), the intruders on
# BreakAway with cruise (every scripted row's best response; cruise holds its course on O at
# v_T, so that a correction neither brakes it nor makes it miss the 0.1 m intrusion disc). The
# action heads start at 0, so each phase's validation at timestep 0 is its base alone.
#   mozzie-game --rounds 1 --episodes 300 --hyperparams train/hyperparams/residual/guardians-vs-intruders.yml
# The discount spans the episode (0.999 at dt = 0.02 s: 20 s): at 0.99 (2 s) an intrusion or a
# capture seconds away hardly counted, and both teams' corrections drifted from their bases.
gamma: 0.999
gae_lambda: 0.98
# Each intruder is paid its own payoff J_i (6.1) in training (the task's validation and test
# episodes keep the team's): with the shared reward a row, which ends at its own resolution,
# was paid for its teammates' intrusions while it lingered.
train_config: {intruder_credit: own}
# One round, seed 0 (mozzie-report, 300 episodes per cell): the guardians' best model (1M
# timesteps) worst case J_G -0.390 [-0.521, -0.259] over the scripted intruders, against its
# base's -0.180 and Circling's -0.312 (its validation fell from -0.05 to -0.28 over the 3M);
# the intruders' best model is held by the scripted swarms to at most -0.308 [-0.432, -0.185],
# BreakAway to -0.312: the correction neither collapses (on plain BreakAway it had cut the
# intrusions from 0.77 to 0.07) nor improves.
n_timesteps: 3000000
n_envs: 64                 # a multiple of both pools' sizes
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
  base: {guardians: planner, intruders: "BreakAway:cruise=1"}
  scale: 0.3
