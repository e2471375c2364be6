"""Vehicles for the four-poster: parameters, suspension tables and the MJCF builder.

``VehicleParams`` are the parameters of the seven-DOF two-beam-axle vehicle of Sec. 5.2.1
(Eq 5.1-5.6). Vehicles are read from files (``roadsim.assets.vehicle_file``,
docs/vehicles.md); ``params`` turns a two-axle one into its ``VehicleParams``.
``TRANSIT_BUS`` (Table E-2) and ``PASSENGER_CAR`` are the bundled ``bus`` and ``car``.
``from_file`` gives any file vehicle's MuJoCo model: two axles through ``params``, more
through ``axle_vehicle.AxleVehicle``.

Vehicle models: what the rigs (``four_poster.PostRig``) and the on-road model
(``on_road_spec``, ``rollout_on_road``) take, ``VehicleParams`` and ``AxleVehicle`` alike:
``name``, ``wheel_radius``, ``wheels`` (wheel names in the model's order), ``dofs`` (the
vehicle's joints), ``spec()`` (bodies, joints, sites, sensors, the wheel bases at z = 0),
``wheel_positions()`` and ``lags()`` by wheel name, ``suspension(wheel)`` (reference,
spring, damper of ``attach_suspension``) and ``tire(wheel)`` (K_t, C_t). MuJoCo names
carry the wheel's name in lower case: sites ``body_fl``, ``axle_fl``, ``wheel_fl``,
elements ``suspension_fl``, ``tire_fl``.

Without explicit tables a corner's spring and damper are sized here, physically argued
(docs/rig.md, Rig and vehicles), as Fig E.1's curves are not in the text; the bus's file
holds the tables this sizing gives for Table E-2's numbers:

* air spring per corner: polytropic gas, F(delta) = A_e (p_0 (V_0 / (V_0 - A_e delta))^n - p_atm)
  (compression delta), sized so that at the design height it carries the corner's share
  of the sprung weight at p_0 = 0.6 MPa (absolute), n = 1.4, with V_0 giving a body bounce
  of about ``bounce_hz`` -- progressive in compression, soft in rebound;
* shock absorber per corner: asymmetric (rebound 2.5x compression) with blow-off above
  0.3 m/s (slope 1/3 beyond), compression coefficient set for about 25 % of critical
  damping of the corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from roadsim.assets import asset_path, equilibrium, vehicle_model
from roadsim.assets.axle_vehicle import AxleVehicle
from roadsim.assets.suspension import attach_suspension
from roadsim.assets.vehicle_file import Axle, Vehicle, load

WHEELS = ("FL", "FR", "RR", "RL")
"""The wheels of corners 1-4 of Eq 5.1-5.5: front-left, front-right, rear-right, rear-left
(``VehicleParams.wheels``, the order of the four-poster's posts)."""
CORNERS = tuple(w.lower() for w in WHEELS)
"""Their MuJoCo names: fl, fr, rr, rl."""
VEHICLE_DOFS = ("bounce", "pitch", "roll", "front_bounce", "front_roll", "rear_bounce", "rear_roll")
"""The seven joints of ``transit_bus.xml`` (``VehicleParams.dofs``)."""
P_ATM = 0.101325e6


@dataclass(frozen=True)
class VehicleParams:
    """Eq 5.1-5.6 parameters (SI, Table E-2 for the bus).

    Distances: l_f, l_r from the centre of gravity to the axles; d_* lateral distance of the
    suspension attachments on the body, b_* of the wheels (and axle-side attachments)."""

    name: str
    sprung_mass: float  # M_s
    pitch_inertia: float  # I_p
    roll_inertia: float  # I_r
    front_unsprung_mass: float  # M_uf
    rear_unsprung_mass: float  # M_ur
    front_axle_roll_inertia: float  # I_uf
    rear_axle_roll_inertia: float  # I_ur
    l_f: float
    l_r: float
    d: tuple[float, float, float, float]  # d_lf, d_rf, d_rr, d_lr by corner fl, fr, rr, rl
    b: tuple[float, float, float, float]  # b_lf, b_rf, b_rr, b_lr
    tire_stiffness: tuple[float, float, float, float]  # K_t1..4
    tire_damping: tuple[float, float, float, float]  # C_t1..4
    aux_pitch_stiffness: float  # K_ap [N m/rad]
    aux_pitch_damping: float  # C_ap
    aux_roll_stiffness: tuple[float, float]  # K_arf, K_arr
    aux_roll_damping: tuple[float, float]  # C_arf, C_arr
    wheel_radius: float = 0.5  # [m], assumed
    suspension_height: float = 0.4  # body attachment above the axle at design height [m]
    cg_height: float = 0.0  # centre of gravity above the body attachments [m]; 0 keeps the
    # 3-D model exactly on the small-angle dynamics of Eq 5.1 (vertical forces applied off
    # the rotation centre's height would add a pendulum stiffness F h)
    bounce_hz: float = 1.2  # target body bounce for the air-spring sizing
    air_pressure: float = 0.6e6  # p_0 at design height [Pa, absolute]
    polytropic: float = 1.4
    spring_rate: tuple[float, float, float, float] | None = None  # linear wheel rates [N/m];
    # None: the air springs described in the module docstring
    damper_rate: tuple[float, float, float, float] | None = None  # linear [N s/m]; None: the
    # asymmetric blow-off dampers
    spring_tables: tuple | None = None  # per corner (compression [m], force [N]) points, in
    # place of spring_rate and the air springs; preloaded to carry the corner's load at design height
    damper_tables: tuple | None = None  # per corner (compression rate [m/s], force [N]) points
    corner_loads: tuple[float, float, float, float] | None = None  # design sprung weight per
    # corner [N]; None: the lever rule split by the attachments (static_corner_loads)

    wheels = WHEELS
    dofs = VEHICLE_DOFS

    @property
    def wheelbase(self) -> float:
        return self.l_f + self.l_r

    def spec(self) -> mujoco.MjSpec:
        return vehicle_spec(self)

    def wheel_positions(self) -> dict[str, tuple[float, float]]:
        """(x, y) of each wheel in the vehicle frame [m], by wheel name."""
        return {w: (self.corner_x(k), _SIGN[k] * self.b[k]) for k, w in enumerate(WHEELS)}

    def lags(self) -> dict[str, float]:
        """Each wheel's distance behind the front axle [m]: 0 in front, the wheelbase behind."""
        return {w: 0.0 if k < 2 else self.wheelbase for k, w in enumerate(WHEELS)}

    def suspension(self, wheel: str) -> tuple[float, np.ndarray, np.ndarray]:
        """Wheel ``wheel``'s air spring and damper (Eq 5.3): reference z_axle - z_body at
        zero compression (the design height) [m], spring and damper tables."""
        k = WHEELS.index(wheel)
        h = design_heights(self)
        z_axle = h["front_axle"] if k < 2 else h["rear_axle"]
        return z_axle - (h["cg"] - self.cg_height), self.air_spring(k), self.damper(k)

    def tire(self, wheel: str) -> tuple[float, float]:
        """(K_t [N/m], C_t [N s/m]) of wheel ``wheel``'s tire (Eq 5.2)."""
        k = WHEELS.index(wheel)
        return self.tire_stiffness[k], self.tire_damping[k]

    def static_shares(self) -> dict[str, tuple[float, float]]:
        """Each wheel's share of the sprung weight at rest [N] (``static_corner_loads``) and
        its unsprung mass [kg] (half its axle's), by wheel name."""
        loads = self.static_corner_loads()
        return {w: (float(loads[k]), (self.front_unsprung_mass if k < 2 else self.rear_unsprung_mass) / 2)
                for k, w in enumerate(WHEELS)}

    def accelerometers(self) -> dict[str, tuple[str, ...]]:
        """The vertical accelerations of Table 5-2 by name, each the mean of these
        ``framelinacc`` sensors: the body's and each axle's."""
        return {"sprung": ("acc_body",), "front_unsprung": ("acc_axle_front",), "rear_unsprung": ("acc_axle_rear",)}

    def corner_x(self, k: int) -> float:
        return self.l_f if k < 2 else -self.l_r

    def static_corner_loads(self) -> np.ndarray:
        """Design sprung weight per corner [N]: ``corner_loads``, or the axle share by l_f,
        l_r, split laterally by the moment balance of the attachments (d)."""
        if self.corner_loads is not None:
            return np.array(self.corner_loads)
        g = 9.81
        front = self.sprung_mass * g * self.l_r / self.wheelbase
        rear = self.sprung_mass * g * self.l_f / self.wheelbase
        d = self.d
        return np.array([front * d[1] / (d[0] + d[1]), front * d[0] / (d[0] + d[1]),
                         rear * d[3] / (d[2] + d[3]), rear * d[2] / (d[2] + d[3])])

    def air_spring(self, k: int, deltas=np.linspace(-0.15, 0.12, 28)) -> np.ndarray:
        """(compression [m], force [N]) table of corner k's spring: its ``spring_tables``
        entry or the linear ``spring_rate``, preloaded with the corner's design load, or the
        air spring."""
        w = self.static_corner_loads()[k]
        if self.spring_tables is not None:
            return vehicle_model.preloaded(self.spring_tables[k], w)
        if self.spring_rate is not None:
            return np.column_stack([deltas, w + self.spring_rate[k] * deltas])
        area = w / (self.air_pressure - P_ATM)
        mass = w / 9.81
        stiffness = (2 * np.pi * self.bounce_hz) ** 2 * mass
        volume = self.polytropic * self.air_pressure * area**2 / stiffness
        force = area * (self.air_pressure * (volume / (volume - area * deltas)) ** self.polytropic - P_ATM)
        return np.column_stack([deltas, force])

    def damper(self, k: int) -> np.ndarray:
        """(compression rate [m/s], force [N]) table of corner k's shock absorber."""
        if self.damper_tables is not None:
            return np.array(self.damper_tables[k], dtype=float)
        if self.damper_rate is not None:
            c = self.damper_rate[k]
            return np.array([[-2.0, -2.0 * c], [2.0, 2.0 * c]])
        mass = self.static_corner_loads()[k] / 9.81
        stiffness = (2 * np.pi * self.bounce_hz) ** 2 * mass
        c_comp = 2 * 0.25 * np.sqrt(stiffness * mass) / 1.75  # mean of c and 2.5 c is 25 % critical
        c_reb = 2.5 * c_comp
        v_b = 0.3
        v = np.array([-2.0, -v_b, 0.0, v_b, 2.0])
        f = np.array([-c_reb * v_b - c_reb / 3 * (2.0 - v_b), -c_reb * v_b, 0.0, c_comp * v_b,
                      c_comp * v_b + c_comp / 3 * (2.0 - v_b)])
        return np.column_stack([v, f])


def params(v: Vehicle) -> VehicleParams:
    """The ``VehicleParams`` of a two-axle vehicle: its axles are Eq 5.1's beam axles, or
    independent wheels as one with M_u = m_a and I_u = m_a b^2 (two wheels of m_a / 2 at
    +-b: bounce and roll then decouple into the two wheels exactly). Corners fl, fr, rr, rl
    are the wheels FL, FR, RR, RL."""
    if len(v.axles) != 2:
        raise ValueError(f"{v.source}: {v.name} has {len(v.axles)} axles: VehicleParams are two-axle only "
                         "(``from_file`` builds any vehicle, docs/vehicles.md)")
    front, rear = v.axles
    if front.suspension_height != rear.suspension_height:
        raise ValueError(f"{v.source}: axles[1].suspension_height_m = {rear.suspension_height!r}: the MuJoCo "
                         f"model takes one for both axles, the front's is {front.suspension_height!r}")
    corners = (front.left, front.right, rear.right, rear.left)
    springs = vehicle_model.static_spring_loads(v)
    linear_springs = all(w.spring_table is None for w in corners)
    linear_dampers = all(w.damper_table is None for w in corners)
    return VehicleParams(
        name=v.name, sprung_mass=v.mass, pitch_inertia=v.pitch_inertia, roll_inertia=v.roll_inertia,
        front_unsprung_mass=front.mass, rear_unsprung_mass=rear.mass,
        front_axle_roll_inertia=_axle_roll_inertia(v, front), rear_axle_roll_inertia=_axle_roll_inertia(v, rear),
        l_f=front.x, l_r=-rear.x,
        d=tuple(w.spring_y for w in corners), b=tuple(w.wheel_y for w in corners),
        tire_stiffness=tuple(w.tire_stiffness for w in corners), tire_damping=tuple(w.tire_damping for w in corners),
        aux_pitch_stiffness=v.aux_pitch_stiffness, aux_pitch_damping=v.aux_pitch_damping,
        aux_roll_stiffness=(front.aux_roll_stiffness, rear.aux_roll_stiffness),
        aux_roll_damping=(front.aux_roll_damping, rear.aux_roll_damping),
        wheel_radius=v.wheel_radius, suspension_height=front.suspension_height, cg_height=v.cg_height,
        spring_rate=tuple(w.spring_stiffness for w in corners) if linear_springs else None,
        spring_tables=None if linear_springs else tuple(map(vehicle_model.spring_table, corners)),
        damper_rate=tuple(w.damper_damping for w in corners) if linear_dampers else None,
        damper_tables=None if linear_dampers else tuple(map(vehicle_model.damper_table, corners)),
        corner_loads=tuple(springs[w.name] for w in corners),
    )


def from_file(v: Vehicle):
    """The MuJoCo vehicle model of a file vehicle: with two axles its ``VehicleParams``
    (the thesis's builder: the bus and car bit for bit as before vehicle files), with three
    an ``AxleVehicle``."""
    return params(v) if len(v.axles) == 2 else AxleVehicle(v)


def _axle_roll_inertia(v: Vehicle, a: Axle) -> float:
    if a.suspension == "beam":
        return a.roll_inertia
    if a.left.wheel_y != a.right.wheel_y:
        raise ValueError(f"{v.source}: axles ({a.name}) wheel_y_m: the MuJoCo model's equivalent of independent "
                         f"wheels needs them symmetric, not {a.left.wheel_y!r} / {a.right.wheel_y!r}")
    return a.mass * a.left.wheel_y**2  # 2 (m_a / 2) b^2


TRANSIT_BUS = params(load(asset_path("vehicles/bus.toml")))
"""The transit bus of Table E-2 (``assets/vehicles/bus.toml``)."""

PASSENGER_CAR = params(load(asset_path("vehicles/car.toml")))
"""A passenger car from Project Chrono's Sedan (``assets/vehicles/car.toml``)."""


def design_heights(p: VehicleParams) -> dict:
    """Design z of the axles and the body CG above the wheel bases (plate tops) [m]: the
    tires deflected by their static loads, the suspension at its design height."""
    loads = p.static_corner_loads()
    g = 9.81
    defl_f = (0.5 * (loads[0] + loads[1]) + p.front_unsprung_mass * g / 2) / p.tire_stiffness[0]
    defl_r = (0.5 * (loads[2] + loads[3]) + p.rear_unsprung_mass * g / 2) / p.tire_stiffness[2]
    z_f, z_r = p.wheel_radius - defl_f, p.wheel_radius - defl_r
    # body attachments sit suspension_height above their axle; the CG between them
    z_cg = (p.l_r * z_f + p.l_f * z_r) / p.wheelbase + p.suspension_height + p.cg_height
    return {"front_axle": z_f, "rear_axle": z_r, "cg": z_cg}


def vehicle_spec(p: VehicleParams) -> mujoco.MjSpec:
    """The vehicle's bodies, joints, sites and auxiliary torques (Eq 5.6), its wheel bases
    at z = 0. The suspension elements and tires are plugin instances that name sites, so
    they are added to the final spec (``add_suspension``, ``add_tires``), after any attach."""
    spec = mujoco.MjSpec.from_file(str(asset_path("transit_bus.xml")))
    h = design_heights(p)
    body = spec.body("body")
    body.pos = [0.0, 0.0, h["cg"]]
    body.mass = p.sprung_mass
    body.inertia = [p.roll_inertia, p.pitch_inertia, p.pitch_inertia + p.roll_inertia]
    for axle, x, z, m, i in (("axle_front", p.l_f, h["front_axle"], p.front_unsprung_mass, p.front_axle_roll_inertia),
                             ("axle_rear", -p.l_r, h["rear_axle"], p.rear_unsprung_mass, p.rear_axle_roll_inertia)):
        a = spec.body(axle)
        a.pos = [x, 0.0, z]
        a.mass = m
        a.inertia = [i, 0.1 * i, i]
    for k, c in enumerate(CORNERS):
        spec.site(f"body_{c}").pos = [p.corner_x(k), _SIGN[k] * p.d[k], -p.cg_height]
        spec.site(f"axle_{c}").pos = [0.0, _SIGN[k] * p.b[k], 0.0]
        spec.site(f"wheel_{c}").pos = [0.0, _SIGN[k] * p.b[k], 0.0]
    pitch = spec.joint("pitch")
    pitch.stiffness = [p.aux_pitch_stiffness, 0.0, 0.0]  # T_ap of Eq 5.6
    pitch.damping = [p.aux_pitch_damping, 0.0, 0.0]
    for joint, k_ar, c_ar in (("front_roll", p.aux_roll_stiffness[0], p.aux_roll_damping[0]),
                              ("rear_roll", p.aux_roll_stiffness[1], p.aux_roll_damping[1])):
        tendon = spec.add_tendon(name=f"aux_{joint}", stiffness=[k_ar, 0.0, 0.0], damping=[c_ar, 0.0, 0.0])
        tendon.wrap_joint(joint, 1.0)  # T_ar = K_ar (phi_u - phi) + C_ar (phi_u' - phi')
        tendon.wrap_joint("roll", -1.0)
        tendon.springlength = [0.0, 0.0]
    return spec


_SIGN = (1, -1, -1, 1)  # left corners at +y


def add_suspension(spec: mujoco.MjSpec, p, prefix: str = "") -> None:
    """The vehicle model ``p``'s spring/damper elements (Eq 5.3), one per wheel, zero
    compression at design height."""
    for w in p.wheels:
        c = w.lower()
        reference, spring, damper = p.suspension(w)
        attach_suspension(spec, f"suspension_{c}", f"{prefix}body_{c}", f"{prefix}axle_{c}",
                          reference=reference, spring=spring, damper=damper)


def add_tires(spec: mujoco.MjSpec, p, base_sites: dict, prefix: str = "") -> None:
    """Linear tires (Eq 5.2, compressive positive) from each wheel site of the vehicle
    model ``p`` to the base site ``base_sites[wheel]`` (a load plate or a road-following
    base) at wheel-radius rest."""
    for w in p.wheels:
        kt, ct = p.tire(w)
        attach_suspension(spec, f"tire_{w.lower()}", f"{prefix}wheel_{w.lower()}", base_sites[w],
                          reference=-p.wheel_radius, spring=[(-1.0, -kt), (1.0, kt)],
                          damper=[(-10.0, -10 * ct), (10.0, 10 * ct)])


def vertical_acceleration_address(model: mujoco.MjModel, sensor: str) -> int:
    """sensordata address of the vertical (world z) value of the vehicle's ``framelinacc``
    sensor ``sensor`` (``acc_body``, ``acc_axle_front``, ``acc_spindle_fl``, ...; prefixed
    on a rig), whose three values are the world-frame x, y, z [m/s^2], gravity included."""
    return int(model.sensor(sensor).adr[0]) + 2


def on_road_spec(p, timestep: float = 2e-4) -> mujoco.MjSpec:
    """The vehicle model ``p`` on the road (Sec. 5.5): its tire bases ``base_<wheel>`` are
    mocap bodies that follow the road profile kinematically (set ``data.mocap_pos``).
    Mocap bodies carry no velocity, so the tire damping sees the wheel's velocity only,
    C_t (0 - z_u'); the road's share of Eq 5.2's C_t (x_p' - z_u'), C_t x_p', comes from
    an actuator per wheel, ``road_damping_<wheel>``, a vertical force [N] on the wheel
    centre (its ctrl; ``road_damping``). It matters for stiffly damped tires: the truck's
    C_t = 9221 N s/m at 0.2 m/s is 1.8 kN, where the bus's 75-150 N s/m give tens of newtons."""
    spec = p.spec()
    spec.option.timestep = timestep
    add_suspension(spec, p)
    bases = {}
    for w, (x, y) in p.wheel_positions().items():
        c = w.lower()
        base = spec.worldbody.add_body(name=f"base_{c}", pos=[x, y, 0.0], mocap=True)
        base.add_site(name=f"ground_{c}", pos=[0.0, 0.0, 0.0])
        bases[w] = f"ground_{c}"
        # along the unrotated base's z (refsite): world z at the wheel centre, force = ctrl
        spec.add_actuator(name=f"road_damping_{c}", trntype=mujoco.mjtTrn.mjTRN_SITE, target=f"wheel_{c}",
                          refsite=f"ground_{c}", gear=[0, 0, 1, 0, 0, 0])
    add_tires(spec, p, bases)
    return spec


def road_damping(p, road_velocity: np.ndarray, wheels: tuple[str, ...]) -> np.ndarray:
    """The ``road_damping_<wheel>`` forces [N] of the vehicle model ``p`` on the road
    (``on_road_spec``) for the road's vertical velocities [m/s] under ``wheels``, (wheels,
    steps): C_t x_p' (Eq 5.2), the tires' damping being linear."""
    return np.stack([p.tire(w)[1] * v for w, v in zip(wheels, road_velocity)])


@dataclass(frozen=True)
class VehicleOnRoad:
    """A bundled-model handle for ``on_road_spec``."""

    vehicle: VehicleParams | AxleVehicle
    timestep: float = 2e-4

    def model(self) -> mujoco.MjModel:
        return on_road_spec(self.vehicle, self.timestep).compile()


def rollout_on_road(p, wheel_inputs, t_end: float, consume, timestep: float = 2e-4,
                    chunk_s: float | None = None, wheels: tuple[str, ...] | None = None) -> mujoco.MjModel:
    """Drives the vehicle model ``p`` on the road (``on_road_spec``) with the wheel-base
    elevations of ``wheel_inputs(t, 2)`` (a ``roadsim.roads.drive.Drive`` or
    ``road_profile.WheelInputs``: rows z and z', one column per wheel of ``wheels``, default
    the vehicle's ``wheels``, the bus's FL, FR, RR, RL; each wheel's input already delayed
    by its ``lags()``; z relative to t = 0, each held over its step) for t_end [s] from
    static equilibrium, natively (``mujoco.rollout`` with the mocap positions and the
    ``road_damping`` forces of z' as controls), ``chunk_s`` [s] at a time (None: at once):
    ``consume(model, sensordata)`` gets each chunk's sensors after each step (see
    ``model.sensor``). Returns the model."""
    from mujoco import rollout

    spec = on_road_spec(p, timestep)
    model = spec.compile()
    data = mujoco.MjData(model)
    equilibrium.solve(model, data, p.dofs)
    n = int(round(t_end / timestep))
    chunk = n if chunk_s is None else max(1, int(round(chunk_s / timestep)))
    z0 = wheel_inputs(np.zeros(1), 1)[0][:, 0]
    wheels = p.wheels if wheels is None else wheels
    mocap_ids = [model.body(f"base_{w.lower()}").mocapid[0] for w in wheels]
    dampers = [model.actuator(f"road_damping_{w.lower()}").id for w in wheels]
    rest = data.mocap_pos.copy()
    spec_ctrl = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS  # the control: ctrl, then mocap
    physics = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, physics))
    mujoco.mj_getState(model, data, state, physics)
    for k in range(0, n, chunk):
        steps = np.arange(k, min(n, k + chunk))
        z = wheel_inputs(steps * timestep, 2)  # held over each step, (2 derivatives, wheels, steps)
        mocap = np.tile(rest, (steps.size, 1, 1))
        for w, m in enumerate(mocap_ids):
            mocap[:, m, 2] = z[0, w] - z0[w]  # relative to t = 0
        ctrl = np.zeros((steps.size, model.nu))
        ctrl[:, dampers] = road_damping(p, z[1], wheels).T
        control = np.concatenate([ctrl, mocap.reshape(steps.size, -1)], axis=1)
        states, sensordata = rollout.rollout(model, data, state, control[None], control_spec=spec_ctrl)
        consume(model, sensordata[0])
        state = states[0, -1]
    return model


def run_on_road(p, wheel_inputs, t_end: float, timestep: float = 2e-4, wheels: tuple[str, ...] | None = None):
    """``rollout_on_road`` at once. Returns (t, sensordata, model): sensordata[k] are the
    sensors after step k, at t[k] = (k + 1) timestep."""
    chunks = []
    model = rollout_on_road(p, wheel_inputs, t_end, lambda _, sensors: chunks.append(sensors), timestep,
                            wheels=wheels)
    sensordata = np.concatenate(chunks)
    return np.arange(1, len(sensordata) + 1) * timestep, sensordata, model
