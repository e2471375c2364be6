"""The native inner loops (plugin) against their Python reference laws (controllers/),
sample by sample on the four-poster with the bus, and their config checks."""

import mujoco
import numpy as np
import pytest

from roadsim.assets import four_poster
from roadsim.assets.vehicles import CORNERS
from roadsim.controllers import Measurement
from roadsim.runs import road_evaluation as rev
from roadsim.roads.road_profile import WheelInputs, load
from roadsim.hydraulics import ROAD_SIMULATOR_ACTUATOR, ServoActuators
from roadsim.setups import axle_controllers

DT = 2e-4


def _python_vs_native(kind, rate_hz, steps, hold=1):
    """Runs the native loop; at each step the Python controller (built with the same gains)
    computes its current from the same measurement. The reference is written every
    ``hold`` steps and propagated by the plugin as a cubic in between; Python gets the
    same cubic. Returns (python, native) currents, (steps, 4)."""
    front, rear = axle_controllers(kind, rate_hz=rate_hz)
    rig = four_poster.FourPosterRig(controllers=(front, front, rear, rear))
    model = rig.model()
    data = mujoco.MjData(model)
    four_poster.reset(model, data)
    act = ServoActuators(model)
    py_front, py_rear = axle_controllers(kind, rate_hz=rate_hz)
    inputs = WheelInputs(load("default"), 35 * rev.MPH, rig.vehicle.lags())
    z0 = inputs(np.zeros(1))[0][:, 0]
    tires = np.array([model.sensor(f"tire_{c}_suspension").adr[0] for c in CORNERS])
    k_tire = np.array(rig.vehicle.tire_stiffness)
    py, nat = np.zeros((steps, 4)), np.zeros((steps, 4))
    for k in range(steps):
        t = data.time
        if k % hold == 0:
            t_ref = t
            r0 = inputs(np.array([t]))[:, :, 0]
            r0[0] -= z0
            data.userdata[:] = np.column_stack([np.full(4, t), r0.T]).ravel()
        tau = t - t_ref
        ref = np.array([r0[0] + tau * (r0[1] + tau * (r0[2] / 2 + tau * r0[3] / 6)),
                        r0[1] + tau * (r0[2] + tau * r0[3] / 2), r0[2] + tau * r0[3], r0[3]])
        mujoco.mj_forward(model, data)  # sensors at the step's start; the loop is unaffected
        p, spool = act.chamber_pressures(data), act.spool(data)
        tire = data.sensordata[tires[:, None] + np.arange(3)]
        m = Measurement(x_p=act.piston_positions(data), v_p=act.piston_velocities(data),
                        a_p=data.qacc[:4].copy(), p_b=p[:, 0], p_t=p[:, 1], load_force=tire[:, 2],
                        load_force_rate=k_tire * tire[:, 1], x_v=spool[:, 0], v_v=spool[:, 1])
        for ctrl, idx in ((py_front, [0, 1]), (py_rear, [2, 3])):
            py[k, idx] = ctrl(t, m.select(idx), ref[:, idx])
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        nat[k] = act.valve_currents(data)
    return py, nat


@pytest.mark.parametrize("kind", ["nlc", "nlc_valve", "pid_dp"])
def test_native_loop_equals_the_python_law_at_every_sample(kind):
    py, nat = _python_vs_native(kind, 1 / DT, 600, hold=5)
    scale = np.max(np.abs(py))
    assert scale > 1e-4  # the loops work, not idle
    np.testing.assert_allclose(nat, py, rtol=0, atol=1e-9 * scale)


def test_native_loop_samples_and_holds_on_the_controller_grid():
    py, nat = _python_vs_native("pid_dp", 1000.0, 100)
    np.testing.assert_allclose(nat, py, rtol=0, atol=1e-12)
    changes = np.flatnonzero(np.any(np.diff(nat, axis=0) != 0, axis=1)) + 1
    assert np.all(changes % 5 == 0)  # 1 kHz on a 5 kHz step: a new sample every 5th step


def _rig_model(**overrides):
    from roadsim.controllers import native

    front, rear = axle_controllers("nlc", rate_hz=1 / DT)
    cfg = native.loop_config(front, ROAD_SIMULATOR_ACTUATOR, reference_address=0)
    cfg.update(overrides)
    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.hydraulics.mjcf import attach_servo_actuator

    spec = SingleActuatorRig().mechanics_spec()
    spec.nuserdata = 5
    attach_servo_actuator(spec, "piston", ROAD_SIMULATOR_ACTUATOR, "servo", cfg)
    return spec.compile()


@pytest.mark.parametrize("attr, value, message", [
    ("controller", "lqg", "'controller' = 'lqg' is not one of"),
    ("controller_gains", "1 2", "controller_gains"),
    ("controller_gains", "1e9 1 1", "k3 k2 > k1"),
    ("controller_reference", "3", "controller_reference"),
    ("controller_rate", "-5", "controller_rate"),
    ("controller_rate", "1e9", "controller_rate"),
    ("controller_rate", "1e-9", "controller_rate"),
    ("controller_rate", "3000", "3000 Hz must divide the physics rate 1 / timestep = 10000 Hz"),
    ("controller_rate", "0x10", "'controller_rate' = '0x10' is not a finite decimal number"),
    ("controller_gains", "0x10 1 1", "decimal"),
    ("controller_load_site", "nowhere", "names no site"),
    ("nominal_bulk_modulus", "0", "nominal_bulk_modulus"),
])
def test_bad_loop_config_is_refused_with_the_attribute_named(attr, value, message):
    with pytest.raises(ValueError, match=message):
        _rig_model(**{attr: value})


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_reference_closes_the_valve_with_its_own_fault(bad):
    model = _rig_model()
    data = mujoco.MjData(model)
    act = ServoActuators(model)
    data.userdata[:] = [0.0, 0.01, 0.0, 0.0, 0.0]  # a 10 mm step: the loop drives the valve
    for _ in range(20):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    assert abs(act.valve_currents(data)[0]) > 1e-4
    data.userdata[1] = bad
    for _ in range(5):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    assert act.valve_currents(data)[0] == 0.0
    assert act.faults(data) == {"servo": ["non_finite_reference"]}
