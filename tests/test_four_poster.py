"""The transit bus on the four-post rig: equilibrium, modes against an independent
linearization of Eq 5.1-5.6, composition, and holding still under hydraulic control."""

import mujoco
import numpy as np
import pytest

from roadsim.assets import catalog, equilibrium, vehicle_model
from roadsim.assets.four_poster import FourPosterRig, reset
from roadsim.assets.vehicles import (
    CORNERS,
    PASSENGER_CAR,
    TRANSIT_BUS,
    VEHICLE_DOFS,
    on_road_spec,
)
from roadsim.controllers import Measurement, PIDDeltaP
from roadsim.hydraulics import ROAD_SIMULATOR_ACTUATOR, ServoActuators

G = 9.81


@pytest.fixture(scope="module")
def rig():
    model = FourPosterRig().model()
    data = mujoco.MjData(model)
    currents = reset(model, data)
    return model, data, currents


def _tires(data):
    return np.array([data.sensor(f"tire_{c}_suspension").data for c in CORNERS])


def test_static_axle_loads(rig):
    model, data, _ = rig
    p = TRANSIT_BUS
    tires = _tires(data)
    front, rear = tires[:2, 2].sum() / G, tires[2:, 2].sum() / G
    assert front == pytest.approx(p.sprung_mass * p.l_r / p.wheelbase + p.front_unsprung_mass, rel=0.005)
    assert rear == pytest.approx(p.sprung_mass * p.l_f / p.wheelbase + p.rear_unsprung_mass, rel=0.005)
    # tire deflections: each the linear law of Eq 5.2, and on average the axle's share
    np.testing.assert_allclose(tires[:, 0] * np.array(p.tire_stiffness), tires[:, 2], rtol=1e-9)
    assert tires[:2, 0].mean() == pytest.approx(front * G / (2 * p.tire_stiffness[0]), rel=0.005)
    assert np.max(np.abs(data.qacc[[model.joint("vehicle/" + n).dofadr[0] for n in VEHICLE_DOFS]])) < 1e-6


def test_posts_stand_under_the_wheels(rig):
    model, data, _ = rig
    for w, (x, y) in TRANSIT_BUS.wheel_positions().items():
        plate = data.site(f"plate_{w.lower()}").xpos
        wheel = data.site(f"vehicle/wheel_{w.lower()}").xpos
        assert plate[:2] == pytest.approx([x, y]) and wheel[:2] == pytest.approx([x, y], abs=1e-3)


def test_modes_match_the_independent_linearization_of_eq_5_1():
    model = on_road_spec(TRANSIT_BUS).compile()
    data = mujoco.MjData(model)
    equilibrium.solve(model, data, VEHICLE_DOFS)
    modes = vehicle_model.modes(catalog.VEHICLES["bus"])
    mujoco_poles = vehicle_model.mujoco_poles(model, data)
    assert len(modes) == len(mujoco_poles) == 7
    np.testing.assert_allclose(np.abs(mujoco_poles) / (2 * np.pi), [m.frequency_hz for m in modes], rtol=0.01)
    zeta = -mujoco_poles.real / np.abs(mujoco_poles)
    np.testing.assert_allclose(zeta, [m.damping_ratio for m in modes], rtol=0.02)
    # plausibility: body bounce about 1-1.5 Hz, wheel hop about 8-12 Hz
    f = {m.name: m.frequency_hz for m in modes}
    assert 1.0 <= f["bounce"] <= 1.5
    assert all(8.0 <= f[h] <= 12.0 for h in ("front_hop", "rear_hop"))


def test_rig_holds_the_bus_at_rest_for_ten_seconds(rig):
    model, data0, currents = rig
    data = mujoco.MjData(model)
    reset(model, data)
    act = ServoActuators(model)
    loop = PIDDeltaP(ROAD_SIMULATOR_ACTUATOR, 1 / model.opt.timestep, k_p=0.5)  # 0.5 A/m, 5 kHz
    n = int(round(10.0 / model.opt.timestep))
    zero, ref = np.zeros(4), np.zeros((4, 4))
    x_min, x_max = np.full(4, np.inf), np.full(4, -np.inf)
    p_min, p_max = np.inf, -np.inf
    for k in range(n):
        p = act.chamber_pressures(data)
        m = Measurement(x_p=act.piston_positions(data), v_p=act.piston_velocities(data), a_p=zero,
                        p_b=p[:, 0], p_t=p[:, 1], load_force=zero, load_force_rate=zero)
        act.set_currents(data, currents + loop(k * model.opt.timestep, m, ref))
        mujoco.mj_step(model, data)
        x = data.qpos[:4]
        x_min, x_max = np.minimum(x_min, x), np.maximum(x_max, x)
        p_min, p_max = min(p_min, p.min()), max(p_max, p.max())
    assert np.all(x_max - x_min < 5e-5)
    assert np.isfinite(p_min) and 0 <= p_min and p_max <= ROAD_SIMULATOR_ACTUATOR.supply_pressure
    assert act.faults(data) == {}


