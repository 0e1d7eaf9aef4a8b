"""Every task's ceiling: what the best possible policy could do with what it knows.

``mozzie-ceiling --task T`` (:mod:`mozzie_eval.ceiling.cli`); the guardian bounds in
:mod:`mozzie_eval.ceiling.guardians`, the pursuit bounds in :mod:`mozzie_eval.ceiling.pursuit`.
"""
