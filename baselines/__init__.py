"""Scripted baseline policies for the mozzie environments.

``mozzie_baselines.pursuit`` holds the Chapter 4 pursuit laws (u_A–u_D of §4.2.4 and two classic
missile-guidance laws). Submodules are imported on demand; this package imports nothing itself.
"""