def test_a_passenger_car_goes_on_the_same_rig():
    model = FourPosterRig(vehicle=PASSENGER_CAR).model()
    data = mujoco.MjData(model)
    reset(model, data)
    p = PASSENGER_CAR
    for w, (x, y) in p.wheel_positions().items():
        assert data.site(f"plate_{w.lower()}").xpos[:2] == pytest.approx([x, y])
    total = sum(data.sensor(f"tire_{c}_suspension").data[2] for c in CORNERS) / G
    assert total == pytest.approx(p.sprung_mass + p.front_unsprung_mass + p.rear_unsprung_mass, rel=1e-6)
    for _ in range(2000):  # 0.4 s with the valves at their rest opening: nothing moves
        mujoco.mj_step(model, data)
    assert np.max(np.abs(data.qpos)) < 1e-3


def test_acceleration_sensors_read_proper_acceleration_at_rest(rig):
    model, data, _ = rig
    for name in ("acc_body", "acc_axle_front", "acc_spindle_fl"):
        # like an accelerometer, framelinacc reads a - g: +g upward at rest
        assert data.sensor("vehicle/" + name).data == pytest.approx([0.0, 0.0, G], abs=1e-6)


class _Road:
    """Wheel inputs of a road z(x) = a sin(2 pi x / lam) under all four wheels alike."""

    def __init__(self, amplitude, wavelength, speed):
        self.a, self.k, self.v = amplitude, 2 * np.pi / wavelength, speed

    def __call__(self, t, derivatives=4):  # z in every derivative's row: only z is read
        t = np.asarray(t, dtype=float)
        z = self.a * np.sin(self.k * self.v * t)
        return np.broadcast_to(z, (derivatives, 4) + t.shape).copy()


def test_on_the_road_the_body_rides_long_waves_one_to_one():
    from roadsim.assets.vehicles import run_on_road

    flat_t, flat, model = run_on_road(TRANSIT_BUS, _Road(0.0, 100.0, 10.0), 1.0)
    acc = model.sensor("acc_body").adr[0]
    assert np.abs(flat[:, acc + 2] - G).max() < 1e-6  # nothing moves on a flat road
    # 0.05 Hz waves, far below the 1.1 Hz bounce: the body follows the road
    t, s, model = run_on_road(TRANSIT_BUS, _Road(0.02, 200.0, 10.0), 20.0)
    pos = model.sensor("pos_body").adr[0]
    z = s[:, pos + 2] - s[0, pos + 2]
    assert np.ptp(z[t > 5.0]) == pytest.approx(0.04, rel=0.03)


def test_plain_rig_is_the_same_mechanics_on_native_springs():
    """The benchmarks' baseline: the rig's bodies and joints without plugins; at rest its
    tire springs carry the vehicle's weight."""
    rig = FourPosterRig()
    plain, full = rig.plain_model(), rig.model()
    assert plain.nplugin == 0 and (plain.nbody, plain.nv, plain.nu) == (full.nbody, full.nv, full.nu)
    assert np.allclose(plain.body_mass, full.body_mass)
    data = mujoco.MjData(plain)
    mujoco.mj_step(plain, data, nstep=int(6.0 / plain.opt.timestep))
    tires = [plain.tendon(f"tire_{c}").id for c in CORNERS]
    carried = np.sum(plain.tendon_stiffness[tires] * (plain.tendon_lengthspring[tires, 0] - data.ten_length[tires]))
    weight = (TRANSIT_BUS.sprung_mass + TRANSIT_BUS.front_unsprung_mass + TRANSIT_BUS.rear_unsprung_mass) * G
    assert carried == pytest.approx(weight, rel=0.01)
