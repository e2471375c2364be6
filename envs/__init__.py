"""Environments and what they drive the rig with.

Roads: ``road_profile`` (profiles, wheel inputs), ``iso8608`` (synthesis), ``iri``
(International Roughness Index), ``default_road``, ``episode`` (an episode's road and
references). The Ch. 5 evaluation: ``road_evaluation`` (Tables 5-1 to 5-3), ``interaction``
(time-domain RGA), ``video``. Gymnasium: ``rig_env`` (``FourPostEnv``,
``SingleActuatorEnv``), ``vector`` (``mujoco.batch``), ``sb3`` (stable-baselines3
``VecEnv``), over ``physics`` (accessors) and ``rig_core`` (task and configuration).
"""
