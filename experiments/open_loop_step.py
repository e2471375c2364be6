"""Open-loop current steps, blocked-actuator ringing and line ripple (Sec. 3.4.1).

On the single-actuator rig (Tables B-1, B-2; thesis Sec. 3.4.1, Figs 3.10, 3.14-3.16):

* Current steps of +-10, 25, 50 mA (Fig 3.16): from rest at x_p = -30 mm (upward steps) or
  +30 mm (downward) the step is applied at 10 ms; the steady piston velocity (mean over the
  last quarter of the run) is compared with the steady orifice-flow and leakage balance of
  ``roadsim.hydraulics.open_loop.predicted_velocity`` (Eq 3.36-3.43; Eq 4.23 without leakage).
* Blocked actuator: with the valve closed and friction removed, a 50 N, 0.2 ms force pulse
  rings the oil columns; the frequency from the mean period between upward zero crossings
  of v_p, less its linear trend (the slow leak-down through C_L, which shifts the
  crossings), is compared with the hydraulic natural frequency w_h at mid-stroke.
* Line ripple (Fig 3.10, 3.14), for each line layout other than "none": after a 50 mA step
  from x_p = -50 mm the valve-port pressures ring at the hose frequencies; the dominant
  frequency is the peak of the Hann-windowed, zero-padded spectrum of the port pressure
  minus a quadratic trend over the 130 ms after the step, the amplitude the largest
  deviation from that trend.

``--plant``: "identified" is Table B-2's orifices with the assumed friction of
``TEST_ACTUATOR``; "canonical" (``single_actuator.canonical``) has matched orifices (C_v
the mean of Table B-2's) and no friction, the plant other simulators are compared on.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.assets.single_actuator import SingleActuatorRig, canonical, frictionless, with_lines
from roadsim.experiments.protocol import Result
from roadsim.settings import option
from roadsim.hydraulics.open_loop import natural_frequency_hz, predicted_velocity

LAYOUTS = ("none", "close_coupled", "full")

PLANTS = {"identified": lambda rig: rig, "canonical": canonical}
"""``--plant`` -> the test rig it runs (``SingleActuatorRig`` -> ``SingleActuatorRig``)."""

STEP_TIME = 0.01
"""Time of the current step after the start [s]."""

START_OFFSET = 0.03
"""Start position magnitude [m] (Sec. 3.4.1: -30 mm for upward, +30 mm for downward steps)."""

CURRENTS = (10e-3, -10e-3, 25e-3, -25e-3, 50e-3, -50e-3)
"""Step currents [A] (Fig 3.16)."""

RIPPLE_START = -0.05
"""Start position of the ripple run [m], leaving 90 mm of travel at 0.7 m/s."""

RIPPLE_WINDOW = 0.13
"""Analysed time after the ripple step [s]."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment open-loop-step``."""

    lines: tuple[str, ...] = option(
        ("none",), "supply/return line layouts: the first runs the current steps, each one other "
                   "than none also the 50 mA ripple step", choices=LAYOUTS)
    plant: str = option("identified", "identified: Table B-2's orifices and the assumed friction; "
                        "canonical: matched orifices (mean C_v), no friction", choices=tuple(PLANTS))


def run_duration(rig, current: float) -> float:
    """Run length [s] that keeps the piston clear of the far stop (travel <= 50 mm)."""
    v = abs(predicted_velocity(rig, current, v_guess=0.0))
    return STEP_TIME + min(0.25, 0.05 / max(v, 1e-6))


def current_step(rig, current: float):
    """Runs one current step [A]; returns (trajectory, steady velocity [m/s])."""
    x0 = -START_OFFSET if current > 0 else START_OFFSET
    rig = rig.balanced(x0)
    t_end = run_duration(rig, current)
    traj = rig.simulate(lambda t: current if t >= STEP_TIME - 1e-12 else 0.0, t_end, x_p0=x0)
    tail = traj.t >= t_end - 0.25 * (t_end - STEP_TIME)
    return traj, float(np.mean(traj.v_p[tail]))


