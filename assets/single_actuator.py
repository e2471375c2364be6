"""The single-actuator test rig of Ch. 3-4, composed from ``single_actuator.xml`` and a
servo-actuator parameter set."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco

from roadsim.assets import asset_path
from roadsim.hydraulics.mjcf import attach_servo_actuator
from roadsim.hydraulics.parameters import TEST_ACTUATOR, ServoActuatorParams

ACTUATOR = "actuator"
"""Name of the rig's actuator (and plugin instance); its sensor is ``actuator_hydraulics``."""


@dataclass(frozen=True)
class SingleActuatorRig:
    """The rig's description, shared by the MuJoCo model and the SciPy reference.

    Attributes:
      params: the servo-actuator (default: Tables B-1, B-2).
      piston_mass: m_p [kg], piston + fixture + oil (Table B-1: 11.12; Ch. 4 position runs: 12).
      specimen_stiffness, specimen_damping: K_L [N/m], B_L [N s/m] of the specimen between
        piston and frame (Sec. 4.2.1.2.2: 950e3, 500); 0 for the free piston.
      gravity: g [m/s^2].
      timestep: MuJoCo timestep [s].
    """

    params: ServoActuatorParams = field(default_factory=lambda: TEST_ACTUATOR)
    piston_mass: float = 11.12
    specimen_stiffness: float = 0.0
    specimen_damping: float = 0.0
    gravity: float = 9.81
    timestep: float = 1e-4

    def spec(self) -> mujoco.MjSpec:
        """The rig as an editable ``MjSpec`` with the plugin actuator attached."""
        spec = mujoco.MjSpec.from_file(str(asset_path("single_actuator.xml")))
        spec.option.timestep = self.timestep
        spec.option.gravity = [0.0, 0.0, -self.gravity]
        spec.body("piston").mass = self.piston_mass
        joint = spec.joint("piston")
        joint.stiffness = [self.specimen_stiffness, 0.0, 0.0]  # linear term only
        joint.damping = [self.specimen_damping, 0.0, 0.0]
        attach_servo_actuator(spec, "piston", self.params, ACTUATOR)
        return spec

    def model(self) -> mujoco.MjModel:
        return self.spec().compile()
