"""Facts of the NumPy reference: the controller forms agree with the chamber model."""

import numpy as np
import pytest

from roadsim.hydraulics import TEST_ACTUATOR, ROAD_SIMULATOR_ACTUATOR, load_pressure
from roadsim.hydraulics.chamber import piston_force, pressure_rates
from roadsim.hydraulics.orifice_flow import port_flows, signed_root


def _critically_centred(params):
    import dataclasses
    v = params.valve
    return params.replace(valve=dataclasses.replace(v, kv=(v.kv[0],) * 4, lap=(0.0,) * 4,
                                                    transition_pressure=1e-9))


@pytest.mark.parametrize("params", [TEST_ACTUATOR, ROAD_SIMULATOR_ACTUATOR])
@pytest.mark.parametrize("current", [0.3, -0.7])
def test_force_rate_is_f_plus_g_times_current(params, current):
    # Eq 4.6: dF_p/dt from the chamber model (Eq 3.36-3.40, static valve) = f_F + g_F i
    p = _critically_centred(params)
    i = current * p.valve.current_max
    x, v, p_b, p_t = 0.012, -0.05, 9.1e6, 4.3e6
    q_b, q_t = port_flows(p.valve, p.valve.gain * i, p_b, p_t, p.supply_pressure, p.return_pressure)
    dp_b, dp_t = pressure_rates(p, x, v, p_b, p_t, q_b, q_t)
    expected = p.area_bottom * dp_b - p.area_top * dp_t
    got = (load_pressure.f_force(p, x, v, p_b, p_t)
           + load_pressure.g_force(p, x, p_b, p_t, np.sign(i), p.valve.cv[0]) * i)
    assert got == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("current", [0.4, -0.4])
def test_load_pressure_form_matches_chamber_form(current):
    # Eq 4.21-4.23 with Eq 4.19-4.20: dp_L/dt equals dp_b/dt - dp_t/dt
    p = _critically_centred(ROAD_SIMULATOR_ACTUATOR)
    i = current * p.valve.current_max
    x, v, p_l = -0.03, 0.2, 3.0e6
    p_b, p_t = load_pressure.chamber_pressures_from_load(p, p_l)
    q_b, q_t = port_flows(p.valve, p.valve.gain * i, p_b, p_t, p.supply_pressure, p.return_pressure)
    dp_b, dp_t = pressure_rates(p, x, v, p_b, p_t, q_b, q_t)
    got = (load_pressure.f_load_pressure(p, x, v, p_l)
           + load_pressure.g_load_pressure(p, x, p_l, np.sign(i), p.valve.cv[0]) * i)
    assert got == pytest.approx(dp_b - dp_t, rel=1e-12)
    assert p_b - p_t == pytest.approx(p_l)
    assert piston_force(p, p_b, p_t) == pytest.approx(p.area_bottom * p_l)


@pytest.mark.parametrize("i_vo", [0.0, 3e-3, -5e-3])
def test_linearization_matches_finite_differences(i_vo):
    p = ROAD_SIMULATOR_ACTUATOR
    cv, mass, visc, k_l, b_l = p.valve.cv[0], 63.5, 2000.0, 1e6, 150.0
    op = np.array([0.01, 0.05, 2.0e6])

    def rhs(state, i):  # Eq D.1-D.3 with viscous friction and the load of D.5
        x, v, p_l = state
        root = np.sqrt((p.supply_pressure - p.return_pressure) / 2) * np.sqrt(
            1 - p_l / (p.supply_pressure - p.return_pressure) * np.sign(i if i != 0 else 1.0))
        return np.array([
            v,
            (p.area_bottom * p_l - visc * v - k_l * x - b_l * v) / mass,
            load_pressure.theta(p, x) * (-p.leakage_internal * p_l - p.area_bottom * v + cv * i * root),
        ])

    lin = load_pressure.linearize(p, mass, cv, *op, i_vo, viscous=visc, stiffness=k_l, damping=b_l)
    steps = np.array([1e-7, 1e-6, 1.0])
    jac = np.column_stack([(rhs(op + e * h, i_vo) - rhs(op - e * h, i_vo)) / (2 * h)
                           for e, h in zip(np.eye(3), steps)])
    np.testing.assert_allclose(lin.a, jac, rtol=1e-5, atol=1e-9 * np.abs(jac).max())
    di = 1e-7
    sign = 1.0 if i_vo >= 0 else -1.0
    b = (rhs(op, i_vo + sign * di) - rhs(op, i_vo)) / (sign * di)
    np.testing.assert_allclose(lin.b, b, rtol=1e-5)


def test_linearization_third_row_matches_eq_d8_at_zero_current():
    p = TEST_ACTUATOR
    lin = load_pressure.linearize(p, 11.12, p.valve.cv[0], 0.0, 0.0, 1e6, 0.0)
    th = load_pressure.theta(p, 0.0)
    assert lin.a[2, 2] == pytest.approx(-th * p.leakage_internal)
    assert lin.a[2, 1] == pytest.approx(-th * p.area_bottom)


def test_regularised_root_is_c1_and_exact_outside_transition():
    dpt = 1e4
    x = np.array([dpt * (1 - 1e-9), dpt * (1 + 1e-9)])
    r = signed_root(x, dpt)
    assert r[0] == pytest.approx(r[1], rel=1e-8)
    h = 1e-3
    slope_in = (signed_root(dpt - h, dpt) - signed_root(dpt - 2 * h, dpt)) / h
    slope_out = (signed_root(dpt + 2 * h, dpt) - signed_root(dpt + h, dpt)) / h
    assert slope_in == pytest.approx(slope_out, rel=1e-5)
    assert signed_root(-4e6, dpt) == pytest.approx(-2000.0)
    assert signed_root(0.0, dpt) == 0.0
