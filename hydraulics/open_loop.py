"""Open-loop experiments on the single-actuator rig (thesis Sec. 3.4.1, Fig 3.15-3.16).

* Current steps: the actuator as a velocity source. From rest at x_p = -30 mm (upward
  steps) or +30 mm (downward), a current step is applied and the steady piston velocity is
  compared with the orifice-flow prediction
      v = C_v,eff i sqrt((p_S - p_R - sgn(i) p_L) / 2) / A,    A p_L = m_p g + F_f(v),
  where C_v,eff = sqrt(2) C_a C_b / sqrt(C_a^2 + C_b^2) combines the two orifices in the
  flow path (1 and 3 for i > 0, 2 and 4 for i < 0) and equals C_v when they match (Eq 4.23).
* Blocked actuator: with the valve closed and friction removed, a short force impulse
  rings the oil columns at the hydraulic natural frequency
      w_h = sqrt(beta_e A^2 (1/V_b(x) + 1/V_t(x)) / m_p).
* Line ripple (with supply and return lines, Fig 3.10, 3.14): after a 50 mA step from
  x_p = -50 mm the valve-port pressures ring at the hose frequencies; the dominant
  frequency is the peak of the Hann-windowed, zero-padded spectrum of the port pressure
  minus a quadratic trend over the 130 ms after the step, the amplitude the largest
  deviation from that trend.
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from roadsim.hydraulics.chamber import chamber_volumes
from roadsim.hydraulics.friction import friction_force
from roadsim.hydraulics.parameters import FrictionParams

STEP_TIME = 0.01
"""Time of the current step after the start [s]."""

START_OFFSET = 0.03
"""Start position magnitude [m] (Sec. 3.4.1: -30 mm for upward, +30 mm for downward steps)."""

CURRENTS = (10e-3, -10e-3, 25e-3, -25e-3, 50e-3, -50e-3)
"""Step currents [A] (Fig 3.16)."""


def run_duration(rig, current: float) -> float:
    """Run length [s] that keeps the piston clear of the far stop (travel <= 50 mm)."""
    v = abs(predicted_velocity(rig, current, v_guess=0.0))
    return STEP_TIME + min(0.25, 0.05 / max(v, 1e-6))


def predicted_velocity(rig, current: float, v_guess: float | None = None) -> float:
    """Steady no-load piston velocity [m/s] of the orifice-flow formula above.

    The friction in the force balance is evaluated at ``v_guess`` (default: the formula's
    own fixed point, found by iteration).
    """
    params, valve = rig.params, rig.params.valve
    cv = valve.cv
    a, b = (cv[0], cv[2]) if current >= 0 else (cv[1], cv[3])
    c_eff = np.sqrt(2.0) * a * b / np.hypot(a, b)
    area = params.area_bottom
    span = params.supply_pressure - params.return_pressure
    v = 0.0 if v_guess is None else v_guess
    for _ in range(1 if v_guess is not None else 50):
        p_l = (rig.piston_mass * rig.gravity + float(friction_force(params.friction, v))) / area
        i = current - valve.current_offset
        v = c_eff * i * np.sqrt((span - np.sign(i) * p_l) / 2) / area
    return float(v)


def natural_frequency_hz(rig, x_p: float) -> float:
    """sqrt(beta_e A^2 (1/V_b + 1/V_t) / m_p) / 2 pi at piston position x_p [Hz]."""
    v_b, v_t = chamber_volumes(rig.params, x_p)
    p = rig.params
    k_h = p.bulk_modulus * (p.area_bottom**2 / v_b + p.area_top**2 / v_t)
    return float(np.sqrt(k_h / rig.piston_mass) / (2 * np.pi))


def current_step(rig, current: float):
    """Runs one current step; returns (trajectory, steady velocity [m/s])."""
    x0 = -START_OFFSET if current > 0 else START_OFFSET
    rig = rig.balanced(x0)
    t_end = run_duration(rig, current)
    traj = rig.simulate(lambda t: current if t >= STEP_TIME - 1e-12 else 0.0, t_end, x_p0=x0)
    tail = traj.t >= t_end - 0.25 * (t_end - STEP_TIME)
    return traj, float(np.mean(traj.v_p[tail]))


def frictionless(rig):
    """The rig with piston friction removed (for the blocked-actuator ringing test)."""
    return dataclasses.replace(rig, params=rig.params.replace(friction=FrictionParams(smoothing=0.0)))


def measured_natural_frequency(rig, x_p: float, duration: float = 0.06) -> tuple[float, object]:
    """Rings the blocked actuator at x_p with a 50 N, 0.2 ms force pulse; returns the
    frequency [Hz] from the mean period between upward zero crossings of v_p, and the run."""
    rig = frictionless(rig).balanced(x_p)
    pulse_end = 2e-4
    traj = rig.simulate(lambda t: 0.0, duration, x_p0=x_p,
                        external_force=lambda t: 50.0 if t < pulse_end - 1e-12 else 0.0)
    t, v = traj.t, traj.v_p
    after = t > pulse_end
    t, v = t[after], v[after]
    k = np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]
    crossings = t[k] - v[k] * (t[k + 1] - t[k]) / (v[k + 1] - v[k])
    if crossings.size < 3:
        raise RuntimeError("the blocked actuator did not ring: fewer than 3 zero crossings")
    return float((crossings.size - 1) / (crossings[-1] - crossings[0])), traj


RIPPLE_START = -0.05
"""Start position of the ripple run [m], leaving 90 mm of travel at 0.7 m/s."""
RIPPLE_WINDOW = 0.13
"""Analysed time after the step [s]."""


def with_lines(rig, layout: str):
    """The rig with the test system's supply and return lines in ``layout`` ("none" removes them)."""
    from roadsim.hydraulics.parameters import TEST_SYSTEM_LINES

    lines = None if layout == "none" else dataclasses.replace(TEST_SYSTEM_LINES, layout=layout)
    return dataclasses.replace(rig, params=rig.params.replace(lines=lines))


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


