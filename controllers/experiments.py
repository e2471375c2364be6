"""Ch. 4 single-actuator experiments (``roadsim experiment chirp | equivalence``).

* ``equivalence`` (Sec. 4.1.3.2): the NLC position controller with all poles at -250 and the
  cascade with the Eq 4.43 gains, fed the same measurement record, over a smooth-step run.
  The record's acceleration is the force-balance one, a_p = (F_p - F_L - F_f - m_p g)/m_p
  with the controllers' friction estimate, the premise under which Eq 4.37 and Eq 4.41
  coincide. Reports the largest current difference relative to the largest current.
* ``position_step`` (Sec. 4.2.2.1.1, Figs 4.27, 4.30, 4.31): smooth steps -30 -> 30 -> -30 mm,
  T = 0.05 s, m_p = 12 kg, at a 10 kHz control rate, NLC against PID (and LSFI for
  fig4.27) on the test system: fig4.27 with the full lines and the 140 Hz valve (NLC poles
  -300, PID 20 mA/cm, the thesis's LSFI gains); fig4.30 with close-coupled accumulators at
  21 MPa (NLC -400, PID 280 mA/cm); fig4.31 likewise with a 240 Hz valve (NLC -450, PID
  tuned by bisection to the NLC's current peak, the thesis's procedure).
* ``chirp`` (Sec. 4.1.6.2, Figs 4.7-4.9): 10 mm chirp 0.5 -> 10 Hz in 5 s, m_p = 12 kg,
  F_L = 0, NLC position with poles at -500, on three plants -- "ideal" (static valve,
  constant supply), "valve" (140 Hz, zeta 1.1 spool), "valve_lines" (spool and the full
  supply/return lines) -- at 1 kHz and 10 kHz. The plant has the (assumed) asymmetric
  friction of Eq 3.48; the controller compensates with the smoothed estimate.
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from roadsim.controllers.closed_loop import rig_measurement, run
from roadsim.controllers.linear import LSFI, PIDDeltaP, PIDForce
from roadsim.controllers.nlc import Cascade, NLCForce, NLCPosition, ValveAwareNLC
from roadsim.controllers.references import Sine
from roadsim.controllers.sliding_mode import SlidingModeForce
from roadsim.controllers.references import Chirp, SmoothSteps
from roadsim.hydraulics import units as u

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


def equivalence(t_end: float = 1.0, rate_hz: float = 1000.0, plot_dir=None) -> dict:
    """Runs NLC position on the rig; at every sample the cascade computes its current from
    the same record."""
    from roadsim.hydraulics.chamber import piston_force
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    mass, poles = 11.12, (-250.0, -250.0, -250.0)
    rig = _rig("ideal", mass)
    nlc = NLCPosition(TEST_ACTUATOR, rate_hz, mass, poles=poles)
    cascade = Cascade.from_poles(TEST_ACTUATOR, rate_hz, mass, poles)
    steps = SmoothSteps(levels=(0.0, 0.03, -0.03), times=(0.1, 0.5), sharpness=0.05)
    diffs, peak, samples = [], 0.0, []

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

        def due(self, t):
            return nlc.due(t)

        def __call__(self, t, m, ref):
            nonlocal peak
            i_nlc = nlc(t, m, ref)
            i_cas = cascade(t, m, ref)
            diffs.append(float(np.max(np.abs(i_nlc - i_cas))))
            samples.append((t, float(i_nlc[0]), float(i_cas[0])))
            peak = max(peak, float(np.max(np.abs(i_nlc))))
            return i_nlc

    result = run(rig, Both(), steps, t_end, measure=measure)
    k_o, k_p, k_v = cascade.k_o, cascade.k_p, cascade.k_v
    if plot_dir is not None:
        t, i_n, i_c = np.array(samples).T
        plot_traces(plot_dir, "equivalence", "NLC position vs cascade on one record (cf. Fig 4.34)",
                    ["current [mA]", "difference [mA]"],
                    [("NLC position (Eq 4.37)", t, [1e3 * i_n, 1e3 * (i_n - i_c)]),
                     ("cascade (Eq 4.41)", t, [1e3 * i_c, None])])
    return {"max_relative_current_difference": max(diffs) / peak,
            "peak_current_mA": peak * 1e3,
            "peak_error_mm": float(1e3 * np.max(np.abs(result.x_p - result.reference))),
            "nlc_gains": nlc.k.tolist(), "cascade_gains": {"k_o": k_o, "k_p": k_p, "k_v": k_v}}


def plot_traces(plot_dir, name: str, title: str, panels: list[str], traces) -> None:
    """One figure, a panel per entry of ``panels`` (y labels), shared time axis; ``traces``
    is a list of (label, t [s], [y for each panel or None])."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir = pathlib.Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.6 * len(panels)), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for k, (label, t, ys) in enumerate(traces):
        for ax, y in zip(axes, ys):
            if y is not None:  # one colour per trace across panels
                ax.plot(t, y, lw=0.9, color=f"C{k % 10}", label=label)
    for ax, ylabel in zip(axes, panels):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(plot_dir / f"{name}.png", dpi=120)
    plt.close(fig)


