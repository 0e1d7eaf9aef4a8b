"""Evaluation scripts for the mozzie environments, run from a checkout (``python -m eval.<name>``).

- ``eval.rollout``: run a batched policy to the end of its episodes, optionally recording a trace;
- ``eval.io``: atomic writers for every result file (JSON, text, figures);
- ``eval.pursuit_table``: the Table 4.2 / Fig. 4.6 / Fig. 4.7 comparison of the pursuit laws;
- ``eval.throughput``: steps per second of the batched environments.

Submodules are imported on demand; this package imports nothing itself.
"""
