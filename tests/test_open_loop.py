"""Velocity source, blocked-actuator natural frequency and leakage creep (Sec. 3.4.1, Eq 3.38)."""

import dataclasses

import numpy as np
import pytest

from roadsim.assets.single_actuator import SingleActuatorRig, canonical, frictionless
from roadsim.experiments import open_loop_step
from roadsim.hydraulics import open_loop
from roadsim.hydraulics.parameters import FrictionParams


@pytest.mark.parametrize("current", open_loop_step.CURRENTS)
def test_steady_velocity_matches_orifice_flow_prediction(current):
    rig = SingleActuatorRig()
    _, v_ss = open_loop_step.current_step(rig, current)
    predicted = open_loop.predicted_velocity(rig, current, v_guess=v_ss)
    assert v_ss == pytest.approx(predicted, rel=1e-3)  # Eq 4.23 without leakage: 0.28 % off at 10 mA


@pytest.mark.parametrize("current", [10e-3, -50e-3])
def test_canonical_plant_steady_velocity_matches_prediction(current):
    # matched orifices, no friction: the plant other simulators are compared on
    rig = canonical(SingleActuatorRig())
    assert len(set(rig.params.valve.kv)) == 1 and rig.params.friction == FrictionParams(smoothing=0.0)
    _, v_ss = open_loop_step.current_step(rig, current)
    assert v_ss == pytest.approx(open_loop.predicted_velocity(rig, current), rel=1e-3)


def test_velocity_prediction_reduces_to_matched_valve_formula():
    # matched orifices, no leakage: C_v,eff = C_v, v = C_v i sqrt((p_S - p_R - p_L)/2) / A (Eq 4.23)
    rig = SingleActuatorRig()
    valve = dataclasses.replace(rig.params.valve, kv=(rig.params.valve.kv[0],) * 4)
    rig = dataclasses.replace(rig, params=rig.params.replace(friction=FrictionParams(), valve=valve,
                                                             leakage_internal=0.0))
    p = rig.params
    p_l = rig.piston_mass * rig.gravity / p.area_bottom
    i = 0.02
    expected = valve.cv[0] * i * np.sqrt((p.supply_pressure - p.return_pressure - p_l) / 2) / p.area_bottom
    assert open_loop.predicted_velocity(rig, i) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("fraction", [0.0, 0.4, -0.4])
def test_blocked_natural_frequency(fraction):
    rig = SingleActuatorRig()
    x = fraction * rig.params.stroke / 2
    measured, _ = open_loop_step.measured_natural_frequency(rig, x)
    assert measured == pytest.approx(open_loop.natural_frequency_hz(rig.params, rig.piston_mass, x), rel=0.005)


def test_leakage_creep_rate():
    # valve closed, constant load: q_i = C_L p_L leaks bottom -> top, the piston sinks at
    # v = -C_L p_L / A with A p_L = m g + F_load + F_f(v)
    rig = frictionless(SingleActuatorRig())
    load = 2000.0  # N, pushing down
    p = rig.params
    p_l = (rig.piston_mass * rig.gravity + load) / p.area_bottom
    rig = dataclasses.replace(rig, params=p.replace(initial_load_pressure=p_l))
    traj = rig.simulate(lambda t: 0.0, 0.5, external_force=lambda t: -load)
    tail = traj.t > 0.3
    creep = np.polyfit(traj.t[tail], traj.x_p[tail], 1)[0]
    assert creep == pytest.approx(-p.leakage_internal * p_l / p.area_bottom, rel=0.05)
