"""The plugin rig against an independent SciPy integration (rtol 1e-8) of the same equations.

Friction is the smoothed law (Eq 4.47-4.48) on both sides: the reference has no constraint
solver for the plant's stiction (tests/test_friction.py checks that against Eq 3.48)."""

import dataclasses


import numpy as np
import pytest

from roadsim.assets.single_actuator import SingleActuatorRig, with_lines
from roadsim.hydraulics import TEST_ACTUATOR, reference

SMOOTH = TEST_ACTUATOR.replace(friction=dataclasses.replace(TEST_ACTUATOR.friction, model="smooth"))

STEP_TIME = 0.01


def _step(amplitude):
    return lambda t: amplitude if t >= STEP_TIME - 1e-12 else 0.0


def _sine(amplitude):
    return lambda t: amplitude * np.sin(2 * np.pi * 2.0 * t)


CASES = [("step", a) for a in (10e-3, -10e-3, 25e-3, -25e-3, 50e-3, -50e-3)] + [("sine", 10e-3)]


def _compare(kind, amplitude, timestep):
    x0 = (-0.03 if amplitude > 0 else 0.03) if kind == "step" else 0.0
    rig = SingleActuatorRig(params=SMOOTH, timestep=timestep).balanced(x0)
    # steps run until shortly before the far stop (Sec. 3.4.1 starts at -+30 mm); the sine 0.6 s
    t_end = 0.6 if kind == "sine" else STEP_TIME + min(0.19, 0.045 / (14.4 * abs(amplitude)))
    current = _step(amplitude) if kind == "step" else _sine(amplitude)
    plugin = rig.simulate(current, t_end, x_p0=x0)
    ref = reference.simulate(rig, current, plugin.t[-1], plugin.t, y0=reference.initial_state(rig, x0),
                             breakpoints=[STEP_TIME] if kind == "step" else [], rtol=1e-8)
    errors = {n: float(np.max(np.abs(getattr(plugin, n) - getattr(ref, n))) / np.ptp(getattr(ref, n)))
              for n in ("x_p", "p_b", "p_t")}
    return plugin, errors


@pytest.mark.parametrize("kind,amplitude", CASES)
def test_agrees_within_one_percent_of_range_at_0_1_ms(kind, amplitude):
    _, errors = _compare(kind, amplitude, 1e-4)
    assert max(errors.values()) < 0.01, errors


@pytest.mark.parametrize("kind,amplitude", CASES)
def test_stable_at_0_2_ms(kind, amplitude):
    plugin, errors = _compare(kind, amplitude, 2e-4)
    assert np.all(np.isfinite(plugin.y))
    # still the same solution, only coarser: no growth, no blow-up
    assert max(errors.values()) < 0.05, errors


def test_static_valve_with_laps_offset_and_external_leakage():
    # the options the default rig leaves at zero, against the same reference
    base = SMOOTH
    valve = dataclasses.replace(base.valve, model="static", lap=(-2e-6, 1e-6, 1e-6, -2e-6),
                                current_offset=0.4e-3)
    params = base.replace(valve=valve, leakage_external_bottom=2e-13, leakage_external_top=1e-13,
                          area_top=0.9 * base.area_top)
    rig = SingleActuatorRig(params=params).balanced(0.0)
    current = _sine(15e-3)
    plugin = rig.simulate(current, 0.6)
    ref = reference.simulate(rig, current, plugin.t[-1], plugin.t, rtol=1e-8)
    for n in ("x_p", "p_b", "p_t"):
        err = np.max(np.abs(getattr(plugin, n) - getattr(ref, n))) / np.ptp(getattr(ref, n))
        assert err < 0.01, (n, err)


@pytest.mark.parametrize("name", ["TEST_ACTUATOR", "ROAD_SIMULATOR_ACTUATOR"])
def test_every_shipped_parameter_set_compiles(name):
    import mujoco

    from roadsim import hydraulics

    rig = SingleActuatorRig(params=getattr(hydraulics, name), piston_mass=63.5)
    data = mujoco.MjData(rig.model())
    assert np.all(np.isfinite(data.plugin_state))