def _plot_chirp(runs, plot_dir) -> None:
    traces = [(f"{c['name']} @ {c['rate_hz'] / 1e3:.0f} kHz", r.t, [1e3 * (r.x_p - r.reference), 1e3 * r.current])
              for c, r in runs]
    plot_traces(plot_dir, "chirp", "NLC position on a 10 mm chirp (cf. Figs 4.7-4.9)",
                ["tracking error [mm]", "current [mA]"], traces)


STEPS = SmoothSteps(levels=(-0.03, 0.03, -0.03), times=(0.2, 0.9), sharpness=0.05)
STEP_RUN_S = 1.6
STEP_RATE_HZ = 10000.0
STEP_MASS = 12.0

POSITION_CASES = {
    # name: (lines layout, pump pressure [Pa], valve frequency [Hz], NLC poles, PID gain [A/m] or None)
    "fig4.27": ("full", 14.0 * u.MPA, 140.0, -300.0, 20 * u.MA / u.CM),
    "fig4.30": ("close_coupled", 21.0 * u.MPA, 140.0, -400.0, 280 * u.MA / u.CM),
    "fig4.31": ("close_coupled", 21.0 * u.MPA, 240.0, -450.0, None),
}
LSFI_FIG_4_27 = (65 * u.MA / u.CM, -0.005 * u.MA / u.CM, 0.180 * u.MA / u.MPA, -827 * u.MA / u.CM)
"""K_1 [A/m], K_2 [A s/m], K_3 [A/Pa], K_i [A/(s m)] of Fig 4.27 (mA/cm, mA s/cm, mA/MPa, mA/(s cm))."""


def _position_rig(name: str):
    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES

    layout, pump, f_valve, _, _ = POSITION_CASES[name]
    side = dataclasses.replace(TEST_SYSTEM_LINES.supply, source_pressure=pump)
    lines = dataclasses.replace(TEST_SYSTEM_LINES, supply=side, layout=layout)
    valve = dataclasses.replace(TEST_ACTUATOR.valve, frequency=f_valve)
    plant = TEST_ACTUATOR.replace(valve=valve, lines=lines)
    nominal = TEST_ACTUATOR.replace(supply_pressure=pump)  # the controllers' constant p_S
    return SingleActuatorRig(params=plant, piston_mass=STEP_MASS), nominal


def _step_case(rig, controller, label):
    r = run(rig, controller, STEPS, STEP_RUN_S, x_p0=STEPS.levels[0])
    err = np.abs(r.x_p - r.reference)
    finite = bool(np.all(np.isfinite(r.x_p)))
    return {"controller": label, "peak_error_mm": float(1e3 * err.max()) if finite else None,
            "peak_current_mA": float(1e3 * np.abs(r.current).max()),
            "saturated": r.saturation_onset(controller.current_max) is not None}, r


def tune_pid_to_peak(rig, nominal, target_peak: float, lo=0.5, hi=60.0, iterations=10) -> float:
    """P gain [A/m] whose current peak on the steps matches ``target_peak`` [A] (bisection),
    keeping below the gains that saturate or drive the loop unstable."""
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        case, _ = _step_case(rig, PIDDeltaP(nominal, STEP_RATE_HZ, k_p=mid), "pid")
        if case["peak_error_mm"] is None or case["saturated"] or case["peak_current_mA"] > 1e3 * target_peak:
            hi = mid
        else:
            lo = mid
    return lo


