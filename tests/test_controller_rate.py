"""The inner loop's sample rate, validated once: the schema's ``controller_rate`` row (kind
"rate") is decided by the plugin's attribute reader at model build and, before any model
is built, by ``roadsim.hydraulics.schema.accepts_rate``, which the environments' config
calls. One table of rates against physics steps, both deciders asked every case."""

import math
import re

import pytest

from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.controllers import PIDDeltaP, native
from roadsim.envs.config import RigEnvConfig
from roadsim.hydraulics import ROAD_SIMULATOR_ACTUATOR, schema
from roadsim.hydraulics.mjcf import attach_servo_actuator

RATE = schema.SERVOACTUATOR_ATTRIBUTES["controller_rate"]

CASES = [  # (rate [Hz], timestep [s], accepted)
    # a whole number of physics steps per sample
    (10000.0, 1e-4, True),  # every step
    (5000.0, 1e-4, True),
    (2500.0, 1e-4, True),
    (5000.0, 2e-4, True),
    (1000.0, 2e-4, True),
    (10000 / 3, 1e-4, True),  # 3 steps give or take an ulp
    (1000.0, 1 / 3000, True),
    (0.5, 1e-4, True),  # 20000 steps
    (5000.000001, 2e-4, True),  # 1 - 2e-10 steps: inside the tolerance
    # not a divisor of the physics rate
    (3000.0, 1e-4, False),  # 3.33 steps: samples 4, 3, 3 steps apart
    (3000.0, 2e-4, False),
    (4000.0, 1e-4, False),
    (9999.0, 1e-4, False),
    (5000.00001, 2e-4, False),  # 1 - 2e-9 steps: outside the tolerance
    (10000.0, 2e-4, False),  # faster than the physics
    (20000.0, 1e-4, False),
    # out of the row's range (0.1, 1e6) Hz
    (-5.0, 1e-4, False),
    (0.0, 1e-4, False),
    (0.05, 1e-4, False),
    (0.1, 1e-4, False),  # the open lower end, though a divisor
    (1e6, 1e-6, False),  # the open upper end, though a divisor
    (2e6, 1e-7, False),
    # not finite
    (math.nan, 1e-4, False),
    (math.inf, 1e-4, False),
    (-math.inf, 1e-4, False),
]
IDS = [f"{rate!r}Hz-{timestep:.3g}s" for rate, timestep, _ in CASES]


def _model(rate, timestep, substeps=1):
    """A single actuator on a physics step of ``timestep`` [s] in ``substeps`` hydraulic
    substeps with an inner loop whose controller_rate attribute is ``rate``, compiled
    (ValueError: the plugin refused it)."""
    loop = native.loop_config(PIDDeltaP(ROAD_SIMULATOR_ACTUATOR, 1000.0, k_p=0.5), ROAD_SIMULATOR_ACTUATOR,
                              reference_address=0)
    loop["controller_rate"] = schema.format_value(rate)
    spec = SingleActuatorRig(timestep=timestep).mechanics_spec()
    spec.nuserdata = 5
    attach_servo_actuator(spec, "piston", ROAD_SIMULATOR_ACTUATOR.replace(substeps=substeps), "servo", loop)
    return spec.compile()


@pytest.mark.parametrize("rate, timestep, accepted", CASES, ids=IDS)
def test_python_validator_decides_each_case(rate, timestep, accepted):
    assert schema.accepts_rate(RATE, rate, timestep) is accepted


@pytest.mark.parametrize("rate, timestep, accepted", CASES, ids=IDS)
def test_plugin_build_decides_each_case_as_python_does(rate, timestep, accepted):
    if accepted:
        assert _model(rate, timestep).opt.timestep == timestep
    else:
        with pytest.raises(ValueError, match="attribute 'controller_rate'"):
            _model(rate, timestep)


def test_plugin_and_python_state_the_same_allowed_rates():
    with pytest.raises(ValueError) as err:
        _model(0.05, 1e-4)
    assert f"allowed: {schema.allowed_rates(RATE, 1e-4)}" in str(err.value)
    assert schema.allowed_rates(RATE, 1e-4) == "in (0.1, 1e+06) [Hz], dividing the physics rate 1 / timestep = 10000 Hz"


def test_plugin_names_a_rate_that_does_not_divide_the_physics_rate():
    with pytest.raises(ValueError, match=r"'controller_rate' = 3000 Hz must divide the physics rate 1 / timestep = 10000 Hz"):
        _model(3000, 1e-4)


SUBSTEP_CASES = [  # (rate [Hz], timestep [s], hydraulic substeps, accepted)
    (5000.0, 1e-3, 5, True),  # every substep
    (2500.0, 1e-3, 5, True),
    (1000.0, 1e-3, 5, True),  # every step
    (10000.0, 1e-3, 5, False),  # faster than the substeps
    (3000.0, 1e-3, 5, False),  # 1.67 substeps
    (5000.0, 1e-3, 1, False),  # faster than the physics without substeps
]


@pytest.mark.parametrize("rate, timestep, substeps, accepted", SUBSTEP_CASES)
def test_with_substeps_a_rate_takes_a_whole_number_of_them_by_both_deciders(rate, timestep, substeps, accepted):
    assert schema.accepts_rate(RATE, rate, timestep, substeps) is accepted
    if accepted:
        assert _model(rate, timestep, substeps).opt.timestep == timestep
    else:
        grid = schema.allowed_rates(RATE, timestep, substeps).split("dividing ")[1]  # the grid both name
        with pytest.raises(ValueError, match=f"'controller_rate' = .* must divide {re.escape(grid)}"):
            _model(rate, timestep, substeps)


def test_plugin_names_a_rate_that_does_not_divide_the_hydraulic_rate():
    with pytest.raises(ValueError, match=r"'controller_rate' = 3000 Hz must divide the hydraulic rate "
                                         r"substeps / timestep = 5000 Hz"):
        _model(3000, 1e-3, 5)


def test_env_config_refuses_what_the_plugin_refuses():
    timestep = RigEnvConfig().timestep
    assert timestep == 2e-4  # the road simulator's 5 kHz
    RigEnvConfig(controller_rate_hz=2500.0)
    with pytest.raises(ValueError, match=r"controller_rate_hz = 3000\.0; allowed: in \(0\.1, 1e\+06\) \[Hz\], "
                                         r"dividing the physics rate 1 / timestep = 5000 Hz"):
        RigEnvConfig(controller_rate_hz=3000.0)  # the old check, (0, 5000] Hz, let it through