def measured_natural_frequency(rig, x_p: float, duration: float = 0.06) -> tuple[float, object]:
    """Rings the blocked, frictionless actuator at x_p [m] with a 50 N, 0.2 ms force pulse;
    returns the frequency [Hz] from the mean period between upward zero crossings of v_p
    less its linear trend (the leak-down), and the run."""
    rig = frictionless(rig).balanced(x_p)
    pulse_end = 2e-4
    traj = rig.simulate(lambda t: 0.0, duration, x_p0=x_p,
                        external_force=lambda t: 50.0 if t < pulse_end - 1e-12 else 0.0)
    t, v = traj.t, traj.v_p
    after = t > pulse_end
    t, v = t[after], v[after]
    v = v - np.polyval(np.polyfit(t, v, 1), t)
    k = np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]
    crossings = t[k] - v[k] * (t[k + 1] - t[k]) / (v[k + 1] - v[k])
    if crossings.size < 3:
        raise RuntimeError("the blocked actuator did not ring: fewer than 3 zero crossings")
    return float((crossings.size - 1) / (crossings[-1] - crossings[0])), traj


def dominant_ripple(t: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """(frequency [Hz], amplitude [Pa]) of the ripple of p(t) about its quadratic trend."""
    trend = np.polyval(np.polyfit(t - t[0], p, 2), t - t[0])
    r = p - trend
    amplitude = float(np.max(np.abs(r)))
    if amplitude == 0.0:
        return 0.0, 0.0
    dt = t[1] - t[0]
    n = 1 << 18
    spectrum = np.abs(np.fft.rfft(r * np.hanning(r.size), n))
    f = np.fft.rfftfreq(n, dt)
    band = (f > 5.0) & (f < 500.0)
    k = np.flatnonzero(band)[np.argmax(spectrum[band])]
    # parabolic interpolation of the log-magnitude peak
    a, b, c = np.log(spectrum[k - 1:k + 2])
    offset = 0.5 * (a - c) / (a - 2 * b + c)
    return float(f[k] + offset * (f[1] - f[0])), amplitude


def ripple_step(rig, current: float = 50e-3) -> tuple[dict, object]:
    """The 50 mA step with lines: supply and return port ripple at the valve; returns the
    case and the run."""
    rig = rig.balanced(RIPPLE_START)
    traj = rig.simulate(lambda t: current if t >= STEP_TIME - 1e-12 else 0.0,
                        STEP_TIME + RIPPLE_WINDOW, x_p0=RIPPLE_START)
    after = traj.t >= STEP_TIME + 1e-3
    result = {"current_mA": current * 1e3}
    for key, p in (("supply", traj.p_s), ("return", traj.p_r)):
        f, amp = dominant_ripple(traj.t[after], p[after])
        result[f"{key}_ripple_hz"] = f
        result[f"{key}_ripple_amplitude_pa"] = amp
    return result, traj


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    """The current steps (with the first layout of ``settings.lines``), the blocked-actuator
    ringing, and for every layout other than "none" the line-ripple step."""
    base = PLANTS[settings.plant](SingleActuatorRig())
    rig = with_lines(base, settings.lines[0])
    cases, steps = [], []
    for current in tqdm(CURRENTS, desc="current steps", disable=not progress):
        traj, v_ss = current_step(rig, current)
        steps.append((current, traj))
        cases.append({"current_mA": current * 1e3, "steady_velocity_m_s": v_ss,
                      "predicted_velocity_m_s": predicted_velocity(rig, current, v_guess=v_ss)})
    f_measured, ring = measured_natural_frequency(rig, 0.0)
    record = {
        "lines": settings.lines[0],
        "plant": settings.plant,
        "cases": cases,
        "natural_frequency_hz": {"measured": f_measured, "predicted": natural_frequency_hz(rig.params, rig.piston_mass)},
        "timestep_s": rig.timestep,
    }
    ripples = []
    for layout in tqdm([lay for lay in settings.lines if lay != "none"], desc="line ripple",
                       disable=not progress):
        case, traj = ripple_step(with_lines(base, layout))
        ripples.append(({"lines": layout, **case}, traj))
    if ripples:
        record["ripple_cases"] = [case for case, _ in ripples]
    return Result(record, traces={"steps": steps, "ring": ring, "ripples": ripples})


def table(result: Result) -> str:
    lines = [f"{'current [mA]':>12s} {'steady v [m/s]':>15s} {'predicted [m/s]':>16s} {'error':>8s}"]
    for case in result["cases"]:
        v, p = case["steady_velocity_m_s"], case["predicted_velocity_m_s"]
        lines.append(f"{case['current_mA']:12.1f} {v:15.4f} {p:16.4f} {abs(v - p) / abs(p):8.3%}")
    nf = result["natural_frequency_hz"]
    lines.append(f"hydraulic natural frequency at mid-stroke: measured {nf['measured']:.1f} Hz, "
                 f"predicted {nf['predicted']:.1f} Hz")
    for case in result.get("ripple_cases", []):
        lines.append(f"lines {case['lines']:>13s}, 50 mA step: supply ripple {case['supply_ripple_hz']:.1f} Hz, "
                     f"{case['supply_ripple_amplitude_pa'] / 1e6:.3f} MPa; return ripple "
                     f"{case['return_ripple_hz']:.1f} Hz, {case['return_ripple_amplitude_pa'] / 1e6:.3f} MPa")
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """Piston velocity after each step (Fig 3.16), the chamber pressures of the +50 mA step
    (Fig 3.15), the blocked ringing, and with lines the port ripple (Fig 3.10, 3.14)."""
    plt = plotting.pyplot()
    plot_dir = pathlib.Path(plot_dir)
    steps, ring = result.traces["steps"], result.traces["ring"]
    fig, ax = plt.subplots(figsize=(7, 4))
    for current, traj in steps:
        ax.plot((traj.t - STEP_TIME) * 1e3, traj.v_p, label=f"{current * 1e3:+.0f} mA")
    ax.set(xlabel="time after step [ms]", ylabel="piston velocity [m/s]",
           title="Open-loop current steps (cf. Fig 3.16)")
    ax.legend(ncol=3, fontsize=8)
    plotting.save(fig, plot_dir / "open_loop_velocity.png", [ax], legend=False)

    _, traj = next(s for s in steps if s[0] == 50e-3)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot((traj.t - STEP_TIME) * 1e3, traj.p_b / 1e6, label="p_b")
    ax.plot((traj.t - STEP_TIME) * 1e3, traj.p_t / 1e6, label="p_t")
    ax.set(xlabel="time after step [ms]", ylabel="pressure [MPa]",
           title="Chamber pressures, +50 mA step (cf. Fig 3.15, constant supply)")
    plotting.save(fig, plot_dir / "open_loop_pressures.png", [ax])

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ring.t * 1e3, ring.v_p * 1e3)
    ax.set(xlabel="time [ms]", ylabel="piston velocity [mm/s]",
           title="Blocked actuator after a force pulse (valve closed, no friction)")
    plotting.save(fig, plot_dir / "blocked_ringing.png", [ax])

    if result.traces["ripples"]:
        fig, (ax_s, ax_r) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        for case, traj in result.traces["ripples"]:
            t = (traj.t - STEP_TIME) * 1e3
            ax_s.plot(t, traj.p_s / 1e6, label=f"{case['lines']} ({case['supply_ripple_hz']:.1f} Hz)")
            ax_r.plot(t, traj.p_r / 1e6, label=f"{case['lines']} ({case['return_ripple_hz']:.1f} Hz)")
        ax_s.set(ylabel="supply port [MPa]",
                 title="Valve-port pressures after a 50 mA step (cf. Fig 3.10, 3.14)")
        ax_r.set(xlabel="time after step [ms]", ylabel="return port [MPa]")
        plotting.save(fig, plot_dir / "line_ripple.png", (ax_s, ax_r))