def position_step(case: str, plot_dir=None) -> dict:
    if case not in POSITION_CASES:
        raise ValueError(f"case = {case!r}; allowed: {', '.join(POSITION_CASES)}")
    rig, nominal = _position_rig(case)
    _, _, _, pole, k_pid = POSITION_CASES[case]
    nlc = NLCPosition(nominal, STEP_RATE_HZ, STEP_MASS, poles=[pole] * 3)
    runs = [_step_case(rig, nlc, f"nlc (poles {pole:.0f})")]
    if k_pid is None:
        k_pid = tune_pid_to_peak(rig, nominal, runs[0][0]["peak_current_mA"] * 1e-3)
    runs.append(_step_case(rig, PIDDeltaP(nominal, STEP_RATE_HZ, k_p=k_pid),
                           f"pid (P {k_pid / (u.MA / u.CM):.0f} mA/cm)"))
    if case == "fig4.27":
        runs.append(_step_case(rig, LSFI(nominal, STEP_RATE_HZ, LSFI_FIG_4_27), "lsfi"))
    if plot_dir is not None:
        _plot_steps(runs, case, pathlib.Path(plot_dir))
    return {"case": case, "cases": [c for c, _ in runs]}


def _plot_steps(runs, name, plot_dir) -> None:
    r0 = runs[0][1]
    traces = [("reference", r0.t, [1e3 * r0.reference, None, None])]
    traces += [(c["controller"], r.t, [1e3 * r.x_p, 1e3 * (r.x_p - r.reference), 1e3 * r.current]) for c, r in runs]
    plot_traces(plot_dir, f"position_step_{name.replace('.', '_')}", f"Smooth steps, {name}",
                ["position [mm]", "error [mm]", "current [mA]"], traces)


IDENTIFICATION_FILTER_HZ = 200.0
"""Offline zero-phase low-pass applied to the noisy logs before identification [Hz]."""


def identification_run(noise: bool, t_end: float = 3.0):
    """A closed-loop chirp (3 mm, 0.5 -> 5 Hz, P control 40 mA/cm) of the static-valve test
    actuator against the specimen (high load pressures make the leakage identifiable);
    returns the logged (t, x_p, v_p, p_b, p_t, i) as the identification sees them: the
    plant's states, or with noise the experiment's chain (40 Hz Butterworth position,
    differentiated; 20 um and 20 kPa noise; seeded)."""
    import mujoco

    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.controllers.measurement import FilteredMeasurement
    from roadsim.hydraulics.accessor import ServoActuators
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    valve = dataclasses.replace(TEST_ACTUATOR.valve, model="static")
    params = TEST_ACTUATOR.replace(valve=valve)
    rig = SingleActuatorRig(params=params, piston_mass=12.0, specimen_stiffness=950e3,
                            specimen_damping=500.0).balanced(0.0)
    model = rig.model()
    data = mujoco.MjData(model)
    act = ServoActuators(model)
    pid = PIDDeltaP(params, 10000.0, k_p=40 * u.MA / u.CM)
    ref = Chirp(0.003, 0.5, 5.0, t_end)
    chain = FilteredMeasurement(10000.0, 40.0, position_noise=2e-5, pressure_noise=2e4, seed=7) if noise else None
    n = int(round(t_end / rig.timestep))
    log = np.zeros((6, n))
    for k in range(n):
        t = k * rig.timestep
        mujoco.mj_forward(model, data)
        m = rig_measurement(rig, model, data, act)
        seen = chain(m) if chain is not None else m
        i = pid(t, seen, ref(t)[:, None])
        act.set_currents(data, i)
        log[:, k] = (t, seen.x_p[0], seen.v_p[0], seen.p_b[0], seen.p_t[0], i[0])
        mujoco.mj_step(model, data)
    return params, log


