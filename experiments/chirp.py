"""NLC position on a 10 mm chirp, three plants, at 1 and 10 kHz (Sec. 4.1.6.2, Figs 4.7-4.9).

A 10 mm chirp, 0.5 -> 10 Hz in 5 s, m_p = 12 kg, F_L = 0, tracked by the NLC position
controller (Eq 4.37) with poles at -500 on three plants (``test_system.plant``): "ideal"
(static valve, constant supply), "valve" (140 Hz, zeta 1.1 spool), "valve_lines" (spool
and the full supply/return lines), each at a 1 kHz and a 10 kHz control rate. The plant
has the (assumed) asymmetric friction of Eq 3.48; the controller compensates with the
smoothed estimate. Reports the peak error against the amplitude, the peak current and
when the current first saturates after the first 0.2 s.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.controllers.closed_loop import run as run_closed_loop
from roadsim.controllers.nlc import NLCPosition
from roadsim.controllers.references import Chirp
from roadsim.experiments.protocol import Result
from roadsim.settings import SECONDS, check_ranges, option
from roadsim.experiments.test_system import PLANTS, plant
from roadsim.hydraulics.parameters import TEST_ACTUATOR
from roadsim.setups import TEST_SYSTEM

CHIRP = Chirp(amplitude=0.01, f_start=0.5, f_end=10.0, duration=5.0)
"""The reference: 10 mm, 0.5 -> 10 Hz in 5 s (Sec. 4.1.6.2)."""

CHIRP_POLES = (-500.0, -500.0, -500.0)
"""The NLC's triple pole (Eq 4.33) on the chirp [1/s] (Sec. 4.1.6.2)."""

RATES_HZ = (1000.0, 10000.0)
"""Control rates of Figs 4.7-4.9 [Hz]."""

SATURATION_AFTER_S = 0.2
"""Saturation is looked for after this time [s], past the start-up transient."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment chirp``."""

    t_end: float = option(CHIRP.duration, "length of each run [s]", allowed=SECONDS)

    def __post_init__(self):
        check_ranges(self)


def chirp_run(kind: str, controller, t_end: float = CHIRP.duration, progress: bool = False) -> tuple[dict, object]:
    """The chirp on plant ``kind`` (12 kg) under ``controller``; returns the peak error
    against the amplitude [%], the peak current [mA], when the current first saturates
    after ``SATURATION_AFTER_S`` [s] (None: never), and the run."""
    result = run_closed_loop(plant(kind, TEST_SYSTEM.moving_mass), controller, CHIRP, t_end, progress=progress)
    return ({"peak_error_pct": float(100 * np.abs(result.x_p - result.reference).max() / CHIRP.amplitude),
             "peak_current_mA": float(1e3 * np.abs(result.current).max()),
             "saturation_onset_s": result.saturation_onset(controller.current_max, SATURATION_AFTER_S)},
            result)


def chirp_case(kind: str, rate_hz: float, t_end: float = CHIRP.duration, progress: bool = False) -> tuple[dict, object]:
    """The NLC (poles ``CHIRP_POLES``) at ``rate_hz`` [Hz] on plant ``kind``; returns the
    case and the run."""
    controller = NLCPosition(TEST_ACTUATOR, rate_hz, TEST_SYSTEM.moving_mass, poles=CHIRP_POLES)
    metrics, result = chirp_run(kind, controller, t_end, progress)
    return {"name": kind, "rate_hz": rate_hz, **metrics}, result


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    """Every plant at every rate."""
    runs = []
    jobs = [(kind, rate) for kind in PLANTS for rate in RATES_HZ]
    for kind, rate in tqdm(jobs, desc="chirp cases", disable=not progress):
        runs.append(chirp_case(kind, rate, settings.t_end))
    return Result({"cases": [case for case, _ in runs], "amplitude_m": CHIRP.amplitude, "poles": list(CHIRP_POLES)},
                  traces=runs)


def table(result: Result) -> str:
    lines = [f"{'plant':>12s} {'rate [Hz]':>9s} {'peak error':>10s} {'peak |i| [mA]':>13s} {'saturates at':>12s}"]
    for c in result["cases"]:
        onset = "never" if c["saturation_onset_s"] is None else f"{c['saturation_onset_s']:.3f} s"
        lines.append(f"{c['name']:>12s} {c['rate_hz']:9.0f} {c['peak_error_pct']:9.2f}% "
                     f"{c['peak_current_mA']:13.1f} {onset:>12s}")
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """Tracking error and current of every case (cf. Figs 4.7-4.9)."""
    series = [(f"{c['name']} @ {c['rate_hz'] / 1e3:.0f} kHz", r.t, [1e3 * (r.x_p - r.reference), 1e3 * r.current])
              for c, r in result.traces]
    plotting.traces(pathlib.Path(plot_dir) / "chirp.png", "NLC position on a 10 mm chirp (cf. Figs 4.7-4.9)",
                    ["tracking error [mm]", "current [mA]"], series)
