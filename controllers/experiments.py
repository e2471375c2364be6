"""Ch. 4 single-actuator experiments (``roadsim experiment chirp | equivalence``).

* ``equivalence`` (Sec. 4.1.3.2): the NLC position controller with all poles at -250 and the
  cascade with the Eq 4.43 gains, fed the same measurement record, over a smooth-step run.
  The record's acceleration is the force-balance one, a_p = (F_p - F_L - F_f - m_p g)/m_p
  with the controllers' friction estimate, the premise under which Eq 4.37 and Eq 4.41
  coincide. Reports the largest current difference relative to the largest current.
* ``chirp`` (Sec. 4.1.6.2, Figs 4.7-4.9): 10 mm chirp 0.5 -> 10 Hz in 5 s, m_p = 12 kg,
  F_L = 0, NLC position with poles at -500, on three plants -- "ideal" (static valve,
  constant supply), "valve" (140 Hz, zeta 1.1 spool), "valve_lines" (spool and the full
  supply/return lines) -- at 1 kHz and 10 kHz. The plant has the (assumed) asymmetric
  friction of Eq 3.48; the controller compensates with the smoothed estimate.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np

from roadsim.controllers.closed_loop import rig_measurement, run
from roadsim.controllers.nlc import Cascade, NLCPosition
from roadsim.controllers.references import Chirp, SmoothSteps

CHIRP = Chirp(amplitude=0.01, f_start=0.5, f_end=10.0, duration=5.0)
CHIRP_POLES = (-500.0, -500.0, -500.0)
RATES_HZ = (1000.0, 10000.0)
SATURATION_AFTER_S = 0.2


def _rig(kind: str, mass: float):
    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES

    if kind not in ("ideal", "valve", "valve_lines"):
        raise ValueError(f"plant = {kind!r}; allowed: ideal, valve, valve_lines")
    valve = dataclasses.replace(TEST_ACTUATOR.valve, model="static" if kind == "ideal" else "second_order")
    params = TEST_ACTUATOR.replace(valve=valve, lines=TEST_SYSTEM_LINES if kind == "valve_lines" else None)
    return SingleActuatorRig(params=params, piston_mass=mass)


def chirp_case(kind: str, rate_hz: float, t_end: float = CHIRP.duration, progress=False) -> tuple[dict, object]:
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    rig = _rig(kind, 12.0)
    controller = NLCPosition(TEST_ACTUATOR, rate_hz, 12.0, poles=CHIRP_POLES)
    result = run(rig, controller, CHIRP, t_end, progress=progress)
    err = np.abs(result.x_p - result.reference)
    return ({"name": kind, "rate_hz": rate_hz,
             "peak_error_pct": float(100 * err.max() / CHIRP.amplitude),
             "peak_current_mA": float(1e3 * np.abs(result.current).max()),
             "saturation_onset_s": result.saturation_onset(controller.current_max, SATURATION_AFTER_S)},
            result)


def chirp(plot_dir=None, progress=True, t_end: float = CHIRP.duration) -> dict:
    from tqdm import tqdm

    cases, runs = [], []
    jobs = [(kind, rate) for kind in ("ideal", "valve", "valve_lines") for rate in RATES_HZ]
    for kind, rate in tqdm(jobs, desc="chirp cases", disable=not progress):
        case, result = chirp_case(kind, rate, t_end)
        cases.append(case)
        runs.append((case, result))
    if plot_dir is not None:
        _plot_chirp(runs, pathlib.Path(plot_dir))
    return {"cases": cases, "amplitude_m": CHIRP.amplitude, "poles": list(CHIRP_POLES)}


def equivalence(t_end: float = 1.0, rate_hz: float = 1000.0) -> dict:
    """Runs NLC position on the rig; at every sample the cascade computes its current from
    the same record."""
    from roadsim.hydraulics.chamber import piston_force
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    mass, poles = 11.12, (-250.0, -250.0, -250.0)
    rig = _rig("ideal", mass)
    nlc = NLCPosition(TEST_ACTUATOR, rate_hz, mass, poles=poles)
    cascade = Cascade.from_poles(TEST_ACTUATOR, rate_hz, mass, poles)
    steps = SmoothSteps(levels=(0.0, 0.03, -0.03), times=(0.1, 0.5), sharpness=0.05)
    diffs, peak = [], 0.0

    def measure(rig_, model, data, act):
        m = rig_measurement(rig_, model, data, act)
        f_f = nlc.friction.force(m.v_p)
        a = (piston_force(rig_.params, m.p_b, m.p_t) - m.load_force - f_f - mass * rig_.gravity) / mass
        return dataclasses.replace(m, a_p=a)

    class Both:
        """Drives the plant with the NLC and evaluates the cascade on the same record."""

        period, current_max = nlc.period, nlc.current_max

        def reset(self):
            nlc.reset()
            cascade.reset()

        def __call__(self, t, m, ref):
            nonlocal peak
            i_nlc = nlc(t, m, ref)
            i_cas = cascade(t, m, ref)
            diffs.append(float(np.max(np.abs(i_nlc - i_cas))))
            peak = max(peak, float(np.max(np.abs(i_nlc))))
            return i_nlc

    result = run(rig, Both(), steps, t_end, measure=measure)
    k_o, k_p, k_v = cascade.k_o, cascade.k_p, cascade.k_v
    return {"max_relative_current_difference": max(diffs) / peak,
            "peak_current_mA": peak * 1e3,
            "peak_error_mm": float(1e3 * np.max(np.abs(result.x_p - result.reference))),
            "nlc_gains": nlc.k.tolist(), "cascade_gains": {"k_o": k_o, "k_p": k_p, "k_v": k_v}}


def _plot_chirp(runs, plot_dir: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for case, r in runs:
        label = f"{case['name']} @ {case['rate_hz'] / 1e3:.0f} kHz"
        axes[0].plot(r.t, 1e3 * (r.x_p - r.reference), lw=0.8, label=label)
        axes[1].plot(r.t, 1e3 * r.current, lw=0.8, label=label)
    axes[2].plot(runs[0][1].t, 1e3 * runs[0][1].reference, "k", lw=0.8)
    axes[0].set(ylabel="tracking error [mm]", title="NLC position on a 10 mm chirp (cf. Figs 4.7-4.9)")
    axes[1].set(ylabel="current [mA]")
    axes[2].set(ylabel="reference [mm]", xlabel="time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(plot_dir / "chirp.png", dpi=120)
    plt.close(fig)


def write_json(result: dict, path) -> None:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
