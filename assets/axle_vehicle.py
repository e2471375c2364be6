"""The MuJoCo model of an N-axle file vehicle (Eq 5.1-5.6 generalized, VEHICLE_MODEL.md).

``AxleVehicle(vehicle)`` builds a ``vehicle_file.Vehicle`` of two or three axles: the sprung
body (bounce, pitch, roll at its CG), each beam axle one body with bounce and roll (the
thesis's axles, Sec. 5.2.1), each independent axle one body per wheel of m_a / 2 with
vertical travel. It is a vehicle model as the rigs and the on-road model take it
(``roadsim.assets.vehicles``, "Vehicle models"): MuJoCo names carry the wheel's name in
lower case (``body_ml``, ``wheel_rr``, ``tire_fl``, ``acc_spindle_mr``), axles their own
(joints ``middle_bounce``, ``middle_roll``; sensor ``acc_axle_middle``), independent
wheels theirs (joint ``fl_bounce``).

Two-axle vehicles go through ``vehicles.params`` (the thesis's builder) instead, which gives
the bus and the car the models they have always had, bit for bit (its visual geometry and
its FL FR RR RL order included); this builder takes them too, and the tests check that on
the bus it stands and vibrates as that one does.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from roadsim.assets import vehicle_model
from roadsim.assets.vehicle_file import Axle, Vehicle, Wheel
from roadsim.assets.vehicle_model import BODY_DOFS

_TEMPLATE = """<mujoco><compiler angle="radian" autolimits="true"/>
<default><geom contype="0" conaffinity="0"/></default></mujoco>"""
_SLIDE, _HINGE = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
_TIRE_RGBA, _AXLE_RGBA, _SHELL_RGBA = [0.08, 0.08, 0.08, 1], [0.2, 0.2, 0.2, 1], [0.85, 0.45, 0.15, 1]


@dataclass(frozen=True)
class AxleVehicle:
    """A file vehicle as a MuJoCo model (module docstring)."""

    vehicle: Vehicle

    @property
    def name(self) -> str:
        return self.vehicle.name

    @property
    def wheel_radius(self) -> float:
        return self.vehicle.wheel_radius

    @property
    def wheels(self) -> tuple[str, ...]:
        """Wheel names, front to rear, left before right: the order of the posts."""
        return tuple(self.vehicle.wheels)

    @property
    def dofs(self) -> tuple[str, ...]:
        """The vehicle's joints: bounce, pitch, roll, then per beam axle ``<axle>_bounce``,
        ``<axle>_roll``, per independent wheel ``<wheel>_bounce`` (q of VEHICLE_MODEL.md)."""
        names = list(BODY_DOFS)
        for a in self.vehicle.axles:
            names += [f"{a.name}_bounce", f"{a.name}_roll"] if a.suspension == "beam" else [
                f"{w.name.lower()}_bounce" for w in a.wheels]
        return tuple(names)

    def wheel_positions(self) -> dict[str, tuple[float, float]]:
        """(x, y) of each wheel centre in the vehicle frame [m], by wheel name."""
        return {name: (a.x, w.side * w.wheel_y) for name, (a, w) in self.vehicle.wheels.items()}

    def lags(self) -> dict[str, float]:
        """Each wheel's distance behind the front axle [m]: where it meets the road."""
        front = self.vehicle.axles[0].x
        return {name: front - a.x for name, (a, _) in self.vehicle.wheels.items()}

    @property
    def wheelbase(self) -> float:
        """Front to rear axle [m]."""
        return self.vehicle.wheelbase

    def static_shares(self) -> dict[str, tuple[float, float]]:
        """Each wheel's share of the sprung weight at rest [N] (``vehicle_model.static_spring_loads``)
        and its unsprung mass [kg] (half its axle's), by wheel name."""
        springs = vehicle_model.static_spring_loads(self.vehicle)
        return {name: (springs[name], a.mass / 2) for name, (a, _) in self.vehicle.wheels.items()}

    def accelerometers(self) -> dict[str, tuple[str, ...]]:
        """The vertical accelerations of Table 5-2 by name, each the mean of these
        ``framelinacc`` sensors: the body's (``sprung``) and each axle's (``<axle>_unsprung``:
        a beam axle's centre, or the mean of an independent axle's two wheel centres)."""
        found = {"sprung": ("acc_body",)}
        for a in self.vehicle.axles:
            found[f"{a.name}_unsprung"] = ((f"acc_axle_{a.name}",) if a.suspension == "beam" else
                                           tuple(f"acc_spindle_{w.name.lower()}" for w in a.wheels))
        return found

    def suspension(self, wheel: str) -> tuple[float, np.ndarray, np.ndarray]:
        """Wheel ``wheel``'s suspension element (Eq 5.3): its reference z_axle - z_body at
        zero compression [m] (the body attachment ``suspension_height`` above the wheel
        centre), its spring preloaded with the wheel's static spring load, its damper."""
        a, w = self.vehicle.wheels[wheel]
        load = vehicle_model.static_spring_loads(self.vehicle)[wheel]
        return (-a.suspension_height, vehicle_model.preloaded(vehicle_model.spring_table(w), load),
                np.array(vehicle_model.damper_table(w), dtype=float))

    def tire(self, wheel: str) -> tuple[float, float]:
        """(K_t [N/m], C_t [N s/m]) of wheel ``wheel``'s tire (Eq 5.2)."""
        _, w = self.vehicle.wheels[wheel]
        return w.tire_stiffness, w.tire_damping

    def spec(self) -> mujoco.MjSpec:
        """The vehicle's bodies, joints, sites, sensors and auxiliary torques (Eq 5.6) at
        the design pose (``vehicle_model.design_heights``), its wheel bases at z = 0; the
        suspension elements and tires are added by ``vehicles.add_suspension`` and
        ``add_tires``."""
        v = self.vehicle
        h = vehicle_model.design_heights(v)
        spec = mujoco.MjSpec.from_string(_TEMPLATE)
        spec.modelname = v.name
        body = spec.worldbody.add_body(name="body", pos=[0.0, 0.0, h["cg"]], mass=v.mass, explicitinertial=True,
                                       ipos=[0, 0, 0], inertia=[v.roll_inertia, v.pitch_inertia,
                                                                v.pitch_inertia + v.roll_inertia])
        body.add_joint(name="bounce", type=_SLIDE, axis=[0, 0, 1])
        body.add_joint(name="pitch", type=_HINGE, axis=[0, 1, 0], stiffness=[v.aux_pitch_stiffness, 0.0, 0.0],
                       damping=[v.aux_pitch_damping, 0.0, 0.0])  # T_ap of Eq 5.6
        body.add_joint(name="roll", type=_HINGE, axis=[1, 0, 0])
        x = [a.x for a in v.axles]
        track = max(w.wheel_y for a in v.axles for w in a.wheels)
        body.add_geom(name="shell", type=mujoco.mjtGeom.mjGEOM_BOX, density=0.0, rgba=_SHELL_RGBA,
                      size=[0.5 * (x[0] - x[-1]) + v.wheel_radius, track, 0.4], pos=[0.5 * (x[0] + x[-1]), 0, 0.6])
        body.add_site(name="cg")
        for a in v.axles:
            z_axle = h[f"{a.name}_axle"]
            for w in a.wheels:  # the attachment suspension_height above its axle at design height
                body.add_site(name=f"body_{w.name.lower()}",
                              pos=[a.x, w.side * w.spring_y, z_axle + a.suspension_height - h["cg"]])
            if a.suspension == "beam":
                self._beam(spec, a, z_axle)
            else:
                for w in a.wheels:
                    self._wheel(spec, a, w, z_axle)
        for name, kind, obj in (("acc_body", "framelinacc", "cg"), ("pos_body", "framepos", "cg")):
            spec.add_sensor(name=name, type=getattr(mujoco.mjtSensor, f"mjSENS_{kind.upper()}"),
                            objtype=mujoco.mjtObj.mjOBJ_SITE, objname=obj)
        for a in v.axles:
            if a.suspension == "beam":
                spec.add_sensor(name=f"acc_axle_{a.name}", type=mujoco.mjtSensor.mjSENS_FRAMELINACC,
                                objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"axle_{a.name}_center")
        for name in self.wheels:
            spec.add_sensor(name=f"acc_spindle_{name.lower()}", type=mujoco.mjtSensor.mjSENS_FRAMELINACC,
                            objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"wheel_{name.lower()}")
        spec.add_sensor(name="angacc_body", type=mujoco.mjtSensor.mjSENS_FRAMEANGACC,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname="cg")
        return spec

    def _beam(self, spec: mujoco.MjSpec, a: Axle, z: float) -> None:
        """A beam axle (Eq 5.5): bounce z_a and roll phi_a; its auxiliary roll torque T_ar =
        K_ar (phi_a - phi) + C_ar (phi_a' - phi') (Eq 5.6) a fixed tendon on the two rolls."""
        axle = spec.worldbody.add_body(name=f"axle_{a.name}", pos=[a.x, 0.0, z], mass=a.mass, explicitinertial=True,
                                       ipos=[0, 0, 0], inertia=[a.roll_inertia, 0.1 * a.roll_inertia, a.roll_inertia])
        axle.add_joint(name=f"{a.name}_bounce", type=_SLIDE, axis=[0, 0, 1])
        axle.add_joint(name=f"{a.name}_roll", type=_HINGE, axis=[1, 0, 0])
        axle.add_site(name=f"axle_{a.name}_center")
        axle.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.08, 0, 0], rgba=_AXLE_RGBA,
                      fromto=[0, -a.right.wheel_y, 0, 0, a.left.wheel_y, 0])
        for w in a.wheels:
            self._wheel_sites(axle, w, [0.0, w.side * w.wheel_y, 0.0])
        tendon = spec.add_tendon(name=f"aux_{a.name}_roll", stiffness=[a.aux_roll_stiffness, 0.0, 0.0],
                                 damping=[a.aux_roll_damping, 0.0, 0.0], springlength=[0.0, 0.0])
        tendon.wrap_joint(f"{a.name}_roll", 1.0)
        tendon.wrap_joint("roll", -1.0)

    def _wheel(self, spec: mujoco.MjSpec, a: Axle, w: Wheel, z: float) -> None:
        """An independent wheel: its own body of m_a / 2 with vertical travel z_w (its
        inertia, about its centre, moves nothing: a guess, a disc's m r^2 / 4); the axle's
        anti-roll bar T_ar = K_ar ((z_L - z_R) / (y_L + y_R) - phi) a fixed tendon, added
        with the right wheel."""
        i = 0.25 * 0.5 * a.mass * self.wheel_radius**2
        body = spec.worldbody.add_body(name=f"wheel_{w.name.lower()}", pos=[a.x, w.side * w.wheel_y, z],
                                       mass=0.5 * a.mass, explicitinertial=True, ipos=[0, 0, 0], inertia=[i, i, i])
        body.add_joint(name=f"{w.name.lower()}_bounce", type=_SLIDE, axis=[0, 0, 1])
        self._wheel_sites(body, w, [0.0, 0.0, 0.0])
        if w is a.right:
            span = a.left.wheel_y + a.right.wheel_y
            tendon = spec.add_tendon(name=f"aux_{a.name}_roll", stiffness=[a.aux_roll_stiffness, 0.0, 0.0],
                                     damping=[a.aux_roll_damping, 0.0, 0.0], springlength=[0.0, 0.0])
            tendon.wrap_joint(f"{a.left.name.lower()}_bounce", 1.0 / span)
            tendon.wrap_joint(f"{a.right.name.lower()}_bounce", -1.0 / span)
            tendon.wrap_joint("roll", -1.0)

    def _wheel_sites(self, body, w: Wheel, pos: list) -> None:
        """The wheel centre's sites (``axle_<wheel>``, where the suspension acts, as in Eq
        5.3-5.5 and ``vehicle_model``; ``wheel_<wheel>``, where the tire acts) and its tire."""
        c = w.name.lower()
        body.add_site(name=f"axle_{c}", pos=pos)
        body.add_site(name=f"wheel_{c}", pos=pos)
        body.add_geom(name=f"tire_{c}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[self.wheel_radius, 0.15, 0],
                      pos=[pos[0], pos[1] + 0.1 * w.side, pos[2]], quat=[np.sqrt(0.5), np.sqrt(0.5), 0, 0], density=0.0,
                      rgba=_TIRE_RGBA)
