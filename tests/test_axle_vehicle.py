"""The N-axle MuJoCo vehicle (``assets.axle_vehicle``): its poles are those of the linear
model of Eq 5.1-5.6 for beam axles and independent wheels, it stands where the thesis's
builder stands the bus, and on the road each axle meets the road by its lag."""

import mujoco
import numpy as np
import pytest

from roadsim.assets import catalog, equilibrium, vehicle_model
from roadsim.assets.axle_vehicle import AxleVehicle
from roadsim.assets.vehicles import from_file, on_road_spec, params, run_on_road

G = 9.81


def _standing(p, timestep=1e-5):
    model = on_road_spec(p, timestep).compile()
    data = mujoco.MjData(model)
    equilibrium.solve(model, data, p.dofs)
    return model, data


@pytest.mark.parametrize("name", ["truck3", "bus", "car"])
def test_poles_are_those_of_the_linear_model(name):
    """The car's independent wheels included; overdamped DOFs have real poles, so the
    underdamped (complex) ones are compared."""
    v = catalog.VEHICLES[name]
    lm = vehicle_model.linear_model(v)
    n = len(lm.dofs)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(lm.mass, lm.stiffness), -np.linalg.solve(lm.mass, lm.damping)]])
    ev = np.linalg.eigvals(a)
    ev = ev[ev.imag > 1e-6]
    expected = ev[np.argsort(np.abs(ev))]
    model, data = _standing(AxleVehicle(v))
    assert model.nv == n
    np.testing.assert_allclose(vehicle_model.mujoco_poles(model, data), expected, rtol=0.01)


def test_on_the_bus_it_stands_as_the_thesis_builder():
    bus = catalog.VEHICLES["bus"]
    new, thesis = (_standing(p, 2e-4) for p in (AxleVehicle(bus), params(bus)))
    for w in ("FL", "FR", "RL", "RR"):
        tires = [data.sensor(f"tire_{w.lower()}_suspension").data[2] for _, data in (new, thesis)]
        assert tires[0] == pytest.approx(tires[1], rel=1e-6)


def test_two_axle_files_keep_the_thesis_builder():
    assert from_file(catalog.VEHICLES["bus"]) == params(catalog.VEHICLES["bus"])
    assert isinstance(from_file(catalog.VEHICLES["truck3"]), AxleVehicle)


class _Wave:
    """A road z(x) = a sin(2 pi x / lam) at speed v, each wheel delayed by its lag [m]."""

    def __init__(self, lags, amplitude, wavelength, speed):
        self.lags, self.a, self.k, self.v = np.array(list(lags.values())), amplitude, 2 * np.pi / wavelength, speed

    def __call__(self, t, derivatives=4):
        t = np.asarray(t, dtype=float)
        z = self.a * np.sin(self.k * (self.v * t[None, :] - self.lags[:, None]))
        return np.broadcast_to(z, (derivatives,) + z.shape).copy()


def test_on_the_road_each_axle_meets_the_road_by_its_lag():
    truck = from_file(catalog.VEHICLES["truck3"])
    lags = truck.lags()
    assert lags == pytest.approx({"FL": 0.0, "FR": 0.0, "ML": 3.8, "MR": 3.8, "RL": 5.2, "RR": 5.2})
    t, s, model = run_on_road(truck, _Wave(lags, 0.0, 100.0, 10.0), 0.5)
    acc = model.sensor("acc_body").adr[0]
    assert np.abs(s[:, acc + 2] - G).max() < 1e-6  # flat: nothing moves
    # 0.05 Hz waves, far below the bounce: the body follows the road, each axle by its lag
    wave = _Wave(lags, 0.02, 200.0, 10.0)
    t, s, model = run_on_road(truck, wave, 25.0, wheels=tuple(lags))
    late = t > 5.0
    for a in ("front", "middle", "rear"):
        model.sensor(f"acc_axle_{a}")  # each beam axle's accelerometer, named by the axle
    pos = model.sensor("pos_body").adr[0]
    z = s[late, pos + 2] - s[0, pos + 2]
    assert np.ptp(z) == pytest.approx(0.04, rel=0.03)
    # the CG (x = 0) rides the road where it is, lagging the front axle by its x (each
    # wheel's input taken relative to t = 0)
    x_f = truck.vehicle.axles[0].x
    expected = wave.a * (np.sin(wave.k * (wave.v * t[late] - x_f)) - np.sin(-wave.k * x_f))
    assert np.max(np.abs(z - expected)) < 0.02 * wave.a
