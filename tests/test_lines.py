"""Supply and return lines: modal models against the exact four-pole equations, the
plugin's lines against the SciPy reference, ripple, and the volume balance (Sec. 3.2, 3.4.1)."""

import dataclasses

import mujoco
import numpy as np
import pytest
from scipy import optimize, special

from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.experiments import line_frf, open_loop_step
from roadsim.hydraulics import reference
from roadsim.hydraulics.accessor import LINE_MODES_OFFSET, LINE_STATE, ServoActuators
from roadsim.hydraulics.line_modes import FlowOutputModes, PressureOutputModes
from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES
from roadsim.hydraulics.supply_lines import LineSideModel
from roadsim.hydraulics.transmission_line import LineSection, with_dissipation_number

HOSE = LineSection(3.048, 0.0127, 870.0, 44e-6, 238e6)


def test_uncorrected_blocked_line_modes():
    modes = PressureOutputModes(HOSE, 6, "none").modal_poles()
    c, l, dn = HOSE.wave_speed, HOSE.length, HOSE.dissipation_number
    for i, pole in enumerate(modes, start=1):
        w_n = abs(pole)
        assert w_n / (2 * np.pi) == pytest.approx((2 * i - 1) * c / (4 * l), rel=0.005)
        assert -pole.real / w_n == pytest.approx(8 * dn / ((2 * i - 1) * np.pi), rel=1e-6)


def _exact_dissipative_pole(mode, dn):
    # independent of the library's Newton: fsolve on cosh(Gamma) = 0 from the lossless pole
    def residual(v):
        s = complex(v[0], v[1])
        z = np.sqrt(s)
        gamma = dn * s * np.sqrt(special.ive(0, z) / special.ive(2, z))
        r = np.cosh(gamma)
        return [r.real, r.imag]
    lam = np.pi * (mode - 0.5) / dn
    guess = [-4.0, np.sqrt(lam**2 - 16)]  # the linear-friction pole
    sol = optimize.fsolve(residual, guess, xtol=1e-13)
    return complex(sol[0], sol[1])


@pytest.mark.parametrize("dn", [0.005, 0.01, 0.02, 0.05])
def test_corrected_modes_match_dissipative_poles(dn):
    line = with_dissipation_number(HOSE, dn)
    poles = PressureOutputModes(line, 6, "dissipative").modal_poles() / line.viscosity_frequency
    for i in (1, 2, 3):
        exact = _exact_dissipative_pole(i, dn)
        assert abs(np.cosh(dn * exact * np.sqrt(special.ive(0, np.sqrt(exact)) / special.ive(2, np.sqrt(exact))))) < 1e-8
        assert abs(poles[i - 1]) == pytest.approx(abs(exact), rel=0.01)
        assert -poles[i - 1].real / abs(poles[i - 1]) == pytest.approx(-exact.real / abs(exact), rel=0.10)


def test_dissipative_poles_approach_linear_friction_for_small_dn():
    rows = line_frf.dissipative_poles(dns=(1e-4,), modes=(1,))
    assert rows[0]["omega_ratio"] == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("modes", [1, 2, 6])
@pytest.mark.parametrize("correction", ["none", "dissipative"])
def test_pressure_output_steady_state_is_eq_3_11(modes, correction):
    gain = PressureOutputModes(HOSE, modes, correction).system.steady_state_gain()
    expected = np.array([[1.0, -8 * HOSE.impedance * HOSE.dissipation_number], [0.0, 1.0]])
    np.testing.assert_allclose(gain, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max() * 1e-9)
    assert gain[0, 1] == pytest.approx(expected[0, 1], rel=1e-9)
    assert gain[0, 0] == pytest.approx(1.0, rel=1e-9) and gain[1, 1] == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("modes", [0, 1, 2, 6])
def test_flow_output_exact_at_steady_state_without_correction(modes):
    gain = FlowOutputModes(HOSE, modes).system.steady_state_gain()
    r = 128 * HOSE.density * HOSE.viscosity * HOSE.length / (np.pi * HOSE.diameter**4)  # Poiseuille
    np.testing.assert_allclose(gain, np.array([[1.0, -1.0], [1.0, -1.0]]) / r, rtol=1e-12)


def test_first_order_term_tracks_element_11_over_wide_band():
    band = line_frf.first_order_band()
    assert band["upper_normalized"] > 1e3  # thesis Fig 3.5: of the order of 1e4
    assert band["upper_normalized"] < band["first_quadratic_mode_normalized"]


def test_rl_break_frequency():
    rl = line_frf.rl_break()
    assert rl["break_rad_s"] == pytest.approx(8 * 44e-6 / 0.015**2)
    assert rl["band_1e4_normalized_hz"] == pytest.approx(311, abs=1)


def _lines_rig(layout):
    lines = dataclasses.replace(TEST_SYSTEM_LINES, layout=layout)
    # the smoothed friction law, as the reference has it (no constraint solver for stiction)
    smooth = dataclasses.replace(TEST_ACTUATOR.friction, model="smooth")
    return SingleActuatorRig(params=TEST_ACTUATOR.replace(lines=lines, friction=smooth))


