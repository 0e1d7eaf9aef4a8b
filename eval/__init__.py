"""Evaluation scripts for the mozzie environments, run from a checkout (``python -m eval.<name>``).

- ``mozzie_eval.rollout``: run a batched policy to the end of its episodes, optionally recording
  a trace;
- ``mozzie_eval.io``: atomic writers for every result file (JSON, text, figures);
- ``mozzie_eval.pursuit_table``: the Table 4.2 / Fig. 4.6 / Fig. 4.7 comparison of the pursuit laws;
- ``mozzie_eval.throughput``: steps per second of the batched environments;
- ``mozzie_eval.sweep``: ``capture_probability`` — P_cap (with P_enctr, P_align) of a guardian
  policy;
- ``mozzie_eval.guardians_sweep``: resumable P_cap grids over K_r × Γ × N_P (Figs. 5.9, 5.11);
- ``mozzie_eval.swarm_speed``: mean swarm speed against W (Fig. 5.7) and the speed-maximising W;
- ``mozzie_eval.capture_regions``: the (α, Γ) map of Fig. 5.3 with simulated outcomes;
- ``mozzie_eval.payoff_matrix``: the §6.2.3 payoff game, J_G of guardian × intruder strategies.

Submodules are imported on demand; this package imports nothing itself.
"""
