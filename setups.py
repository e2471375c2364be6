"""The thesis's setups: each rig with its actuator, the mass its position loops are
designed for, its physics step and the inner-loop gains tuned for it.

* ``ROAD_SIMULATOR`` (Ch. 5): the four-post rig of Table E-1 under the transit bus; the
  loops of Sec. 5.5 (NLC poles -1000 front, -900 rear; PID+Delta p 18 mA/cm and
  0.004 mA/MPa front, 3.5 mA/cm and 0.005 mA/MPa rear), sampled at the 5 kHz physics rate.
* ``TEST_SYSTEM`` (Ch. 3-4): the single actuator of Tables B-1/B-2 with the 12 kg piston
  of the Ch. 4 position runs (Sec. 4.2.2.1: NLC poles -300; a 40 mA/cm position PID,
  assumed), sampled at 10 kHz.

``axle_controllers(kind, setup)`` builds the (front, rear) inner loops of a setup: the one
controller factory of the environments, the experiments and the rigs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from roadsim.controllers import NLCPosition, PIDDeltaP, ValveAwareNLC, kinds
from roadsim.hydraulics import units as u
from roadsim.hydraulics.parameters import ROAD_SIMULATOR_ACTUATOR, TEST_ACTUATOR, ServoActuatorParams
from roadsim.settings import Range

@dataclass(frozen=True)
class LoopGains:
    """Inner-loop gains, per axle (front, rear).

    Attributes:
      nlc_poles: triple pole of the NLC's error dynamics, Eq 4.33 [1/s].
      pid: (K_p [A/m], K_dp [A/Pa]) of PID+Delta p, Eq D.19.
      spool_bandwidth: w_s, the valve-aware NLC's spool-error poles [rad/s].
    """

    nlc_poles: tuple[float, float]
    pid: tuple[tuple[float, float], tuple[float, float]]
    spool_bandwidth: float

    def replace(self, **changes) -> "LoopGains":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Setup:
    """A rig of the thesis as its inner loops see it.

    Attributes:
      name: the setup's name.
      actuator: the servo-actuator parameters (plant and the controllers' nominal model).
      moving_mass: m_p the position loops are designed for [kg] (piston and load plate).
      timestep: MuJoCo's physics step [s]; the loops sample at 1 / timestep by default.
      gains: the tuned inner-loop gains.
    """

    name: str
    actuator: ServoActuatorParams
    moving_mass: float
    timestep: float
    gains: LoopGains

    @property
    def control_rate_hz(self) -> float:
        """The inner loops' default sample rate, the physics rate [Hz]."""
        return 1.0 / self.timestep


ROAD_SIMULATOR = Setup(
    name="road_simulator",
    actuator=ROAD_SIMULATOR_ACTUATOR,
    moving_mass=63.5,  # Table E-1, m_p: piston and load plate
    # 5 kHz: a calibration run found the front PID+Delta p gain unstable at 1 kHz
    timestep=2e-4,
    gains=LoopGains(
        nlc_poles=(-1000.0, -900.0),  # Sec. 5.5
        pid=((18 * u.MA / u.CM, 0.004 * u.MA / u.MPA),  # Sec. 5.5, front
             (3.5 * u.MA / u.CM, 0.005 * u.MA / u.MPA)),  # Sec. 5.5, rear
        # assumed: spool-error poles well above the 66 Hz (415 rad/s) spool
        spool_bandwidth=600.0,
    ),
)
"""The Ch. 5 four-post road simulator (Table E-1, Sec. 5.1, 5.5)."""

SPOOL_FREQUENCY_RANGE_HZ = Range(1.0, 5000.0)
"""[Hz] Spool natural frequencies a run may give its valves (assumed): servo-valves of
the class reach from about 10 Hz (large two-stage valves) to a few hundred (the 66 Hz
actuator's, Table E-1; the spool sweep's 1 kHz); 5 kHz is the road simulator's physics
rate, beyond which the spool's motion is not resolved."""

TEST_SYSTEM = Setup(
    name="test_system",
    actuator=TEST_ACTUATOR,
    moving_mass=12.0,  # Sec. 4.2.2.1, the inertia load of the Ch. 4 runs (Table B-1's piston: 11.12 kg)
    timestep=1e-4,  # the Ch. 4 runs' 10 kHz control rate
    gains=LoopGains(
        nlc_poles=(-300.0, -300.0),  # Fig 4.27, Sec. 4.2.2.1.2
        # assumed: a position P gain without Delta p (Fig 4.27's PID has 20 mA/cm on the
        # plant with full lines; the test rig here has constant supply)
        pid=((40 * u.MA / u.CM, 0.0),) * 2,
        spool_bandwidth=600.0,  # assumed, as for the road simulator
    ),
)
"""The Ch. 3-4 single-actuator test system (Tables B-1, B-2)."""



def axle_controllers(kind: str, setup: Setup = ROAD_SIMULATOR, *, rate_hz: float | None = None,
                     params: ServoActuatorParams | None = None, gains: LoopGains | None = None,
                     moving_mass: float | None = None) -> tuple:
    """(front, rear) inner loops of ``kind`` (``controllers.kinds.NAMES``) for ``setup``: its gains and
    moving mass, sampled at ``rate_hz`` (default: the setup's physics rate), on the nominal
    model ``params`` (default: the setup's actuator; the valve-aware NLC inverts its spool)."""
    kinds.require(kind)
    rate = setup.control_rate_hz if rate_hz is None else rate_hz
    params = setup.actuator if params is None else params
    gains = setup.gains if gains is None else gains
    mass = setup.moving_mass if moving_mass is None else moving_mass
    if kind == "pid_dp":
        return tuple(PIDDeltaP(params, rate, k_p=k_p, k_dp=k_dp) for k_p, k_dp in gains.pid)
    if kind == "nlc":
        return tuple(NLCPosition(params, rate, mass, poles=[p] * 3) for p in gains.nlc_poles)
    return tuple(ValveAwareNLC(params, rate, mass, poles=[p] * 3, valve_frequency=params.valve.frequency,
                               valve_damping=params.valve.damping, spool_bandwidth=gains.spool_bandwidth)
                 for p in gains.nlc_poles)