# 20 modes (the plugin's modal basis of an 82-state side) over 25 ms: the reference is slow
@pytest.mark.parametrize("layout,modes,seconds", [("full", 6, 0.1), ("close_coupled", 6, 0.1),
                                                  ("full", 20, 0.025)])
def test_plugin_lines_match_reference(layout, modes, seconds):
    x0 = -0.05
    rig = _lines_rig(layout)
    rig = dataclasses.replace(rig, params=rig.params.replace(
        lines=dataclasses.replace(rig.params.lines, modes=modes))).balanced(x0)
    current = lambda t: 0.05 if t >= 0.01 - 1e-12 else 0.0  # noqa: E731
    plugin = rig.simulate(current, seconds, x_p0=x0)
    ref = reference.simulate(rig, current, plugin.t[-1], plugin.t, y0=reference.initial_state(rig, x0),
                             breakpoints=[0.01], rtol=1e-7)
    for name in ("p_s", "p_r", "p_b", "p_t", "x_p"):
        err = np.max(np.abs(getattr(plugin, name) - getattr(ref, name))) / np.ptp(getattr(ref, name))
        assert err < 0.01, (name, err)


def test_ripple_frequencies_and_close_coupled_attenuation():
    full, _ = open_loop_step.ripple_step(_lines_rig("full"))
    close, _ = open_loop_step.ripple_step(_lines_rig("close_coupled"))
    assert full["supply_ripple_hz"] == pytest.approx(40, abs=4)
    assert full["return_ripple_hz"] == pytest.approx(31, abs=3)
    assert close["supply_ripple_amplitude_pa"] * 10 <= full["supply_ripple_amplitude_pa"]
    assert close["return_ripple_amplitude_pa"] * 10 <= full["return_ripple_amplitude_pa"]


def volume_balance():
    rig = _lines_rig("full").balanced(0.0)
    model = rig.model()
    data = mujoco.MjData(model)
    act = ServoActuators(model)
    p = rig.params
    sides = [LineSideModel(side, "full", p.lines.modes, p.lines.correction)
             for side in (p.lines.supply, p.lines.return_)]
    n = int(round(2.0 / rig.timestep))

    def chamber_volumes():
        x = data.qpos[0]
        return p.volume_bottom + p.area_bottom * x, p.volume_top - p.area_top * x

    compression = 0.0  # sum of int V/beta dp over both chambers
    v_b0, v_t0 = chamber_volumes()
    for k in range(n):
        t = k * rig.timestep
        data.ctrl[0] = 0.02 if t < 0.05 else (-0.02 if 0.3 <= t < 0.35 else 0.0)
        before = act.chamber_pressures(data)[0].copy()
        vb, vt = chamber_volumes()
        mujoco.mj_step(model, data)
        after = act.chamber_pressures(data)[0]
        vb1, vt1 = chamber_volumes()
        compression += (0.5 * (vb + vb1) * (after[0] - before[0]) + 0.5 * (vt + vt1) * (after[1] - before[1])) / p.bulk_modulus
    v_b1, v_t1 = chamber_volumes()
    pump = act.line_state(data, "pump_volume")[0]
    tank = act.line_state(data, "tank_volume")[0]
    gas0 = [side.accumulator.charged_gas_volume(side.source_pressure) for side in (p.lines.supply, p.lines.return_)]
    accumulators = (gas0[0] - act.line_state(data, "supply_gas_volume")[0]
                    + gas0[1] - act.line_state(data, "return_gas_volume")[0])
    z = data.plugin_state[model.plugin_stateadr[0] + LINE_MODES_OFFSET:]
    ns = sides[0].system.a.shape[0]
    xs, xr = sides[0].modal_basis() @ z[:ns], sides[1].modal_basis() @ z[ns:]
    lines = (sides[0].stored_volume(xs, [p.lines.supply.source_pressure])
             + sides[1].stored_volume(xr, [p.lines.return_.source_pressure]))
    chambers = (v_b1 - v_b0) + (v_t1 - v_t0) + compression
    return {"pump": pump, "tank": tank, "accumulators": accumulators, "lines": lines,
            "chambers": chambers, "residual": (pump - tank - accumulators - lines - chambers) / pump}


def test_volume_balance_over_two_seconds():
    b = volume_balance()
    assert b["pump"] > 1e-5  # the moves drew real oil
    assert abs(b["residual"]) < 0.005, b


@pytest.mark.parametrize("attribute,value", [("lines_layout", "half"), ("supply1_length", "-1"),
                                             ("supply_accumulator_precharge", "20e6"),
                                             ("lines_modes", "0")])
def test_bad_line_config_is_refused(attribute, value):
    spec = _lines_rig("full").spec()
    spec.plugins[0].config = {**spec.plugins[0].config, attribute: value}
    with pytest.raises(ValueError, match=attribute):
        spec.compile()
