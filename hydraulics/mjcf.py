"""Putting servo-actuators on a mechanism described by an ``mujoco.MjSpec``."""

from __future__ import annotations

import mujoco

from roadsim.hydraulics.friction import STICTION_SOLIMP, STICTION_SOLREF, joint_static_friction
from roadsim.hydraulics.parameters import ServoActuatorParams
from roadsim.hydraulics.plugin import PLUGIN_NAME, load_plugin

SENSOR_SUFFIX = "_hydraulics"
"""The plugin sensor of actuator ``name`` is called ``name + SENSOR_SUFFIX``."""


def set_joint_friction(spec: mujoco.MjSpec, joint: str, params: ServoActuatorParams) -> None:
    """With the stiction model, the joint holds the dry part of the friction (friction.py)."""
    if params.friction.model == "stiction":
        j = spec.joint(joint)
        j.frictionloss = joint_static_friction(params.friction)
        j.solref_friction = list(STICTION_SOLREF)
        j.solimp_friction = list(STICTION_SOLIMP)


def attach_servo_actuator(
    spec: mujoco.MjSpec, joint: str, params: ServoActuatorParams, name: str,
    loop: dict[str, str] | None = None,
) -> mujoco.MjsActuator:
    """Adds a ``roadsim.servoactuator`` instance driving ``joint``, with its sensor.

    The joint's coordinate is the piston position x_p [m] (0 at mid-stroke, positive
    extending, i.e. growing the bottom chamber); ``ctrl`` of the actuator is the
    valve current [A], or with ``loop`` (the inner-loop attributes of
    ``roadsim.controllers.native.loop_config``) a residual current added to the loop's.
    """
    load_plugin()
    set_joint_friction(spec, joint, params)
    spec.activate_plugin(PLUGIN_NAME)
    instance = spec.add_plugin(name=name, plugin_name=PLUGIN_NAME, active=True)
    instance.config = {**params.plugin_config(), **(loop or {})}
    actuator = spec.add_actuator(
        name=name, trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint,
    )
    actuator.plugin.plugin_name = PLUGIN_NAME
    actuator.plugin.name = name
    actuator.plugin.active = True
    sensor = spec.add_sensor(name=name + SENSOR_SUFFIX, type=mujoco.mjtSensor.mjSENS_PLUGIN)
    sensor.plugin.plugin_name = PLUGIN_NAME
    sensor.plugin.name = name
    sensor.plugin.active = True
    sensor.objtype = mujoco.mjtObj.mjOBJ_UNKNOWN
    return actuator
