"""NLC position against the cascade controller on one measurement record (Sec. 4.1.3.2).

The NLC position controller (Eq 4.37) with all poles at -250 drives the ideal test plant
(static valve, constant supply, m_p = 11.12 kg, Table B-1) over smooth steps 0 -> 30 ->
-30 mm; at every sample the cascade (Eq 4.41) with the Eq 4.43 gains computes its current
from the same record. The record's acceleration is the force-balance one,
a_p = (F_p - F_L - F_f - m_p g) / m_p with the controllers' friction estimate, the premise
under which Eq 4.37 and Eq 4.41 coincide. Reports the largest current difference relative
to the largest current.
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass

import numpy as np

from roadsim import plotting
from roadsim.controllers.closed_loop import rig_measurement
from roadsim.controllers.closed_loop import run as run_closed_loop
from roadsim.controllers.nlc import Cascade, NLCPosition
from roadsim.controllers.references import SmoothSteps
from roadsim.experiments.protocol import Result
from roadsim.settings import SECONDS, check_ranges, option
from roadsim.experiments.test_system import CONTROL_RATE_RANGE_HZ, plant
from roadsim.hydraulics.chamber import piston_force
from roadsim.hydraulics.parameters import TEST_ACTUATOR

MASS = 11.12
"""m_p [kg]: Table B-1's piston."""

POLES = (-250.0, -250.0, -250.0)
"""The NLC's triple pole [1/s] (Sec. 4.1.3.2)."""

STEPS = SmoothSteps(levels=(0.0, 0.03, -0.03), times=(0.1, 0.5), sharpness=0.05)
"""0 -> 30 -> -30 mm smooth steps (Eq 4.70), T = 0.05 s."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment equivalence``."""

    t_end: float = option(1.0, "length of the run [s]", allowed=SECONDS)
    rate_hz: float = option(1000.0, "control rate of both controllers [Hz]", allowed=CONTROL_RATE_RANGE_HZ)

    def __post_init__(self):
        check_ranges(self)


class _Both:
    """Drives the plant with the NLC and evaluates the cascade on the same record; keeps
    of every sample (t [s], i_nlc [A], i_cascade [A]) and the largest |i_nlc - i_cascade|
    and |i_nlc| over the actuators [A]."""

    def __init__(self, nlc, cascade):
        self.nlc, self.cascade = nlc, cascade
        self.period, self.current_max = nlc.period, nlc.current_max
        self.samples, self.differences, self.peaks = [], [], []

    def reset(self):
        self.nlc.reset()
        self.cascade.reset()

    def due(self, t):
        return self.nlc.due(t)

    def __call__(self, t, m, ref):
        i_nlc = self.nlc(t, m, ref)
        i_cas = self.cascade(t, m, ref)
        self.differences.append(float(np.max(np.abs(i_nlc - i_cas))))
        self.peaks.append(float(np.max(np.abs(i_nlc))))
        self.samples.append((t, float(i_nlc[0]), float(i_cas[0])))
        return i_nlc


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    nlc = NLCPosition(TEST_ACTUATOR, settings.rate_hz, MASS, poles=POLES)
    cascade = Cascade.from_poles(TEST_ACTUATOR, settings.rate_hz, MASS, POLES)
    rig = plant("ideal", MASS)

    def measure(rig_, model, data, act):
        m = rig_measurement(rig_, model, data, act)
        f_f = nlc.friction.force(m.v_p)
        a = (piston_force(rig_.params, m.p_b, m.p_t) - m.load_force - f_f - MASS * rig_.gravity) / MASS
        return dataclasses.replace(m, a_p=a)

    both = _Both(nlc, cascade)
    result = run_closed_loop(rig, both, STEPS, settings.t_end, measure=measure, progress=progress)
    peak = max(both.peaks)
    return Result({"max_relative_current_difference": max(both.differences) / peak,
                   "peak_current_mA": peak * 1e3,
                   "peak_error_mm": float(1e3 * np.max(np.abs(result.x_p - result.reference))),
                   "nlc_gains": nlc.k.tolist(),
                   "cascade_gains": {"k_o": cascade.k_o, "k_p": cascade.k_p, "k_v": cascade.k_v}},
                  traces=np.array(both.samples).T)


def table(result: Result) -> str:
    return (f"NLC position (poles -250) vs cascade (Eq 4.43): max |i_nlc - i_cascade| / max |i| = "
            f"{result['max_relative_current_difference']:.2e}; peak current "
            f"{result['peak_current_mA']:.1f} mA, peak error {result['peak_error_mm']:.3f} mm")


def plots(result: Result, plot_dir) -> None:
    """Both currents and their difference against time (cf. Fig 4.34)."""
    t, i_n, i_c = result.traces
    plotting.traces(pathlib.Path(plot_dir) / "equivalence.png", "NLC position vs cascade on one record (cf. Fig 4.34)",
                    ["current [mA]", "difference [mA]"],
                    [("NLC position (Eq 4.37)", t, [1e3 * i_n, 1e3 * (i_n - i_c)]),
                     ("cascade (Eq 4.41)", t, [1e3 * i_c, None])])
