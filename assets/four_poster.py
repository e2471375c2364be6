"""The four-post road simulator with a vehicle on it (Ch. 5).

``four_poster.xml`` (the rig) and the vehicle's MJCF are separate files composed here with
``mujoco.MjSpec.attach`` (chosen over dm_control.mjcf for speed: MuJoCo's docs put PyMJCF
about two orders of magnitude slower. That mjcf drops plugin instances does not hold for
dm_control 1.0.52: ``from_xml_string``, ``to_xml_string`` and ``attach`` keep every
``<instance>`` with its config, and its Physics steps the single-actuator rig bit for bit
as the native model). The posts are moved under the vehicle's
wheels, each gets a ``roadsim.servoactuator`` (Table E-1 parameters, 66 Hz spool), the
tires join wheels and load plates, and the rig is solved for static equilibrium with the
pistons at mid-stroke: the vehicle's joint positions are stored as the keyframe
``equilibrium`` and each actuator starts with the load pressure that carries its plate
and tire load, so ``mj_resetDataKeyframe(model, data, key)`` starts the rig at rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from roadsim.assets import asset_path, equilibrium
from roadsim.assets.vehicle_model import table_slope
from roadsim.assets.vehicles import (
    CORNERS,
    TRANSIT_BUS,
    VEHICLE_DOFS,
    VehicleParams,
    add_suspension,
    add_tires,
    vehicle_spec,
    wheel_positions,
)
from roadsim.controllers import native
from roadsim.hydraulics import schema
from roadsim.hydraulics.mjcf import attach_servo_actuator, set_joint_friction
from roadsim.hydraulics.parameters import ServoActuatorParams
from roadsim.setups import ROAD_SIMULATOR

VEHICLE_PREFIX = "vehicle/"
_TIRE_FORCE = schema.SUSPENSION_SENSOR["force"].offset
KEYFRAME = "equilibrium"


@dataclass(frozen=True)
class FourPosterRig:
    vehicle: VehicleParams = TRANSIT_BUS
    actuator: ServoActuatorParams = field(default_factory=lambda: ROAD_SIMULATOR.actuator)
    plate_mass: float = ROAD_SIMULATOR.moving_mass
    timestep: float = ROAD_SIMULATOR.timestep
    controllers: tuple = ()  # one controller per post (FL, FR, RR, RL) run natively, or none

    def reference_address(self, k: int) -> int:
        """userdata address of post k's reference block (t_ref, then x_d and 3 derivatives)."""
        return native.REFERENCE_SIZE * k

    def _spec(self, load_pressures=None, plain: bool = False) -> mujoco.MjSpec:
        """The rig; without ``load_pressures`` (one per post [Pa]) its mechanics alone, with
        ``plain`` its mechanics on MuJoCo's own actuators and springs (``plain_model``)."""
        spec = mujoco.MjSpec.from_file(str(asset_path("four_poster.xml")))
        spec.option.timestep = self.timestep
        vehicle = vehicle_spec(self.vehicle)
        frame = spec.worldbody.add_frame(pos=[0.0, 0.0, 0.0])
        spec.attach(vehicle, prefix=VEHICLE_PREFIX, frame=frame)
        if self.controllers and len(self.controllers) != len(CORNERS):
            raise ValueError(f"controllers: give one per post ({len(CORNERS)}), or none")
        spec.nuserdata = native.REFERENCE_SIZE * len(CORNERS) if self.controllers else 0
        for k, (c, (x, y)) in enumerate(wheel_positions(self.vehicle).items()):
            post = spec.body(f"post_{c}")
            post.pos = [x, y, 0.0]
            post.mass = self.plate_mass
            if plain:
                _add_plain_post(spec, c, self.actuator)
                continue
            if load_pressures is None:
                continue  # the mechanics alone
            params = self.actuator.replace(reset_spool="leakage_balance",
                                           initial_load_pressure=float(load_pressures[k]))
            loop = None
            if self.controllers:
                loop = native.loop_config(self.controllers[k], params, reference_address=self.reference_address(k),
                                          load_site=f"{VEHICLE_PREFIX}wheel_{c}",
                                          load_stiffness=self.vehicle.tire_stiffness[k])
            attach_servo_actuator(spec, f"post_{c}", params, f"actuator_{c}", loop)
        if plain:
            _add_plain_springs(spec, self.vehicle)
            return spec
        add_suspension(spec, self.vehicle, prefix=VEHICLE_PREFIX)
        add_tires(spec, self.vehicle, {c: f"plate_{c}" for c in CORNERS}, prefix=VEHICLE_PREFIX)
        return spec

    def spec(self) -> mujoco.MjSpec:
        """The composed rig at static equilibrium (keyframe ``equilibrium``).

        The equilibrium is solved on the mechanics without the servo-actuators, the posts
        held at mid-stroke: the vehicle shares no joint and no constraint with the posts, so
        their forces do not enter its accelerations; then the rig is built once, each
        actuator with the load pressure that carries its plate and tire."""
        model = self._spec().compile()
        data = mujoco.MjData(model)
        q = equilibrium.solve(model, data, VEHICLE_DOFS, prefix=VEHICLE_PREFIX)
        tires = np.array([data.sensor(f"tire_{c}_suspension").data[_TIRE_FORCE] for c in CORNERS])
        area = self.actuator.area_bottom
        gravity = -model.opt.gravity[2]
        load_pressures = (self.plate_mass * gravity + tires) / area
        spec = self._spec(load_pressures)
        qpos = np.zeros(model.nq)
        qpos[equilibrium.joint_addresses(model, VEHICLE_DOFS, VEHICLE_PREFIX)] = q
        spec.add_key(name=KEYFRAME, qpos=qpos.tolist())
        return spec

    def model(self) -> mujoco.MjModel:
        return self.spec().compile()

    def plain_model(self) -> mujoco.MjModel:
        """The same bodies, joints and post friction with MuJoCo's own elements in place of
        the plugins: a position actuator per post (kp 1e6 N/m, kv 2e4 N s/m: stiff and well
        damped under the 5 kHz Euler step) and each suspension element and tire a spatial
        tendon spring-damper at its table's slope through zero, at rest in the design pose (no
        preload: the bus settles lower on them).
        The baseline ``roadsim bench`` times the rig's step against (``benchmarks/rig_step.py``)."""
        spec = self._spec(plain=True)
        return spec.compile()