def identification(noise_free_only: bool = False) -> dict:
    """``estimates``, ``true`` and ``relative_error`` from the noise-free log, and the same
    under ``measurement_chain`` from the noisy, filtered log."""
    from roadsim.controllers.identification import identify, true_values

    def one(noise):
        params, log = identification_run(noise)
        est = identify(params, *log, filter_hz=IDENTIFICATION_FILTER_HZ if noise else None)
        truth = true_values(params)
        return {"estimates": est, "true": truth,
                "relative_error": {k: est[k] / truth[k] - 1 for k in truth}}

    out = one(False)
    if not noise_free_only:
        out["measurement_chain"] = one(True)
    return out


def _test_system(valve_model="second_order", friction_scale=1.0, bulk_scale=1.0, kv_scale=1.0,
                 mass=12.0, specimen=(0.0, 0.0)):
    """The Ch. 3 test system (full lines, 140 Hz valve) with plant parameters scaled."""
    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES

    f = TEST_ACTUATOR.friction
    friction = dataclasses.replace(
        f, **{k: getattr(f, k) * friction_scale for k in
              ("viscous_up", "viscous_down", "coulomb_up", "coulomb_down", "static_up", "static_down")
              if getattr(f, k) is not None})
    valve = dataclasses.replace(TEST_ACTUATOR.valve, model=valve_model,
                                kv=tuple(k * kv_scale for k in TEST_ACTUATOR.valve.kv))
    plant = TEST_ACTUATOR.replace(friction=friction, valve=valve, lines=TEST_SYSTEM_LINES,
                                  bulk_modulus=TEST_ACTUATOR.bulk_modulus * bulk_scale)
    return SingleActuatorRig(params=plant, piston_mass=mass, specimen_stiffness=specimen[0],
                             specimen_damping=specimen[1])


VALVE_AWARE_BANDWIDTH = 600.0
"""Spool-error bandwidth w_s of the valve-aware NLC [rad/s]: about the fastest that keeps
the chirp below saturation (700 rad/s saturates at 4.85 s)."""


def valve_aware(t_chirp: float = CHIRP.duration) -> dict:
    """The thesis's NLC against the valve-aware NLC (same poles) with the 140 Hz spool: on
    the chirp (valve plant, 10 kHz, poles -500) and on the fig4.27 steps (test system with
    full lines, poles -300)."""
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    def make(kind, pole, params=TEST_ACTUATOR):
        kw = dict(poles=[pole] * 3)
        if kind == "nlc":
            return NLCPosition(params, STEP_RATE_HZ, 12.0, **kw)
        return ValveAwareNLC(params, STEP_RATE_HZ, 12.0, valve_frequency=TEST_ACTUATOR.valve.frequency,
                             valve_damping=TEST_ACTUATOR.valve.damping,
                             spool_bandwidth=VALVE_AWARE_BANDWIDTH, **kw)

    cases = []
    for kind in ("nlc", "valve_aware"):
        ctrl = make(kind, CHIRP_POLES[0])
        r = run(_rig("valve", 12.0), ctrl, CHIRP, t_chirp)
        cases.append({"test": "chirp", "controller": kind,
                      "peak_error_pct": float(100 * np.abs(r.x_p - r.reference).max() / CHIRP.amplitude),
                      "peak_current_mA": float(1e3 * np.abs(r.current).max()),
                      "saturation_onset_s": r.saturation_onset(ctrl.current_max, SATURATION_AFTER_S)})
    rig, nominal = _position_rig("fig4.27")
    for kind in ("nlc", "valve_aware"):
        case, _ = _step_case(rig, make(kind, POSITION_CASES["fig4.27"][3], nominal), kind)
        cases.append({"test": "fig4.27", **case})
    return {"cases": cases, "spool_bandwidth_rad_s": VALVE_AWARE_BANDWIDTH}


def _ideal_plant(**kw):
    """The test actuator with a static valve and constant supply, parameters scaled."""
    rig = _test_system(valve_model="static", **kw)
    return dataclasses.replace(rig, params=rig.params.replace(lines=None))


