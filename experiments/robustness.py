"""NLC tracking with friction uncertainty and friction estimate models (Figs 4.32-4.33).

Sec. 4.2.2.1.2: a 20 mm, 2 Hz sine (|v| <= 25 cm/s) tracked by the NLC (poles -300) on the
test system (full lines, 140 Hz valve, m_p = 12 kg): plant friction -100 % / nominal /
+100 % with the nominal nonlinear estimate, and the estimates none / viscous / nonlinear
on the nominal plant. Reports the peak error after 0.25 s, near the reversals
(|v_d| < 5 cm/s) and elsewhere, and the peak current. ``--plant-friction`` or
``--friction-estimate`` runs one case instead (the other at its nominal value), so that a
sweep (``roadsim sweep robustness``) takes the cases one task each.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.controllers.closed_loop import run as run_closed_loop
from roadsim.controllers.nlc import NLCPosition
from roadsim.controllers.references import Sine
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import SECONDS, Range, check_ranges, option
from roadsim.hydraulics.uncertainty import CHANGE_RANGE
from roadsim.experiments.test_system import CONTROL_RATE_RANGE_HZ, scaled_plant
from roadsim.hydraulics.parameters import TEST_ACTUATOR
from roadsim.setups import TEST_SYSTEM

CASES = (("plant friction -100%", 0.0, "nonlinear"),
         ("nominal", 1.0, "nonlinear"),
         ("plant friction +100%", 2.0, "nonlinear"),
         ("estimate none", 1.0, "none"),
         ("estimate viscous", 1.0, "viscous"))
"""(label, plant friction scale, the NLC's friction estimate) of each run."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment robustness``."""

    rate_hz: float = option(TEST_SYSTEM.control_rate_hz, "control rate [Hz]", allowed=CONTROL_RATE_RANGE_HZ)
    t_end: float = option(1.5, "length of each run [s]", allowed=SECONDS)
    plant_friction: float | None = option(None, "one case: the plant friction's change (-1: -100%, none; "
                                                "default: the five cases)", allowed=Range(-1.0, CHANGE_RANGE.high))
    friction_estimate: str | None = option(None, "one case: the NLC's friction estimate (default: the five cases)",
                                           choices=("none", "viscous", "nonlinear"))

    def __post_init__(self):
        check_ranges(self)

    def cases(self) -> tuple:
        """``CASES``, or the one case of ``plant_friction`` and ``friction_estimate`` (its
        label from ``CASES`` where it is one of them)."""
        if self.plant_friction is None and self.friction_estimate is None:
            return CASES
        scale = 1.0 + (self.plant_friction or 0.0)
        kind = self.friction_estimate or "nonlinear"
        label = next((c[0] for c in CASES if c[1:] == (scale, kind)),
                     f"plant friction {100 * (scale - 1):+.0f}%, estimate {kind}")
        return ((label, scale, kind),)


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    ref = Sine(0.02, 2.0)
    cases, series = [], []
    for label, scale, kind in tqdm(settings.cases(), desc="friction cases", disable=not progress):
        nlc = NLCPosition(TEST_ACTUATOR, settings.rate_hz, TEST_SYSTEM.moving_mass,
                          poles=[TEST_SYSTEM.gains.nlc_poles[0]] * 3, friction=kind)
        r = run_closed_loop(scaled_plant(friction_scale=scale), nlc, ref, settings.t_end)
        series.append((label, r.t, [1e3 * (r.x_p - r.reference), 1e3 * r.current]))
        err = np.abs(r.x_p - r.reference)[r.t > 0.25]
        v = np.gradient(r.reference, r.t)[r.t > 0.25]
        slow = np.abs(v) < 0.05  # near the reversals, |v_d| < 5 cm/s
        cases.append({"case": label, "peak_error_mm": float(1e3 * err.max()),
                      "peak_error_near_reversal_mm": float(1e3 * err[slow].max()),
                      "peak_error_elsewhere_mm": float(1e3 * err[~slow].max()),
                      "peak_current_mA": float(1e3 * np.abs(r.current).max())})
    return Result({"cases": cases}, traces=series)


def table(result: Result) -> str:
    return columns(result["cases"], ["case", "peak_error_mm", "peak_error_near_reversal_mm",
                                     "peak_error_elsewhere_mm", "peak_current_mA"])


def plots(result: Result, plot_dir) -> None:
    """Tracking error and current of every case (cf. Figs 4.32-4.33)."""
    plotting.traces(pathlib.Path(plot_dir) / "robustness_friction.png",
                    "NLC, 20 mm 2 Hz sine, friction uncertainty (cf. Figs 4.32-4.33)",
                    ["tracking error [mm]", "current [mA]"], result.traces)
