"""The multi-post road simulator with a vehicle on it (Ch. 5): one post per wheel.

``PostRig`` stands a vehicle model (``vehicles.VehicleParams`` or ``axle_vehicle.AxleVehicle``,
``vehicles.from_file``) on one post per wheel, named by the wheel (posts ``post_fl`` ...,
``post_rr``; four for two axles, six for three), in the order of the vehicle's ``wheels``
(the bus's FL FR RR RL); ``FourPosterRig``, the thesis's rig, is its case of a two-axle
vehicle. Every post has the setup's actuator and load plate (``ROAD_SIMULATOR``: Table E-1),
or a post its own actuator (``post_actuators``, e.g. from a rig file: ``rig_file``);
its inner loop's nominal model is the actuator with the plate's moving mass m_p, the load
of its wheel (the tire force at the static equilibrium, which sets the loop's initial load
pressure) and its tire's rate (the loop's load-force rate). ``axle_loops`` gives the loops
by axle: the front posts the front loop, every other axle's the rear loop (the thesis's
gains are for two axles, Sec. 5.5).

``post_rig.xml`` (the hall), the posts and the vehicle's MJCF are composed here with
``mujoco.MjSpec.attach`` (chosen over dm_control.mjcf for speed: MuJoCo's docs put PyMJCF
about two orders of magnitude slower. That mjcf drops plugin instances does not hold for
dm_control 1.0.52: ``from_xml_string``, ``to_xml_string`` and ``attach`` keep every
``<instance>`` with its config, and its Physics steps the single-actuator rig bit for bit
as the native model). The posts are placed under the vehicle's
wheels, each gets a ``roadsim.servoactuator`` (Table E-1 parameters, 66 Hz spool), the
tires join wheels and load plates, and the rig is solved for static equilibrium with the
pistons at mid-stroke: the vehicle's joint positions are stored as the keyframe
``equilibrium`` and each actuator starts with the load pressure that carries its plate
and tire load, so ``mj_resetDataKeyframe(model, data, key)`` starts the rig at rest.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass, field

import mujoco
import numpy as np

from roadsim.assets import asset_path, equilibrium
from roadsim.assets.axle_vehicle import AxleVehicle
from roadsim.assets.vehicle_file import AXLE_WHEELS
from roadsim.assets.vehicle_model import table_slope
from roadsim.assets.vehicles import TRANSIT_BUS, VehicleParams, add_suspension, add_tires
from roadsim.controllers import native
from roadsim.hydraulics import schema
from roadsim.hydraulics.mjcf import attach_servo_actuator, set_joint_friction
from roadsim.hydraulics.parameters import ServoActuatorParams
from roadsim.setups import ROAD_SIMULATOR

VEHICLE_PREFIX = "vehicle/"
_TIRE_FORCE = schema.SUSPENSION_SENSOR["force"].offset
KEYFRAME = "equilibrium"
PLATE_INERTIA = 2.0
"""Each post's rotational inertia [kg m^2]: assumed, the four-poster's since Ch. 5's model was
built (a post only slides: it moves nothing)."""


@dataclass(frozen=True)
class PostRig:
    """A multi-post rig: one servo-actuated post per wheel of ``vehicle``, under the wheel's
    centre and named by it (FL FR, ML MR, RL RR: four posts for two axles, six for three),
    the vehicle standing on the posts' plates on its tires (Eq 5.2).

    Attributes:
      vehicle: the vehicle model (``VehicleParams`` of a two-axle vehicle, or an
        ``AxleVehicle``; ``vehicles.from_file``).
      actuator: every post's servo-actuator (Table E-1 by default).
      post_actuators: a post's own servo-actuator by its wheel's name, in place of
        ``actuator`` (``actuator_of``); none by default.
      plate_mass: m_p, piston and load plate [kg].
      timestep: MuJoCo's physics step [s], the mechanics'; the hydraulics, valves and inner
        loops advance in ``actuator.substeps`` substeps of it (``hydraulic_step``; multi-rate
        with more than one, ``multirate``).
      controllers: one inner loop per post in ``wheels`` order (``axle_loops``), run
        natively by the plugin, or none (the valve current is the control).
    """

    vehicle: VehicleParams | AxleVehicle = TRANSIT_BUS
    actuator: ServoActuatorParams = field(default_factory=lambda: ROAD_SIMULATOR.actuator)
    plate_mass: float = ROAD_SIMULATOR.moving_mass  # m_p, piston and load plate [kg]
    timestep: float = ROAD_SIMULATOR.timestep
    controllers: tuple = ()
    post_actuators: Mapping[str, ServoActuatorParams] = field(default_factory=dict)

    def __post_init__(self):
        unknown = [w for w in self.post_actuators if w not in self.wheels]
        if unknown:
            raise ValueError(f"post_actuators: no post {', '.join(unknown)}; the vehicle's posts: {' '.join(self.wheels)}")

    @property
    def wheels(self) -> tuple[str, ...]:
        """The posts' wheels, in the order of the posts (actuators, joints, reference blocks)."""
        return tuple(self.vehicle.wheels)

    def actuator_of(self, wheel: str) -> ServoActuatorParams:
        """The servo-actuator of the post under ``wheel``: its own, else ``actuator``."""
        return self.post_actuators.get(wheel, self.actuator)

    @property
    def hydraulic_step(self) -> float:
        """[s] The step of the hydraulics, valves and inner loops: ``timestep`` over the
        actuator's substeps."""
        return self.timestep / self.actuator.substeps

    def multirate(self, timestep: float) -> "PostRig":
        """This rig with the mechanics at MuJoCo step ``timestep`` [s] and the hydraulics,
        valves and inner loops substepped at this rig's ``hydraulic_step`` (docs/plugin.md,
        Multi-rate): ``timestep`` a whole multiple of it, at most the plugin's most substeps."""
        most = int(schema.SERVOACTUATOR_ATTRIBUTES["substeps"].hi)
        whole = np.isfinite(timestep) and timestep > 0 and schema.whole_steps_per_sample(1 / timestep, self.hydraulic_step)
        if not (whole and round(timestep / self.hydraulic_step) <= most):
            raise ValueError(f"timestep = {timestep:g} s; allowed: a whole multiple (1 to {most}) of the hydraulic step "
                             f"{self.hydraulic_step:g} s")
        own = sorted(w for w, a in self.post_actuators.items() if a.substeps != self.actuator.substeps)
        if own:
            raise ValueError(f"substeps of post {', '.join(own)} differ from the rig's {self.actuator.substeps}; allowed: "
                             "one hydraulic step for every post with a multi-rate timestep")
        n = int(round(timestep / self.hydraulic_step))
        return dataclasses.replace(self, timestep=float(timestep), actuator=self.actuator.replace(substeps=n),
                                   post_actuators={w: a.replace(substeps=n) for w, a in self.post_actuators.items()})

    def axle_loops(self, front, rear) -> tuple:
        """The posts' controllers in ``wheels`` order: ``front`` under the front wheels,
        ``rear`` under every other axle's (the thesis tunes a front and a rear loop)."""
        return tuple(front if w in AXLE_WHEELS["front"] else rear for w in self.wheels)

    def reference_address(self, k: int) -> int:
        """userdata address of post k's reference block (t_ref, then x_d and 3 derivatives)."""
        return native.REFERENCE_SIZE * k

    def _spec(self, load_pressures=None, plain: bool = False) -> mujoco.MjSpec:
        """The rig; without ``load_pressures`` (by wheel [Pa]) its mechanics alone, with
        ``plain`` its mechanics on MuJoCo's own actuators and springs (``plain_model``)."""
        spec = mujoco.MjSpec.from_file(str(asset_path("post_rig.xml")))
        spec.option.timestep = self.timestep
        positions = self.vehicle.wheel_positions()
        for w in self.wheels:
            _add_post(spec, w.lower(), positions[w], self.plate_mass)
        frame = spec.worldbody.add_frame(pos=[0.0, 0.0, 0.0])
        spec.attach(self.vehicle.spec(), prefix=VEHICLE_PREFIX, frame=frame)
        if self.controllers and len(self.controllers) != len(self.wheels):
            raise ValueError(f"controllers: give one per post ({len(self.wheels)}: {' '.join(self.wheels)}), or none")
        spec.nuserdata = native.REFERENCE_SIZE * len(self.wheels) if self.controllers else 0
        for k, w in enumerate(self.wheels):
            c = w.lower()
            if plain:
                _add_plain_post(spec, c, self.actuator_of(w))
                continue
            if load_pressures is None:
                continue  # the mechanics alone
            params = self.actuator_of(w).replace(reset_spool="leakage_balance",
                                           initial_load_pressure=float(load_pressures[w]))
            loop = None
            if self.controllers:
                loop = native.loop_config(self.controllers[k], params, reference_address=self.reference_address(k),
                                          load_site=f"{VEHICLE_PREFIX}wheel_{c}",
                                          load_stiffness=self.vehicle.tire(w)[0])
            attach_servo_actuator(spec, f"post_{c}", params, f"actuator_{c}", loop)
        if plain:
            _add_plain_springs(spec, self.vehicle)
            return spec
        add_suspension(spec, self.vehicle, prefix=VEHICLE_PREFIX)
        add_tires(spec, self.vehicle, {w: f"plate_{w.lower()}" for w in self.wheels}, prefix=VEHICLE_PREFIX)
        return spec

    def spec(self) -> mujoco.MjSpec:
        """The composed rig at static equilibrium (keyframe ``equilibrium``).

        The equilibrium is solved on the mechanics without the servo-actuators, the posts
        held at mid-stroke: the vehicle shares no joint and no constraint with the posts, so
        their forces do not enter its accelerations; then the rig is built once, each
        actuator with the load pressure that carries its plate and tire."""
        model, q, loads = self._equilibrium()
        spec = self._spec({w: loads[w] / self.actuator_of(w).area_bottom for w in self.wheels})
        qpos = np.zeros(model.nq)
        qpos[equilibrium.joint_addresses(model, self.vehicle.dofs, VEHICLE_PREFIX)] = q
        spec.add_key(name=KEYFRAME, qpos=qpos.tolist())
        return spec

    def _equilibrium(self) -> tuple[mujoco.MjModel, np.ndarray, dict[str, float]]:
        """The mechanics' model, the vehicle's joint positions at the static equilibrium
        with the posts at mid-stroke, and each post's static load [N] by wheel: its plate's
        weight m_p g and its tire's force there (Eq 5.2), what A_b p_L carries."""
        model = self._spec().compile()
        data = mujoco.MjData(model)
        q = equilibrium.solve(model, data, self.vehicle.dofs, prefix=VEHICLE_PREFIX)
        gravity = -model.opt.gravity[2]
        loads = {w: self.plate_mass * gravity + data.sensor(f"tire_{w.lower()}_suspension").data[_TIRE_FORCE]
                 for w in self.wheels}
        return model, q, loads

    def static_loads(self) -> dict[str, float]:
        """Each post's static load [N] by wheel: its plate's weight and its tire's force at
        the static equilibrium (``spec``), what the post's oil carries (A_b p_L)."""
        return {w: float(f) for w, f in self._equilibrium()[2].items()}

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