def robustness_friction(rate_hz: float = STEP_RATE_HZ, t_end: float = 1.5, plot_dir=None) -> dict:
    """Sec. 4.2.2.1.2, Figs 4.32-4.33: 20 mm, 2 Hz sine (|v| <= 25 cm/s), NLC poles -300 on
    the test system; plant friction -100 % / nominal / +100 % with the nominal nonlinear
    estimate, and estimates none / viscous / nonlinear on the nominal plant."""
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    ref = Sine(0.02, 2.0)
    cases, traces = [], []
    for label, scale, kind in (("plant friction -100%", 0.0, "nonlinear"),
                               ("nominal", 1.0, "nonlinear"),
                               ("plant friction +100%", 2.0, "nonlinear"),
                               ("estimate none", 1.0, "none"),
                               ("estimate viscous", 1.0, "viscous")):
        rig = _test_system(friction_scale=scale)
        nlc = NLCPosition(TEST_ACTUATOR, rate_hz, 12.0, poles=[-300.0] * 3, friction=kind)
        r = run(rig, nlc, ref, t_end)
        traces.append((label, r.t, [1e3 * (r.x_p - r.reference), 1e3 * r.current]))
        err = np.abs(r.x_p - r.reference)[r.t > 0.25]
        v = np.gradient(r.reference, r.t)[r.t > 0.25]
        slow = np.abs(v) < 0.05  # near the reversals, |v_d| < 5 cm/s
        cases.append({"case": label, "peak_error_mm": float(1e3 * err.max()),
                      "peak_error_near_reversal_mm": float(1e3 * err[slow].max()),
                      "peak_error_elsewhere_mm": float(1e3 * err[~slow].max()),
                      "peak_current_mA": float(1e3 * np.abs(r.current).max())})
    if plot_dir is not None:
        plot_traces(plot_dir, "robustness_friction", "NLC, 20 mm 2 Hz sine, friction uncertainty (cf. Figs 4.32-4.33)",
                    ["tracking error [mm]", "current [mA]"], traces)
    return {"cases": cases}


FORCE_STEPS = SmoothSteps(levels=(0.0, 4000.0, -4000.0, 0.0), times=(0.05, 0.25, 0.45), sharpness=0.025)


def _force_reference(t):
    return FORCE_STEPS(t)


def _force_run(rig, controller, t_end=0.6):
    # the force reference is the pressure force needed on top of the static load m g
    weight = rig.piston_mass * rig.gravity

    def reference(t):
        r = _force_reference(t)
        r[0] = r[0] + weight
        return r

    r = run(rig, controller, reference, t_end)
    err = r.force - r.reference
    return r, err