def _sine_rig(layout):
    """The rig at 0.4 ms steps with the test system's lines in ``layout`` (None: none), and
    its 20 mA 5 Hz sine current."""
    rig = SingleActuatorRig(params=SMOOTH, timestep=4e-4)
    if layout is not None:
        rig = with_lines(rig, layout)
    return rig, lambda t: 20e-3 * np.sin(2 * np.pi * 5.0 * t)


@pytest.mark.parametrize("layout", [None, "full"])
def test_rosenbrock_and_richardson_agree_to_second_order(layout):
    # Both pressure schemes are second order in the substep h (pressure_step.h), so on one
    # run their difference falls ~4x per halving of h; 0.4 ms MuJoCo steps, h = 0.4/n ms,
    # measured for n = 1, 2, 4: 1.8e-3, 4.9e-4, 1.2e-4 of range (no lines), 2.1e-3, 5.9e-4,
    # 1.4e-4 (full lines).
    rig, current = _sine_rig(layout)
    differences = []
    for n in (1, 2, 4):
        runs = [dataclasses.replace(rig, params=rig.params.replace(pressure_scheme=s, substeps=n))
                .simulate(current, 0.15) for s in ("rosenbrock", "richardson")]
        differences.append(max(float(np.max(np.abs(getattr(runs[0], k) - getattr(runs[1], k)))
                                     / np.ptp(getattr(runs[1], k))) for k in ("x_p", "p_b", "p_t")))
    assert differences[0] < 0.005
    for coarse, fine in zip(differences, differences[1:]):
        assert 3.0 < coarse / fine < 5.0, differences


@pytest.mark.parametrize("layout, scheme", [(None, "richardson"), ("full", "rosenbrock")])
def test_the_auto_pressure_scheme_is_richardson_without_lines_and_rosenbrock_with_them(layout, scheme):
    # servo_actuator_schema.h: auto takes Richardson without lines, ROS2 with them; the two
    # schemes differ on this run (second-order agreement above), so equality names the scheme
    rig, current = _sine_rig(layout)
    runs = {s: dataclasses.replace(rig, params=rig.params.replace(pressure_scheme=s)).simulate(current, 0.05)
            for s in ("auto", "rosenbrock", "richardson")}
    other = "rosenbrock" if scheme == "richardson" else "richardson"
    for k in ("x_p", "p_b", "p_t"):
        assert np.array_equal(getattr(runs["auto"], k), getattr(runs[scheme], k)), k
    assert not np.array_equal(runs["auto"].p_b, runs[other].p_b)



@pytest.mark.parametrize("layout", [None, "full"])
def test_substeps_in_an_end_stop_cushion_are_the_richardson_schemes(layout):
    # servo_actuator_substeps.cc: ROS2 rings where the piston compresses a chamber's dead volume in
    # an end-stop cushion (R(z) < 0), so a substep with the piston beyond +-stroke/2 is done
    # by the Richardson scheme. Started at rest 0.05 mm into the upper cushion (the load
    # pressure holding it there: A_b p_L = m_p g + K_stop depth) and driven into it for
    # 5 ms, the two schemes give the same doubles while the piston stays there (measured:
    # 7.3 ms); driven out, they part.
    rig = SingleActuatorRig(params=SMOOTH)
    if layout is not None:
        rig = with_lines(rig, layout)
    p, depth = rig.params, 5e-5
    half = 0.5 * p.stroke
    p_l = (rig.piston_mass * rig.gravity + p.endstop_stiffness * depth) / p.area_bottom
    current = lambda t: 10e-3 if t < 5e-3 else -50e-3
    runs = [dataclasses.replace(rig, params=p.replace(initial_load_pressure=p_l, pressure_scheme=s))
            .simulate(current, 0.02, x_p0=half + depth) for s in ("rosenbrock", "richardson")]
    inside = runs[1].x_p > half
    stay = int(np.argmin(inside))  # the states before the first outside the cushion
    assert stay * rig.timestep > 5e-3, stay
    for k in ("x_p", "p_b", "p_t"):
        assert np.array_equal(getattr(runs[0], k)[:stay], getattr(runs[1], k)[:stay]), k
    assert not inside[-1] and not np.array_equal(runs[0].p_b, runs[1].p_b)