def _add_plain_post(spec: mujoco.MjSpec, corner: str, params: ServoActuatorParams) -> None:
    """Post ``corner`` on a position actuator, its joint with the servo-actuator's friction."""
    set_joint_friction(spec, f"post_{corner}", params)
    kp, kv = 1e6, 2e4
    spec.add_actuator(name=f"actuator_{corner}", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=f"post_{corner}",
                      gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0.0] * 9,
                      biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0, -kp, -kv] + [0.0] * 7)


def _add_plain_springs(spec: mujoco.MjSpec, p: VehicleParams) -> None:
    """The suspension (body to axle) and tires (wheel to plate) as linear tendon springs."""
    for k, c in enumerate(CORNERS):
        for name, a, b, stiffness, damping in (
                (f"suspension_{c}", f"{VEHICLE_PREFIX}body_{c}", f"{VEHICLE_PREFIX}axle_{c}",
                 table_slope(p.air_spring(k), 0.0), table_slope(p.damper(k), 0.0)),
                (f"tire_{c}", f"{VEHICLE_PREFIX}wheel_{c}", f"plate_{c}", p.tire_stiffness[k], p.tire_damping[k])):
            tendon = spec.add_tendon(name=name, stiffness=[stiffness, 0.0, 0.0], damping=[damping, 0.0, 0.0])
            tendon.wrap_site(a)
            tendon.wrap_site(b)


def reset(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Puts ``data`` at the rig's static equilibrium: vehicle at rest on the plates, each
    spool at the opening that feeds its piston's leakage (the plugin's reset, attribute
    ``reset_spool``); returns those currents [A] (the plugin state ``rest_current``). They go
    to ``ctrl`` unless the posts run inner loops (a model with reference userdata), whose
    ``ctrl`` is a residual and stays 0."""
    from roadsim.hydraulics.accessor import ServoActuators

    mujoco.mj_resetDataKeyframe(model, data, model.key(KEYFRAME).id)
    act = ServoActuators(model)
    currents = act.rest_currents(data)
    if model.nuserdata == 0:
        act.set_currents(data, currents)
    mujoco.mj_forward(model, data)
    return currents