def force_step(rate_hz: float = STEP_RATE_HZ, plot_dir=None) -> dict:
    """Force steps of +-4 kN (T = 0.025 s, Sec. 4.2.1.2.2) on the specimen (950 kN/m,
    500 N s/m), test system: NLC force (k_o = 750 1/s) against the fastest PI force
    controller (grid over K_p and K_I) and the fastest LSFI on the pressure force (four real
    poles, swept) whose step overshoot stays within 5 % and settles within 2 %; then sliding
    mode (``sliding_mode_robustness``)."""
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    rig = _test_system(specimen=(950e3, 500.0))
    out = {"cases": []}

    def rise_time(r):
        # 10 -> 90 % of the first step (0 -> 4 kN at 0.05 s)
        weight = rig.piston_mass * rig.gravity
        seg = (r.t > 0.0) & (r.t < 0.24)
        f = r.force[seg] - weight
        t = r.t[seg]
        return float(t[np.argmax(f >= 3600.0)] - t[np.argmax(f >= 400.0)]), float(f.max() / 4000.0 - 1)

    traces = []
    weight = rig.piston_mass * rig.gravity
    r, err = _force_run(rig, NLCForce(TEST_ACTUATOR, rate_hz, 750.0))
    traces.append(("reference", r.t, [1e-3 * (r.reference - weight), None]))
    traces.append(("nlc (k_o 750)", r.t, [1e-3 * (r.force - weight), 1e3 * r.current]))
    rise, overshoot = rise_time(r)
    out["cases"].append({"controller": "nlc (k_o 750)", "rise_time_s": rise, "overshoot": overshoot,
                         "peak_current_mA": float(1e3 * np.abs(r.current).max()),
                         "peak_error_n": float(np.abs(err).max())})
    def fastest(candidates):
        """The candidate with the fastest 10-90 % rise among those whose first step
        overshoots by at most 5 % and settles within 2 % before the next step."""
        best = None
        for label, ctrl in candidates:
            r, err = _force_run(rig, ctrl)
            if not np.all(np.isfinite(r.force)):
                continue
            rise, overshoot = rise_time(r)
            settled = abs(r.force[np.searchsorted(r.t, 0.24)] - weight - 4000.0) <= 80.0
            if overshoot <= 0.05 and settled and (best is None or rise < best[0]["rise_time_s"]):
                best = ({"controller": label, "rise_time_s": rise, "overshoot": overshoot,
                         "peak_current_mA": float(1e3 * np.abs(r.current).max()),
                         "peak_error_n": float(np.abs(err).max())}, r)
        return best

    def pi_candidates():
        for k_p in np.geomspace(1e-6, 3e-5, 8):  # A/N
            for ratio in (5.0, 10.0, 20.0, 40.0, 80.0):  # K_I / K_p [1/s]
                yield (f"pi (K_p {k_p * 1e6:.3g} mA/kN, K_I/K_p {ratio:g} 1/s)",
                       PIDForce(TEST_ACTUATOR, rate_hz, k_p=k_p, k_i=ratio * k_p))

    def lsfi_candidates():
        # LSFI on the pressure force (Eq D.14-D.18): four real poles at -a ... -1.3 a placed
        # on the App. D model with the specimen
        from roadsim.controllers.linear import place_gains

        for a in np.geomspace(20.0, 400.0, 10):
            try:
                gains = place_gains(TEST_ACTUATOR, rig.piston_mass, [-a, -1.1 * a, -1.2 * a, -1.3 * a],
                                    output="pressure_force", stiffness=950e3, damping=500.0)
            except ValueError:
                continue
            yield f"lsfi (poles -{a:.0f} ... -{1.3 * a:.0f})", LSFI(TEST_ACTUATOR, rate_hz, gains, output="pressure_force")

    for name, candidates in (("pi", pi_candidates()), ("lsfi", lsfi_candidates())):
        best = fastest(candidates)
        if best is None:
            out[name] = "no tuning in the sweep gave a step within 5 % overshoot that settles within 2 %"
            continue
        case, r = best
        out["cases"].append(case)
        traces.append((case["controller"], r.t, [1e-3 * (r.force - weight), 1e3 * r.current]))
    if plot_dir is not None:
        plot_traces(plot_dir, "force_step", "Force steps on the specimen (cf. Figs 4.12-4.13)",
                    ["force above m g [kN]", "current [mA]"], traces)
    out["sliding_mode"] = sliding_mode_robustness(rate_hz)
    return out


def sliding_mode_robustness(rate_hz: float = STEP_RATE_HZ, scales=(-0.4, -0.2, 0.0, 0.2, 0.4)) -> list[dict]:
    """Sliding mode (K = 3.4e7 kg cm/s^3, Phi = 100 N, tanh) on the force steps for plant
    beta_e scaled by 1 + s and for plant K_v +18 %: the largest |F_p - F_pd| from 0.1 s after
    the first step (t > 0.15 s) on, against the boundary layer."""
    from roadsim.hydraulics.parameters import TEST_ACTUATOR

    k_smc, phi = 3.4e7 * 1e-2, 100.0  # kg cm/s^3 -> N/s
    sweep = []
    # on the plant the controller assumes (static valve, constant supply): the robustness
    # claim concerns the matched parameter uncertainty of Eq 4.53-4.54
    for label, kw in [(f"beta_e {s:+.0%}", {"bulk_scale": 1 + s}) for s in scales] + \
                     [("K_v +18%", {"kv_scale": 1.18})]:
        plant = _ideal_plant(specimen=(950e3, 500.0), **kw)
        smc = SlidingModeForce(TEST_ACTUATOR, rate_hz, k_smc, phi, switch="tanh")
        r, err = _force_run(plant, smc)
        after = r.t > 0.05 + 0.1  # after the reaching phase of the first step
        sweep.append({"plant": label, "max_abs_error_after_reaching_n": float(np.abs(err[after]).max()),
                      "within_boundary_layer": bool(np.abs(err[after]).max() <= phi),
                      "current_step_std_mA": float(1e3 * np.std(np.diff(r.current[after])))})
    return sweep
