"""Smooth -30/30/-30 mm steps, NLC against PID (and LSFI) (Figs 4.27, 4.30, 4.31).

Smooth steps -30 -> 30 -> -30 mm (Eq 4.70, T = 0.05 s), m_p = 12 kg, at a 10 kHz control
rate on the test system (Sec. 4.2.2.1.1), the controllers on its constant-supply model:

* fig4.27: the full lines and the 140 Hz valve; NLC poles -300, PID 20 mA/cm, and the
  thesis's LSFI gains;
* fig4.30: close-coupled accumulators at 21 MPa; NLC -400, PID 280 mA/cm;
* fig4.31: likewise with a 240 Hz valve; NLC -450, the PID tuned by bisection to the
  NLC's current peak (the thesis's procedure).
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.controllers.closed_loop import run as run_closed_loop
from roadsim.controllers.linear import LSFI, PIDDeltaP
from roadsim.controllers.nlc import NLCPosition
from roadsim.controllers.references import SmoothSteps
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import option
from roadsim.hydraulics import units as u
from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES
from roadsim.setups import TEST_SYSTEM

STEPS = SmoothSteps(levels=(-0.03, 0.03, -0.03), times=(0.2, 0.9), sharpness=0.05)
"""-30 -> 30 -> -30 mm, T = 0.05 s (Sec. 4.2.2.1.1)."""

STEP_RUN_S = 1.6
"""Length of each run [s]."""

CASES = {
    # name: (lines layout, pump pressure [Pa], valve frequency [Hz], NLC pole [1/s], PID gain [A/m] or None)
    "fig4.27": ("full", 14.0 * u.MPA, 140.0, -300.0, 20 * u.MA / u.CM),
    "fig4.30": ("close_coupled", 21.0 * u.MPA, 140.0, -400.0, 280 * u.MA / u.CM),
    "fig4.31": ("close_coupled", 21.0 * u.MPA, 240.0, -450.0, None),
}
"""The three figures' plants and gains (Sec. 4.2.2.1.1)."""

LSFI_FIG_4_27 = (65 * u.MA / u.CM, -0.005 * u.MA / u.CM, 0.180 * u.MA / u.MPA, -827 * u.MA / u.CM)
"""K_1 [A/m], K_2 [A s/m], K_3 [A/Pa], K_i [A/(s m)] of Fig 4.27 (mA/cm, mA s/cm, mA/MPa, mA/(s cm))."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment position-step``."""

    case: str = option(help="the figure whose plant and gains are run", choices=tuple(CASES))


def position_rig(name: str) -> tuple[SingleActuatorRig, object]:
    """(plant, the controllers' nominal parameters) of case ``name``: the test system with the
    case's lines, pump pressure and valve; the nominal model has constant p_S at the pump's."""
    layout, pump, f_valve, _, _ = CASES[name]
    side = dataclasses.replace(TEST_SYSTEM_LINES.supply, source_pressure=pump)
    lines = dataclasses.replace(TEST_SYSTEM_LINES, supply=side, layout=layout)
    valve = dataclasses.replace(TEST_ACTUATOR.valve, frequency=f_valve)
    params = TEST_ACTUATOR.replace(valve=valve, lines=lines)
    nominal = TEST_ACTUATOR.replace(supply_pressure=pump)
    return SingleActuatorRig(params=params, piston_mass=TEST_SYSTEM.moving_mass), nominal


def step_case(rig, controller, label: str) -> tuple[dict, object]:
    """The steps under ``controller``; returns the case (peak error, None if the run
    diverged; peak current; whether it saturated) and the run."""
    r = run_closed_loop(rig, controller, STEPS, STEP_RUN_S, x_p0=STEPS.levels[0])
    err = np.abs(r.x_p - r.reference)
    finite = bool(np.all(np.isfinite(r.x_p)))
    return {"controller": label, "peak_error_mm": float(1e3 * err.max()) if finite else None,
            "peak_current_mA": float(1e3 * np.abs(r.current).max()),
            "saturated": r.saturation_onset(controller.current_max) is not None}, r


def tune_pid_to_peak(rig, nominal, target_peak: float, lo=0.5, hi=60.0, iterations=10) -> float:
    """P gain [A/m] whose current peak on the steps matches ``target_peak`` [A] (bisection
    in log between ``lo`` and ``hi``), keeping below the gains that saturate or drive the
    loop unstable."""
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        case, _ = step_case(rig, PIDDeltaP(nominal, TEST_SYSTEM.control_rate_hz, k_p=mid), "pid")
        if case["peak_error_mm"] is None or case["saturated"] or case["peak_current_mA"] > 1e3 * target_peak:
            hi = mid
        else:
            lo = mid
    return lo


def run(settings: Settings, progress: bool = True) -> Result:
    if settings.case not in CASES:
        raise ValueError(f"case = {settings.case!r}; allowed: {', '.join(CASES)}")
    rate = TEST_SYSTEM.control_rate_hz
    rig, nominal = position_rig(settings.case)
    _, _, _, pole, k_pid = CASES[settings.case]
    with tqdm(total=3 if settings.case == "fig4.27" else 2, desc=settings.case, disable=not progress) as bar:
        nlc = NLCPosition(nominal, rate, TEST_SYSTEM.moving_mass, poles=[pole] * 3)
        runs = [step_case(rig, nlc, f"nlc (poles {pole:.0f})")]
        bar.update()
        if k_pid is None:
            k_pid = tune_pid_to_peak(rig, nominal, runs[0][0]["peak_current_mA"] * 1e-3)
        runs.append(step_case(rig, PIDDeltaP(nominal, rate, k_p=k_pid), f"pid (P {k_pid / (u.MA / u.CM):.0f} mA/cm)"))
        bar.update()
        if settings.case == "fig4.27":
            runs.append(step_case(rig, LSFI(nominal, rate, LSFI_FIG_4_27), "lsfi"))
            bar.update()
    return Result({"case": settings.case, "cases": [c for c, _ in runs]}, traces=runs)


def table(result: Result) -> str:
    return columns(result["cases"], ["controller", "peak_error_mm", "peak_current_mA", "saturated"])


def plots(result: Result, plot_dir) -> None:
    """Position, error and current of every controller (cf. the case's figure)."""
    runs, name = result.traces, result["case"]
    r0 = runs[0][1]
    series = [("reference", r0.t, [1e3 * r0.reference, None, None])]
    series += [(c["controller"], r.t, [1e3 * r.x_p, 1e3 * (r.x_p - r.reference), 1e3 * r.current]) for c, r in runs]
    plotting.traces(pathlib.Path(plot_dir) / f"position_step_{name.replace('.', '_')}.png", f"Smooth steps, {name}",
                    ["position [mm]", "error [mm]", "current [mA]"], series)
