"""Rig runs over a drive that are not RL episodes.

``road_evaluation`` (the rig's native loops along a prepared drive with
``mujoco.rollout``, against the same vehicle on the road: the metrics of Eq 5.14-5.15
and what the rig could not do), ``streaming`` (running sums that keep those metrics in
constant memory) and ``replication`` (response replication's vehicle side: the response
channels, on-road and file targets, the rig as the outer loop's plant). Runs take built
objects (a rig, a ``roads.drive.Drive``) and import nothing from ``envs``, ``train`` or
``experiments``.
"""
