"""Environments and what they drive the rig with.

Roads: ``road_profile`` (profiles, wheel inputs), ``iso8608`` (synthesis), ``iri``
(International Roughness Index), ``default_road``, ``episode`` (an episode's road and
references). The Ch. 5 evaluation: ``road_evaluation`` (the rig's native loops along a
road with ``mujoco.rollout``, the metrics of Eq 5.14-5.15); the experiments on it are in
``roadsim.experiments`` (``road``, ``tables``, ``spool_sweep``, ``rga``). Response
replication's vehicle side: ``replication`` (the channels, on-road and file targets, the
rig as the outer loop's plant).

The rig environments, the dm_control way: ``config`` (constructor arguments, validated,
and the rig's model), ``physics`` (``RigPhysics``: named accessors over a leading
simulation axis), ``task`` (``TrackingTask``: episodes, observation, reward terms,
termination), ``backends`` (one MjData or a ``mujoco.batch.Batch``), ``rig_core`` (the
task over n simulations of a backend); the Gymnasium envs ``rig_env`` (``FourPostEnv``,
``SingleActuatorEnv``; their docstrings are the manuals) and ``vector`` (``RigVectorEnv``),
``sb3`` (stable-baselines3 ``VecEnv``), and ``suite`` (the same task through dm_control's
``control.Environment``, dm_env API).
"""