def ripple_step(rig, current: float = 50e-3) -> dict:
    """The 50 mA step with lines: supply and return port ripple at the valve."""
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


def open_loop_step(rig=None, plot_dir: str | pathlib.Path | None = None, progress: bool = True,
                   lines: tuple[str, ...] = ("none",)) -> dict:
    """Runs the Fig 3.16 current steps (with the first layout of ``lines``), the
    blocked-actuator ringing, and for every layout other than "none" the line-ripple step;
    returns the result dict of ``roadsim experiment open-loop-step`` and writes PNG plots
    to ``plot_dir``."""
    from tqdm import tqdm

    if rig is None:
        from roadsim.assets.single_actuator import SingleActuatorRig

        rig = SingleActuatorRig()
    base = rig
    rig = with_lines(base, lines[0])
    cases, runs = [], []
    for current in tqdm(CURRENTS, desc="current steps", disable=not progress):
        traj, v_ss = current_step(rig, current)
        runs.append((current, traj))
        cases.append({"current_mA": current * 1e3, "steady_velocity_m_s": v_ss,
                      "predicted_velocity_m_s": predicted_velocity(rig, current, v_guess=v_ss)})
    f_measured, ring = measured_natural_frequency(rig, 0.0)
    result = {
        "lines": lines[0],
        "cases": cases,
        "natural_frequency_hz": {"measured": f_measured, "predicted": natural_frequency_hz(rig, 0.0)},
        "timestep_s": rig.timestep,
    }
    ripples = []
    for layout in tqdm([lay for lay in lines if lay != "none"], desc="line ripple",
                       disable=not progress):
        case, traj = ripple_step(with_lines(base, layout))
        ripples.append(({"lines": layout, **case}, traj))
    if ripples:
        result["ripple_cases"] = [case for case, _ in ripples]
    if plot_dir is not None:
        _plot(runs, ring, pathlib.Path(plot_dir))
        if ripples:
            _plot_ripple(ripples, pathlib.Path(plot_dir))
    return result


def _plot(runs, ring, plot_dir: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4))
    for current, traj in runs:
        ax.plot((traj.t - STEP_TIME) * 1e3, traj.v_p, label=f"{current * 1e3:+.0f} mA")
    ax.set(xlabel="time after step [ms]", ylabel="piston velocity [m/s]",
           title="Open-loop current steps (cf. Fig 3.16)")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=3, fontsize=8)
    fig.tight_layout()
    fig.savefig(plot_dir / "open_loop_velocity.png", dpi=120)
    plt.close(fig)

    current, traj = next(r for r in runs if r[0] == 50e-3)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot((traj.t - STEP_TIME) * 1e3, traj.p_b / 1e6, label="p_b")
    ax.plot((traj.t - STEP_TIME) * 1e3, traj.p_t / 1e6, label="p_t")
    ax.set(xlabel="time after step [ms]", ylabel="pressure [MPa]",
           title="Chamber pressures, +50 mA step (cf. Fig 3.15, constant supply)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(plot_dir / "open_loop_pressures.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ring.t * 1e3, ring.v_p * 1e3)
    ax.set(xlabel="time [ms]", ylabel="piston velocity [mm/s]",
           title="Blocked actuator after a force pulse (valve closed, no friction)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(plot_dir / "blocked_ringing.png", dpi=120)
    plt.close(fig)


def _plot_ripple(ripples, plot_dir: pathlib.Path) -> None:
    import matplotlib.pyplot as plt

    fig, (ax_s, ax_r) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for case, traj in ripples:
        t = (traj.t - STEP_TIME) * 1e3
        ax_s.plot(t, traj.p_s / 1e6, label=f"{case['lines']} ({case['supply_ripple_hz']:.1f} Hz)")
        ax_r.plot(t, traj.p_r / 1e6, label=f"{case['lines']} ({case['return_ripple_hz']:.1f} Hz)")
    ax_s.set(ylabel="supply port [MPa]",
             title="Valve-port pressures after a 50 mA step (cf. Fig 3.10, 3.14)")
    ax_r.set(xlabel="time after step [ms]", ylabel="return port [MPa]")
    for ax in (ax_s, ax_r):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(plot_dir / "line_ripple.png", dpi=120)
    plt.close(fig)