FourPosterRig = PostRig
"""The thesis's four-post rig (Ch. 5): a ``PostRig`` under a two-axle vehicle, the bus by default."""


def post_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The posts of a compiled rig (its actuators ``actuator_<wheel>``, in actuator order)
    by wheel name: FL FR RR RL on the bus's rig."""
    return tuple(model.actuator(i).name.removeprefix("actuator_").upper() for i in range(model.nu))


def _add_post(spec: mujoco.MjSpec, c: str, position: tuple[float, float], mass: float) -> None:
    """Post ``post_<c>`` under the wheel centre (x, y): a piston sliding vertically
    (joint ``post_<c>``, x_p = 0 at mid-stroke) of ``mass`` [kg] with its load plate,
    whose top is the site ``plate_<c>``."""
    x, y = position
    post = spec.worldbody.add_body(name=f"post_{c}", pos=[x, y, 0.0], mass=mass, explicitinertial=True,
                                   ipos=[0, 0, 0], inertia=[PLATE_INERTIA] * 3)
    post.add_joint(name=f"post_{c}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    post.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.12, 0.3, 0.0], pos=[0, 0, -0.35],
                  rgba=[0.75, 0.75, 0.8, 1])
    post.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.55, 0.4, 0.05], pos=[0, 0, -0.05],
                  rgba=[0.2, 0.35, 0.75, 1])
    post.add_site(name=f"plate_{c}")


def _add_plain_post(spec: mujoco.MjSpec, corner: str, params: ServoActuatorParams) -> None:
    """Post ``corner`` on a position actuator, its joint with the servo-actuator's friction."""
    set_joint_friction(spec, f"post_{corner}", params)
    kp, kv = 1e6, 2e4
    spec.add_actuator(name=f"actuator_{corner}", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=f"post_{corner}",
                      gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0.0] * 9,
                      biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0, -kp, -kv] + [0.0] * 7)


def _add_plain_springs(spec: mujoco.MjSpec, p) -> None:
    """The suspension (body to axle) and tires (wheel to plate) of the vehicle model ``p``
    as linear tendon springs."""
    for w in p.wheels:
        c = w.lower()
        _, spring, damper = p.suspension(w)
        for name, a, b, stiffness, damping in (
                (f"suspension_{c}", f"{VEHICLE_PREFIX}body_{c}", f"{VEHICLE_PREFIX}axle_{c}",
                 table_slope(spring, 0.0), table_slope(damper, 0.0)),
                (f"tire_{c}", f"{VEHICLE_PREFIX}wheel_{c}", f"plate_{c}", *p.tire(w))):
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
